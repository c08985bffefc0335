// The frame-folder listing shared by the file camera and `posegraph track`.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "hal/file/frame_folder.h"
#include "tests/test_support.h"

using namespace posegraph::hal;
namespace fs = std::filesystem;

namespace {

struct TempFolder : posegraph::test::TempFolder {
  void touch(const std::string& name, const std::string& bytes = "x") const {
    std::ofstream(path / name, std::ios::binary) << bytes;
  }
};

TEST(FrameFolder, ListsPngAndJpegInNameOrderAnyCase) {
  TempFolder d;
  d.touch("frame_00002.JPG");
  d.touch("frame_00000.png", "12345");
  d.touch("frame_00001.jpeg");
  d.touch("notes.txt");
  d.touch("frame_00003.png.bak");
  fs::create_directory(d.path / "sub.png");  // a folder is not a frame
  const FrameFolder f = list_frame_folder(d.path.string());
  ASSERT_EQ(f.problem, FrameFolder::Problem::None) << f.message;
  ASSERT_EQ(f.files.size(), 3u);
  EXPECT_EQ(fs::path(f.files[0]).filename(), "frame_00000.png");
  EXPECT_EQ(fs::path(f.files[1]).filename(), "frame_00001.jpeg");
  EXPECT_EQ(fs::path(f.files[2]).filename(), "frame_00002.JPG");
  EXPECT_EQ(f.largest_bytes, 5u);
}

TEST(FrameFolder, EmptyFolderNamesTheFolder) {
  TempFolder d;
  d.touch("readme.txt");
  const FrameFolder f = list_frame_folder(d.path.string());
  EXPECT_EQ(f.problem, FrameFolder::Problem::NoFrames);
  EXPECT_TRUE(f.files.empty());
  EXPECT_NE(f.message.find(d.path.string()), std::string::npos) << f.message;
  EXPECT_NE(f.message.find("no PNG or JPEG"), std::string::npos) << f.message;
}

TEST(FrameFolder, MissingFolderIsUnreadableAndNamed) {
  const std::string missing = "/nonexistent-posegraph-frames";
  const FrameFolder f = list_frame_folder(missing);
  EXPECT_EQ(f.problem, FrameFolder::Problem::Unreadable);
  EXPECT_NE(f.message.find(missing), std::string::npos) << f.message;
}

TEST(FrameFolder, ImageNames) {
  EXPECT_TRUE(is_frame_image("a/b.PNG"));
  EXPECT_TRUE(is_frame_image("b.jpeg"));
  EXPECT_FALSE(is_frame_image("b.gif"));
  EXPECT_FALSE(is_frame_image("png"));
}

}  // namespace
