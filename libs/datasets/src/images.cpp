#include "civnav/datasets/images.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>

#include "civnav/datasets/files.h"

namespace civnav::datasets {

namespace fs = std::filesystem;

namespace {

std::string LowerExtension(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

bool IsImageFile(const fs::path& p) {
  const auto& ex = ImageExtensions();
  return std::find(ex.begin(), ex.end(), LowerExtension(p)) != ex.end();
}

// 8-bit, 1 or 3 channels, packed rows; false with the reason otherwise.
bool Pack(cv::Mat m, ImageRecord* out, std::string* why) {
  if (m.depth() != CV_8U) {
    *why = "is " + std::to_string(8 * m.elemSize1()) + "-bit (8-bit grey or colour is read)";
    return false;
  }
  if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2BGR);
  if (m.channels() == 2) cv::cvtColor(m, m, cv::COLOR_BGRA2GRAY);
  if (m.channels() != 1 && m.channels() != 3) {
    *why = "has " + std::to_string(m.channels()) + " channels";
    return false;
  }
  out->width = m.cols;
  out->height = m.rows;
  out->channels = m.channels();
  const size_t row = static_cast<size_t>(m.cols) * m.channels();
  out->bytes.resize(row * m.rows);
  for (int r = 0; r < m.rows; ++r) std::memcpy(out->bytes.data() + row * r, m.ptr(r), row);
  return true;
}

bool ReadImageFile(const fs::path& path, bool decode, ImageRecord* out, std::string* why) {
  std::ifstream in(path, std::ios::binary);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) {
    *why = "cannot be read";
    return false;
  }
  if (bytes.empty()) {
    *why = "is empty";
    return false;
  }
  cv::Mat decoded;
  try {
    decoded = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, bytes.data()),
                           cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    decoded.release();
  }
  if (decoded.empty()) {
    *why = "does not decode as an image";
    return false;
  }
  const std::string ext = LowerExtension(path);
  const bool jpeg = ext == ".jpg" || ext == ".jpeg";
  const bool png = ext == ".png";
  if (!Pack(decoded, out, why)) return false;
  if ((jpeg || png) && !decode) {
    // Kept as the file: the bytes the camera (or the tool) wrote, decoded by the reader.
    out->encoding = jpeg ? ImageRecord::Encoding::kJpeg : ImageRecord::Encoding::kPng;
    out->bytes = std::move(bytes);
  } else {
    out->encoding = ImageRecord::Encoding::kRaw;
  }
  return true;
}

}  // namespace

const std::vector<std::string>& ImageExtensions() {
  static const std::vector<std::string> e = {".jpg",  ".jpeg", ".png", ".bmp", ".tif",
                                             ".tiff", ".pgm",  ".ppm", ".pnm"};
  return e;
}

struct ImageSequence::Impl {
  struct Item {
    fs::path path;
    bool video = false;
  };
  std::vector<Item> items;
  bool decode = false;
  size_t next_item = 0;
  int64_t index = 0;
  cv::VideoCapture video;  // open while its item is being read
  int64_t video_frame = 0;
};

// Videos are read through FFmpeg only: OpenCV's other backends (GStreamer first) are tried in turn
// on a file FFmpeg refuses, and they load plugins that leak (LeakSanitizer reports libusb's device
// list) and print errors for what is simply not a video.
constexpr int kVideoBackend = cv::CAP_FFMPEG;

ImageSequence::ImageSequence(const std::vector<std::string>& inputs, bool decode)
    : impl_(std::make_unique<Impl>()) {
  impl_->decode = decode;
  if (inputs.empty()) throw std::runtime_error("no input folder, image or video given");
  for (const std::string& in : inputs) {
    std::error_code ec;
    const fs::path p(in);
    if (fs::is_directory(p, ec)) {
      const auto files = ListFilesNaturally(in, ImageExtensions());
      if (files.empty()) throw std::runtime_error(in + ": the folder holds no image file");
      for (const auto& f : files) impl_->items.push_back({f, false});
    } else if (fs::is_regular_file(p, ec)) {
      if (IsImageFile(p)) {
        impl_->items.push_back({p, false});
      } else {
        cv::VideoCapture probe;
        bool opened = false;
        try {
          opened = probe.open(in, kVideoBackend);
        } catch (const cv::Exception&) {
          opened = false;
        }
        if (!opened)
          throw std::runtime_error(in +
                                   ": neither an image file (by its extension) nor a video "
                                   "that OpenCV opens");
        impl_->items.push_back({p, true});
      }
    } else {
      throw std::runtime_error(in + ": no such file or folder");
    }
  }
}

ImageSequence::~ImageSequence() = default;

ImageSequence::Status ImageSequence::Next(ImageRecord* out, std::string* why) {
  Impl& s = *impl_;
  while (s.next_item < s.items.size()) {
    const Impl::Item& item = s.items[s.next_item];
    if (!item.video) {
      ++s.next_item;
      ImageRecord r;
      r.index = s.index++;
      r.file_name = item.path.filename().string();
      std::string reason;
      if (!ReadImageFile(item.path, s.decode, &r, &reason)) {
        *why = item.path.string() + ": " + reason;
        return Status::kSkipped;
      }
      *out = std::move(r);
      return Status::kImage;
    }
    if (!s.video.isOpened()) {
      s.video_frame = 0;
      bool opened = false;
      try {
        opened = s.video.open(item.path.string(), kVideoBackend);
      } catch (const cv::Exception&) {
        opened = false;
      }
      if (!opened) {
        ++s.next_item;
        *why = item.path.string() + ": the video no longer opens";
        return Status::kSkipped;
      }
    }
    cv::Mat frame;
    bool got = false;
    try {
      got = s.video.read(frame) && !frame.empty();
    } catch (const cv::Exception&) {
      got = false;
    }
    if (!got) {  // the end of this video
      s.video.release();
      ++s.next_item;
      continue;
    }
    ImageRecord r;
    r.index = s.index++;
    r.file_name = item.path.filename().string() + "#" + std::to_string(s.video_frame++);
    r.encoding = ImageRecord::Encoding::kRaw;
    std::string reason;
    if (!Pack(frame, &r, &reason)) {
      *why = item.path.string() + " frame " + r.file_name + ": " + reason;
      return Status::kSkipped;
    }
    *out = std::move(r);
    return Status::kImage;
  }
  return Status::kEnd;
}

}  // namespace civnav::datasets
