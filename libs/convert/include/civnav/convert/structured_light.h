// Conversions between image_t / range_profile_t and the structured-light library's types.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <civnav/image_t.hpp>
#include <civnav/range_profile_t.hpp>

#include "civnav/structured_light/detect.h"
#include "civnav/structured_light/profile.h"

namespace civnav::convert {

/// The pixels of a (validated) image message as the structured-light library reads them:
/// PIXEL_GRAY8, PIXEL_RGB8 and PIXEL_BGR8 are viewed in place (no copy); PIXEL_JPEG and PIXEL_PNG
/// are decoded (8-bit grey or BGR) into `storage`, which the view then points into. The
/// compressed file's own header must state the message's width x height: it is read before
/// anything is decoded, so a file claiming a huge size allocates nothing. False with the reason in
/// `error`, whose first word is a rejection kind: `format` (a pixel format it does not read, such
/// as PIXEL_GRAY16 or a 16-bit PNG), `undecodable_image` (the compressed bytes do not decode),
/// `size` (the file's size is not the message's).
bool ToStripeImage(const image_t& msg, std::vector<uint8_t>* storage,
                   structured_light::ImageView* view, std::string* error);

/// The width and height a JPEG (its first SOFn marker) or PNG (IHDR) file states; false when the
/// bytes are neither or the header is cut short.
bool CompressedImageSize(const uint8_t* data, size_t size, bool png, int* width, int* height);

/// A profile as a message: one range_point_t per ProfilePoint, `columns` = the image's width,
/// quality = peak contrast / 255 (clamped to [0, 1]), FLAG_SATURATED from the point's flags.
range_profile_t ToRangeProfileMessage(int64_t utime, const std::string& source,
                                      const std::string& file_name,
                                      const structured_light::Profile& profile);

}  // namespace civnav::convert
