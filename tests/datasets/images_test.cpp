// ImageSequence: folders in natural order, files in the order given, JPEG/PNG kept as files,
// others decoded, unreadable images skipped with their number kept, and a video's frames.
#include "civnav/datasets/images.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

namespace civnav::datasets {
namespace {

namespace fs = std::filesystem;

struct TempDir {
  TempDir() : path(fs::temp_directory_path() / ("civnav_images_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string operator/(const std::string& f) const { return (path / f).string(); }
  fs::path path;
};

std::vector<ImageRecord> ReadAll(ImageSequence* s, std::vector<std::string>* skipped) {
  std::vector<ImageRecord> out;
  ImageRecord r;
  std::string why;
  for (;;) {
    const auto st = s->Next(&r, &why);
    if (st == ImageSequence::Status::kEnd) return out;
    if (st == ImageSequence::Status::kSkipped)
      skipped->push_back(why);
    else
      out.push_back(r);
  }
}

TEST(ImageSequence, FolderNaturallySortedJpegPngKeptOthersDecoded) {
  TempDir d;
  const cv::Mat grey(6, 8, CV_8UC1, cv::Scalar(40));
  cv::Mat colour(6, 8, CV_8UC3, cv::Scalar(1, 2, 3));
  ASSERT_TRUE(cv::imwrite(d / "f10.png", grey));
  ASSERT_TRUE(cv::imwrite(d / "f2.JPG", colour));
  ASSERT_TRUE(cv::imwrite(d / "f1.bmp", colour));
  std::ofstream(d / "f3.png") << "broken";
  std::ofstream(d / "readme.txt") << "not an image";
  ImageSequence s({d.path.string()});
  std::vector<std::string> skipped;
  const auto images = ReadAll(&s, &skipped);
  ASSERT_EQ(images.size(), 3u);
  ASSERT_EQ(skipped.size(), 1u);
  EXPECT_NE(skipped[0].find("f3.png"), std::string::npos);
  EXPECT_EQ(images[0].file_name, "f1.bmp");
  EXPECT_EQ(images[0].index, 0);
  EXPECT_EQ(images[0].encoding, ImageRecord::Encoding::kRaw);
  EXPECT_EQ(images[0].channels, 3);
  ASSERT_EQ(images[0].bytes.size(), 6u * 8 * 3);
  EXPECT_EQ(images[0].bytes[0], 1);
  EXPECT_EQ(images[0].bytes[2], 3);
  EXPECT_EQ(images[1].file_name, "f2.JPG");
  EXPECT_EQ(images[1].encoding, ImageRecord::Encoding::kJpeg);
  EXPECT_EQ(images[1].bytes[0], 0xff);  // the file itself
  EXPECT_EQ(images[2].file_name, "f10.png");
  EXPECT_EQ(images[2].index, 3);  // f3's number is used up
  EXPECT_EQ(images[2].encoding, ImageRecord::Encoding::kPng);
  EXPECT_EQ(images[2].channels, 1);
  EXPECT_EQ(images[2].width, 8);
  EXPECT_EQ(images[2].height, 6);
  // Decoded on request: the same images as raw pixels.
  ImageSequence raw({d.path.string()}, true);
  skipped.clear();
  const auto decoded = ReadAll(&raw, &skipped);
  ASSERT_EQ(decoded.size(), 3u);
  EXPECT_EQ(decoded[1].encoding, ImageRecord::Encoding::kRaw);
  EXPECT_EQ(decoded[1].bytes.size(), 6u * 8 * 3);
  EXPECT_EQ(decoded[2].encoding, ImageRecord::Encoding::kRaw);
  ASSERT_EQ(decoded[2].bytes.size(), 6u * 8);
  EXPECT_EQ(decoded[2].bytes[0], 40);
}

TEST(ImageSequence, FilesInTheOrderGivenAndMissingInputsRefused) {
  TempDir d;
  const cv::Mat grey(4, 4, CV_8UC1, cv::Scalar(7));
  ASSERT_TRUE(cv::imwrite(d / "b.png", grey));
  ASSERT_TRUE(cv::imwrite(d / "a.png", grey));
  ImageSequence s({d / "b.png", d / "a.png"});
  std::vector<std::string> skipped;
  const auto images = ReadAll(&s, &skipped);
  ASSERT_EQ(images.size(), 2u);
  EXPECT_EQ(images[0].file_name, "b.png");
  EXPECT_EQ(images[1].file_name, "a.png");
  EXPECT_THROW(ImageSequence({d / "none.png"}), std::runtime_error);
  EXPECT_THROW(ImageSequence(std::vector<std::string>{}), std::runtime_error);
  fs::create_directories(d.path / "empty");
  EXPECT_THROW(ImageSequence({d / "empty"}), std::runtime_error);
  std::ofstream(d / "x.dat") << "neither an image nor a video";
  EXPECT_THROW(ImageSequence({d / "x.dat"}), std::runtime_error);
}

TEST(ImageSequence, EveryFrameOfAVideo) {
  TempDir d;
  const std::string path = d / "clip.avi";
  {
    cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, cv::Size(32, 24));
    if (!w.isOpened()) GTEST_SKIP() << "OpenCV cannot write an MJPG AVI here";
    for (int i = 0; i < 5; ++i) w.write(cv::Mat(24, 32, CV_8UC3, cv::Scalar(40 * i, 0, 0)));
  }
  ImageSequence s({path, path});
  std::vector<std::string> skipped;
  const auto frames = ReadAll(&s, &skipped);
  ASSERT_EQ(frames.size(), 10u);
  EXPECT_TRUE(skipped.empty());
  EXPECT_EQ(frames[0].file_name, "clip.avi#0");
  EXPECT_EQ(frames[4].file_name, "clip.avi#4");
  EXPECT_EQ(frames[5].file_name, "clip.avi#0");
  EXPECT_EQ(frames[9].index, 9);
  EXPECT_EQ(frames[3].encoding, ImageRecord::Encoding::kRaw);
  EXPECT_EQ(frames[3].width, 32);
  EXPECT_EQ(frames[3].channels, 3);
  EXPECT_NEAR(frames[3].bytes[0], 120, 8);  // blue of frame 3 (MJPEG is lossy)
}

}  // namespace
}  // namespace civnav::datasets
