#include "civnav/convert/structured_light.h"

#include <algorithm>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace civnav::convert {
namespace {

uint32_t BigEndian(const uint8_t* p, int bytes) {
  uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

bool PngSize(const uint8_t* d, size_t n, int* w, int* h) {
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  // Signature, then the IHDR chunk: length (4), "IHDR", width (4), height (4).
  if (n < 24 || std::memcmp(d, kSignature, 8) != 0 || std::memcmp(d + 12, "IHDR", 4) != 0)
    return false;
  const uint32_t ww = BigEndian(d + 16, 4), hh = BigEndian(d + 20, 4);
  if (ww == 0 || hh == 0 || ww > 0x7fffffffu || hh > 0x7fffffffu) return false;
  *w = static_cast<int>(ww);
  *h = static_cast<int>(hh);
  return true;
}

bool JpegSize(const uint8_t* d, size_t n, int* w, int* h) {
  if (n < 4 || d[0] != 0xff || d[1] != 0xd8) return false;  // SOI
  size_t i = 2;
  while (i + 4 <= n) {
    if (d[i] != 0xff) return false;
    const uint8_t marker = d[i + 1];
    if (marker == 0xff) {  // fill byte
      ++i;
      continue;
    }
    if (marker == 0xd8 || marker == 0x01 || (marker >= 0xd0 && marker <= 0xd7)) {
      i += 2;  // markers without a length
      continue;
    }
    const size_t length = BigEndian(d + i + 2, 2);
    if (length < 2) return false;
    // SOF0..SOF15 except DHT (c4), JPG (c8) and DAC (cc): precision (1), height (2), width (2).
    if (marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc) {
      if (i + 9 > n) return false;
      *h = static_cast<int>(BigEndian(d + i + 5, 2));
      *w = static_cast<int>(BigEndian(d + i + 7, 2));
      return *w > 0 && *h > 0;
    }
    if (marker == 0xda || marker == 0xd9) return false;  // scan or end before any frame header
    i += 2 + length;
  }
  return false;
}

}  // namespace

bool CompressedImageSize(const uint8_t* data, size_t size, bool png, int* width, int* height) {
  return png ? PngSize(data, size, width, height) : JpegSize(data, size, width, height);
}

bool ToStripeImage(const image_t& msg, std::vector<uint8_t>* storage,
                   structured_light::ImageView* view, std::string* error) {
  using Format = structured_light::ImageView::Format;
  structured_light::ImageView v;
  v.width = msg.width;
  v.height = msg.height;
  switch (msg.pixel_format) {
    case image_t::PIXEL_GRAY8:
    case image_t::PIXEL_RGB8:
    case image_t::PIXEL_BGR8:
      v.format = msg.pixel_format == image_t::PIXEL_GRAY8  ? Format::kGray8
                 : msg.pixel_format == image_t::PIXEL_RGB8 ? Format::kRgb8
                                                           : Format::kBgr8;
      v.stride = msg.row_stride;
      v.data = msg.data.data();
      *view = v;
      return true;
    case image_t::PIXEL_JPEG:
    case image_t::PIXEL_PNG:
      break;
    default:
      *error = "format: pixel format " + std::to_string(msg.pixel_format) +
               " is not read (GRAY8, RGB8, BGR8, JPEG and PNG are)";
      return false;
  }
  const bool png = msg.pixel_format == image_t::PIXEL_PNG;
  const char* const name = png ? "PNG" : "JPEG";
  int w = 0, h = 0;
  if (!CompressedImageSize(msg.data.data(), msg.data.size(), png, &w, &h)) {
    *error = std::string("undecodable_image: ") + name + " header not found in " +
             std::to_string(msg.data.size()) + " bytes";
    return false;
  }
  if (w != msg.width || h != msg.height) {
    *error = std::string("size: the ") + name + " file is " + std::to_string(w) + "x" +
             std::to_string(h) + ", the message says " + std::to_string(msg.width) + "x" +
             std::to_string(msg.height);
    return false;
  }
  cv::Mat decoded;
  try {
    const cv::Mat bytes(1, static_cast<int>(msg.data.size()), CV_8UC1,
                        const_cast<uint8_t*>(msg.data.data()));
    decoded = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    decoded.release();
  }
  if (decoded.empty()) {
    *error = std::string("undecodable_image: the ") + name + " data does not decode";
    return false;
  }
  if (decoded.depth() != CV_8U) {
    *error = std::string("format: a ") + std::to_string(8 * decoded.elemSize1()) + "-bit " + name +
             " (8-bit grey or colour is read)";
    return false;
  }
  if (decoded.channels() == 4) cv::cvtColor(decoded, decoded, cv::COLOR_BGRA2BGR);
  if (decoded.channels() == 2) cv::cvtColor(decoded, decoded, cv::COLOR_BGRA2GRAY);
  if (decoded.cols != msg.width || decoded.rows != msg.height ||
      (decoded.channels() != 1 && decoded.channels() != 3)) {
    *error = std::string("size: the ") + name + " data decodes to " + std::to_string(decoded.cols) +
             "x" + std::to_string(decoded.rows) + "x" + std::to_string(decoded.channels()) +
             ", the message says " + std::to_string(msg.width) + "x" + std::to_string(msg.height);
    return false;
  }
  const size_t row = static_cast<size_t>(decoded.cols) * decoded.channels();
  storage->resize(row * decoded.rows);
  for (int r = 0; r < decoded.rows; ++r)
    std::memcpy(storage->data() + row * r, decoded.ptr(r), row);
  v.format = decoded.channels() == 1 ? Format::kGray8 : Format::kBgr8;
  v.stride = static_cast<int>(row);
  v.data = storage->data();
  *view = v;
  return true;
}

range_profile_t ToRangeProfileMessage(int64_t utime, const std::string& source,
                                      const std::string& file_name,
                                      const structured_light::Profile& profile) {
  range_profile_t m{};
  m.utime = utime;
  m.source = source;
  m.file_name = file_name;
  m.columns = static_cast<int32_t>(profile.columns);
  m.points.reserve(profile.points.size());
  for (const auto& q : profile.points) {
    range_point_t p{};
    p.column = q.column;
    p.u_px = q.u_px;
    p.v_px = q.v_px;
    p.X_m = q.camera.x();
    p.Y_m = q.camera.y();
    p.Z_m = q.camera.z();
    p.x_m = q.x_m;
    p.z_m = q.z_m;
    p.resolution_m = q.resolution_m;
    p.quality = static_cast<float>(std::clamp(q.peak_contrast / 255.0, 0.0, 1.0));
    p.peak_contrast = static_cast<float>(q.peak_contrast);
    p.width_px = static_cast<float>(q.width_px);
    p.flags = (q.flags & structured_light::kSaturated) ? range_point_t::FLAG_SATURATED : 0;
    m.points.push_back(p);
  }
  m.n_points = static_cast<int32_t>(m.points.size());
  return m;
}

}  // namespace civnav::convert
