#include "civnav/convert/screen.h"

namespace civnav::convert {

std::optional<screen::ImageView> ToImageView(const image_t& msg) {
  screen::ImageView v;
  switch (msg.pixel_format) {
    case image_t::PIXEL_GRAY8:
      v.format = screen::PixelFormat::kGray8;
      break;
    case image_t::PIXEL_RGB8:
      v.format = screen::PixelFormat::kRgb8;
      break;
    case image_t::PIXEL_BGR8:
      v.format = screen::PixelFormat::kBgr8;
      break;
    case image_t::PIXEL_GRAY16:
      v.format = screen::PixelFormat::kGray16;
      break;
    default:
      return std::nullopt;
  }
  v.width = msg.width;
  v.height = msg.height;
  v.row_stride = msg.row_stride;
  v.data = msg.data.data();
  return v;
}

image_t ToImageMessage(int64_t utime, const std::string& source, int module, int width, int height,
                       std::vector<uint8_t> pixels) {
  image_t m{};
  m.utime = utime;
  m.source = source;
  m.module = module;
  m.width = width;
  m.height = height;
  m.row_stride = width;
  m.pixel_format = image_t::PIXEL_GRAY8;
  m.data = std::move(pixels);
  m.size = static_cast<int32_t>(m.data.size());
  return m;
}

}  // namespace civnav::convert
