// A sequence of camera images from a folder, a list of image files or a video: what
// `civnav-import images` reads (no LCM here).
//
// Each input is, in the order given:
//   a folder   its image files (extensions below, any case), sorted naturally by name
//              (ListFilesNaturally: img2 before img10);
//   an image   .jpg .jpeg .png (kept as the file's bytes, compressed: decoded once to check them
//              and learn the size) or .bmp .tif .tiff .pgm .ppm .pnm (decoded to 8-bit grey or
//              BGR);
//   a video    any other existing file that OpenCV's videoio opens (.avi, .mp4, .mkv, ...): every
//              frame, decoded to BGR.
// The images are numbered 0, 1, ... over all inputs in that order; an image that cannot be read
// keeps its number (so that a frame's time does not depend on its neighbours being readable) and
// is reported as skipped.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace civnav::datasets {

struct ImageRecord {
  enum class Encoding { kRaw, kJpeg, kPng };
  int64_t index = 0;      // 0-based over the whole sequence, skipped images included
  std::string file_name;  // the file's name without its folder; a video frame: "clip.avi#17"
  Encoding encoding = Encoding::kRaw;
  int width = 0, height = 0;
  int channels = 1;            // 1 (grey) or 3 (colour: BGR order when raw)
  std::vector<uint8_t> bytes;  // raw: rows packed, width * channels bytes each; else the file
};

/// The lower-case extensions taken as image files (with the dot).
const std::vector<std::string>& ImageExtensions();

class ImageSequence {
 public:
  enum class Status { kImage, kSkipped, kEnd };

  /// Throws std::runtime_error naming the input when one does not exist, a folder cannot be listed
  /// or holds no image, or a non-image file does not open as a video.
  explicit ImageSequence(const std::vector<std::string>& inputs, bool decode = false);
  ~ImageSequence();
  ImageSequence(const ImageSequence&) = delete;
  ImageSequence& operator=(const ImageSequence&) = delete;

  /// The next image (kImage, in *out), an unreadable one (kSkipped, the reason in *why, naming the
  /// file; its number is used up), or the end.
  Status Next(ImageRecord* out, std::string* why);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace civnav::datasets
