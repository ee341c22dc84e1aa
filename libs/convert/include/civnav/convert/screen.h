// Conversions between image_t and the screen library's types.
#pragma once

#include <optional>
#include <vector>

#include <civnav/image_t.hpp>

#include "civnav/screen/screen.h"

namespace civnav::convert {

/// A view of a (validated) image message's pixels; nullopt for a pixel format the screen library
/// does not read.
std::optional<screen::ImageView> ToImageView(const image_t& msg);

/// A GRAY8 image message holding `pixels` (row_stride = width).
image_t ToImageMessage(int64_t utime, const std::string& source, int module, int width, int height,
                       std::vector<uint8_t> pixels);

}  // namespace civnav::convert
