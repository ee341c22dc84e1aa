#include "civnav/datasets/files.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace civnav::datasets {
namespace {

namespace fs = std::filesystem;

TEST(NaturalLessTest, DigitRunsCompareByValue) {
  std::vector<std::string> v{"img10.png", "img2.png", "img1.png", "img002.png", "a", "img1b.png"};
  std::sort(v.begin(), v.end(), NaturalLess);
  EXPECT_EQ(v, (std::vector<std::string>{"a", "img1.png", "img1b.png", "img002.png", "img2.png",
                                         "img10.png"}));
}

TEST(NaturalLessTest, IsAStrictWeakOrder) {
  EXPECT_FALSE(NaturalLess("x7", "x7"));
  EXPECT_TRUE(NaturalLess("x07", "x7") != NaturalLess("x7", "x07"));
  // Digit runs longer than any integer type compare correctly.
  EXPECT_TRUE(NaturalLess("f99999999999999999999999", "f100000000000000000000000"));
}

TEST(ListFilesNaturallyTest, FiltersByExtensionAndSorts) {
  const fs::path dir = fs::path(CIVNAV_BINARY_DIR) / "datasets_files_test";
  fs::remove_all(dir);
  fs::create_directories(dir / "sub.png");
  for (const char* n : {"f10.PNG", "f9.png", "f1.jpg", "notes.txt"}) std::ofstream(dir / n) << "x";
  const auto got = ListFilesNaturally(dir.string(), {".png", ".jpg"});
  ASSERT_EQ(got.size(), 3u);  // the folder named sub.png and notes.txt are left out
  EXPECT_EQ(fs::path(got[0]).filename(), "f1.jpg");
  EXPECT_EQ(fs::path(got[1]).filename(), "f9.png");
  EXPECT_EQ(fs::path(got[2]).filename(), "f10.PNG");
  EXPECT_EQ(ListFilesNaturally(dir.string(), {}).size(), 4u);
}

TEST(ListFilesNaturallyTest, MissingFolderNamesIt) {
  try {
    ListFilesNaturally("/nonexistent/civnav-folder", {});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/civnav-folder"), std::string::npos);
  }
}

}  // namespace
}  // namespace civnav::datasets
