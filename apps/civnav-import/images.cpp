// civnav-import images: image files or a video -> image_t messages.
//
//   civnav-import images FOLDER_OR_FILES_OR_VIDEO... --out URL|PATH [--fps F] [--start-utime U]
//                        [--source NAME] [--channel NAME] [--decode true|false]
//
// The inputs (libs/datasets images.h): a folder (its image files in natural order of their names),
// one or more image files in the order given, or a video (every frame); any mix, in the order
// given. Image i (0-based over all inputs) gets utime = U + round(i * 1e6 / F) (defaults U = 0,
// F = 10 Hz), source = NAME (default "camera": the camera's name), file_name = the image's file
// name ("clip.avi#17" for frame 17 of a video), module = -1, on CIVNAV_STRIPE_IMAGES (the default
// of stripe-to-scan's [channels] images). JPEG and PNG files are sent as they are (PIXEL_JPEG,
// PIXEL_PNG: the file's bytes), or decoded to raw pixels with --decode true; other image files and
// video frames as raw GRAY8 or BGR8 pixels.
// An image that cannot be read is reported and skipped; its utime slot stays unused.
#include <cmath>
#include <iostream>

#include <civnav/image_t.hpp>

#include "civnav/datasets/images.h"
#include "importer.h"

namespace civnav::import {

int ImportImages(const std::vector<std::string>& args) {
  const Args a =
      ParseArgs(args, {"--out", "--fps", "--start-utime", "--source", "--channel", "--decode"});
  if (a.positional.empty()) throw StartupError("images takes a folder, image files or a video");
  if (!a.Has("--out")) throw StartupError("--out is required");
  double fps = 10;
  if (a.Has("--fps") && (!ParseReal(a.Get("--fps", ""), &fps) || !(fps > 0) || fps > 1e6))
    throw StartupError("--fps '" + a.Get("--fps", "") + "' is not a rate in (0, 1e6] Hz");
  long long start = 0;
  if (a.Has("--start-utime") &&
      (!ParseInt(a.Get("--start-utime", ""), &start) || start < 0 || start >= (1LL << 62)))
    throw StartupError("--start-utime '" + a.Get("--start-utime", "") +
                       "' is not a utime in [0, 2^62) microseconds");
  const std::string source = a.Get("--source", "camera");
  if (source.empty()) throw StartupError("--source needs a non-empty name");
  const std::string channel = a.Get("--channel", "CIVNAV_STRIPE_IMAGES");
  const std::string decode_text = a.Get("--decode", "false");
  if (decode_text != "true" && decode_text != "false")
    throw StartupError("--decode '" + decode_text + "' is neither true nor false");
  const bool decode = decode_text == "true";
  std::unique_ptr<datasets::ImageSequence> images;
  try {
    images = std::make_unique<datasets::ImageSequence>(a.positional, decode);
  } catch (const std::runtime_error& e) {
    throw StartupError(e.what());
  }
  Output out(a.Get("--out", ""));
  uint64_t written = 0, skipped = 0;
  datasets::ImageRecord r;
  std::string why;
  image_t m{};
  m.source = source;
  m.module = -1;
  for (;;) {
    const auto status = images->Next(&r, &why);
    if (status == datasets::ImageSequence::Status::kEnd) break;
    if (status == datasets::ImageSequence::Status::kSkipped) {
      std::cerr << "civnav-import images: " << why << " (skipped)\n";
      ++skipped;
      continue;
    }
    m.utime = start + std::llround(static_cast<double>(r.index) * 1e6 / fps);
    m.file_name = r.file_name;
    m.width = r.width;
    m.height = r.height;
    switch (r.encoding) {
      case datasets::ImageRecord::Encoding::kJpeg:
        m.pixel_format = image_t::PIXEL_JPEG;
        m.row_stride = 0;
        break;
      case datasets::ImageRecord::Encoding::kPng:
        m.pixel_format = image_t::PIXEL_PNG;
        m.row_stride = 0;
        break;
      case datasets::ImageRecord::Encoding::kRaw:
        m.pixel_format = r.channels == 1 ? image_t::PIXEL_GRAY8 : image_t::PIXEL_BGR8;
        m.row_stride = r.width * r.channels;
        break;
    }
    m.data = std::move(r.bytes);
    m.size = static_cast<int32_t>(m.data.size());
    out.Write(channel, m);
    ++written;
  }
  std::cout << "civnav-import images: images " << written << ", skipped " << skipped << " -> "
            << a.Get("--out", "") << " (" << channel << ", " << fps << " Hz from utime " << start
            << ")\n";
  return 0;
}

}  // namespace civnav::import
