// Camera backends: file replay (folder and video), the scripted mock, and libcamera on a
// machine without a camera. No assertion depends on real elapsed time. Built without OpenCV
// (a cross build), the file camera is a stub and only that is tested of it.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#if POSEGRAPH_HAVE_OPENCV
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#endif
#include <array>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "hal/camera.h"
#include "hal/file/file_camera.h"
#include "hal/libcamera/libcamera_camera.h"
#include "hal/mock/mock_camera.h"
#include "hal/mock/mock_clock.h"
#include "hal/system/system_clock.h"

using namespace posegraph;
using namespace posegraph::hal;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

constexpr std::uint64_t kSecond = 1'000'000'000;

#if POSEGRAPH_HAVE_OPENCV
// A fresh folder removed at the end of the test.
struct TempDir {
  fs::path path;
  TempDir() {
    static int counter = 0;
    path = fs::temp_directory_path() /
           ("posegraph_hal_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

#endif

using Bgr = std::array<std::uint8_t, 3>;

// The colour of frame i: distinct per index and exactly preserved by resizing a flat image.
Bgr colour(int i) {
  return {static_cast<unsigned char>(20 * i + 10), static_cast<unsigned char>(200 - 20 * i),
          static_cast<unsigned char>(7 * i + 3)};
}

#if POSEGRAPH_HAVE_OPENCV
// Writes n flat frames of w x h as frame_00000.png ... (in reverse order, so the replay
// order must come from the names) and one file that is not a frame.
void write_frames(const fs::path& dir, int n, int w, int h) {
  for (int i = n - 1; i >= 0; --i) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.png", i);
    const cv::Mat m(h, w, CV_8UC3, cv::Scalar(colour(i)[0], colour(i)[1], colour(i)[2]));
    ASSERT_TRUE(cv::imwrite((dir / name).string(), m));
  }
  std::ofstream(dir / "notes.txt") << "not a frame\n";
}
#endif

Bgr pixel(const Frame& f, int x, int y) {
  const std::uint8_t* p = f.view.planes[0] + static_cast<std::size_t>(y) * f.view.strides[0] +
                          static_cast<std::size_t>(x) * 3;
  return {p[0], p[1], p[2]};
}

// The frame index whose colour matches f's centre (tolerance for lossy video), or -1.
int frame_index(const Frame& f, int n, int tolerance = 0) {
  const Bgr c = pixel(f, f.view.width / 2, f.view.height / 2);
  for (int i = 0; i < n; ++i) {
    bool ok = true;
    for (int k = 0; k < 3; ++k) ok = ok && std::abs(int{c[k]} - int{colour(i)[k]}) <= tolerance;
    if (ok) return i;
  }
  return -1;
}

CameraConfig config(int w, int h) {
  CameraConfig c;
  c.width = w;
  c.height = h;
  return c;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// FileCamera
#if POSEGRAPH_HAVE_OPENCV

TEST(FileCamera, ReplaysFolderInNameOrderAtTheRequestedSize) {
  TempDir dir;
  write_frames(dir.path, 4, 32, 24);
  FileCamera cam({.path = dir.path.string(), .realtime = false, .loop = false});
  ASSERT_EQ(cam.start(config(64, 48)), CameraStatus::Ok) << cam.message();
  EXPECT_EQ(cam.frame_count(), 4u);
  for (int i = 0; i < 4; ++i) {
    Frame f;
    ASSERT_EQ(cam.next_frame(f, 100ms), CameraStatus::Ok) << cam.message();
    EXPECT_EQ(f.view.format, PixelFormat::BGR24);
    EXPECT_EQ(f.view.width, 64);
    EXPECT_EQ(f.view.height, 48);
    EXPECT_GE(f.view.strides[0], 64 * 3);
    EXPECT_EQ(f.sequence, static_cast<std::uint64_t>(i));
    EXPECT_EQ(frame_index(f, 4), i);
    EXPECT_EQ(pixel(f, 63, 47), colour(i));  // the whole resized frame, corners included
    cam.release(f);
    EXPECT_EQ(f.slot, -1);
  }
  Frame f;
  EXPECT_EQ(cam.next_frame(f, 100ms), CameraStatus::EndOfStream);
  EXPECT_EQ(cam.next_frame(f, 100ms), CameraStatus::EndOfStream);
  EXPECT_NE(cam.message().find("end of"), std::string::npos) << cam.message();
}

TEST(FileCamera, LoopRestartsAtTheFirstFrame) {
  TempDir dir;
  write_frames(dir.path, 3, 16, 16);
  FileCamera cam({.path = dir.path.string(), .realtime = false, .loop = true});
  ASSERT_EQ(cam.start(config(16, 16)), CameraStatus::Ok) << cam.message();
  for (int i = 0; i < 8; ++i) {
    Frame f;
    ASSERT_EQ(cam.next_frame(f, 100ms), CameraStatus::Ok) << cam.message();
    EXPECT_EQ(frame_index(f, 3), i % 3) << "frame " << i;
    cam.release(f);
  }
}

TEST(FileCamera, LoopReplaysTheFramesKeptFromTheFirstPass) {
  TempDir dir;
  write_frames(dir.path, 3, 32, 24);
  FileCamera cam({.path = dir.path.string(), .realtime = false, .loop = true});
  ASSERT_EQ(cam.start(config(64, 48)), CameraStatus::Ok) << cam.message();
  for (int i = 0; i < 3; ++i) {
    Frame f;
    ASSERT_EQ(cam.next_frame(f, 100ms), CameraStatus::Ok) << cam.message();
    cam.release(f);
  }
  // The first pass decoded every file: later passes no longer read the folder.
  for (int i = 0; i < 3; ++i) fs::remove(dir.path / ("frame_0000" + std::to_string(i) + ".png"));
  for (int i = 3; i < 10; ++i) {
    Frame f;
    ASSERT_EQ(cam.next_frame(f, 100ms), CameraStatus::Ok) << cam.message();
    EXPECT_EQ(f.sequence, static_cast<std::uint64_t>(i));
    EXPECT_EQ(f.view.width, 64);
    EXPECT_EQ(frame_index(f, 3), i % 3) << "frame " << i;
    EXPECT_EQ(pixel(f, 63, 47), colour(i % 3));  // kept at the configured size
    cam.release(f);
  }
  // A restart forgets them and lists the folder again, which no longer holds a frame.
  EXPECT_EQ(cam.start(config(64, 48)), CameraStatus::NoCamera);
}

TEST(FileCamera, LoopWithABrokenFrameReportsItOnEveryPass) {
  TempDir dir;
  write_frames(dir.path, 3, 16, 16);
  std::ofstream(dir.path / "frame_00001.png", std::ios::trunc) << "this is not a PNG";
  FileCamera cam({.path = dir.path.string(), .realtime = false, .loop = true});
  ASSERT_EQ(cam.start(config(16, 16)), CameraStatus::Ok);
  for (int pass = 0; pass < 3; ++pass) {
    Frame f;
    ASSERT_EQ(cam.next_frame(f, 10ms), CameraStatus::Ok) << "pass " << pass;
    EXPECT_EQ(frame_index(f, 3), 0);
    cam.release(f);
    EXPECT_EQ(cam.next_frame(f, 10ms), CameraStatus::BadFrame) << "pass " << pass;
    ASSERT_EQ(cam.next_frame(f, 10ms), CameraStatus::Ok) << "pass " << pass;
    EXPECT_EQ(frame_index(f, 3), 2);
    cam.release(f);
  }
}

TEST(FileCamera, PathFromCameraConfigIdWhenOptionsHaveNone) {
  TempDir dir;
  write_frames(dir.path, 2, 16, 16);
  FileCamera cam({.path = "", .realtime = false});
  CameraConfig cfg = config(16, 16);
  cfg.id = dir.path.string();
  ASSERT_EQ(cam.start(cfg), CameraStatus::Ok) << cam.message();
  Frame f;
  ASSERT_EQ(cam.next_frame(f, 100ms), CameraStatus::Ok);
  EXPECT_EQ(frame_index(f, 2), 0);
}

TEST(FileCamera, RealtimePacingFollowsTheMockClock) {
  TempDir dir;
  write_frames(dir.path, 5, 16, 16);
  MockClock clock(5 * kSecond);
  FileCamera cam({.path = dir.path.string(), .realtime = true, .fps = 10, .clock = &clock});
  ASSERT_EQ(cam.start(config(16, 16)), CameraStatus::Ok) << cam.message();
  EXPECT_DOUBLE_EQ(cam.fps(), 10.0);
  const std::uint64_t period = kSecond / 10;

  Frame f;
  ASSERT_EQ(cam.next_frame(f, 1000ms), CameraStatus::Ok);
  EXPECT_EQ(f.timestamp_ns, 5 * kSecond);
  EXPECT_EQ(frame_index(f, 5), 0);
  cam.release(f);
  // Not due yet on the mock clock: Timeout at once, however long the caller would wait.
  EXPECT_EQ(cam.next_frame(f, 1000ms), CameraStatus::Timeout);
  clock.advance(99ms);
  EXPECT_EQ(cam.next_frame(f, 1000ms), CameraStatus::Timeout);
  clock.advance(1ms);
  ASSERT_EQ(cam.next_frame(f, 1000ms), CameraStatus::Ok);
  EXPECT_EQ(f.timestamp_ns, 5 * kSecond + period);
  EXPECT_EQ(frame_index(f, 5), 1);  // the frame decoded during the timeouts, not skipped
  cam.release(f);
  // Fetched a little late: still stamped on the schedule.
  clock.advance(130ms);
  ASSERT_EQ(cam.next_frame(f, 1000ms), CameraStatus::Ok);
  EXPECT_EQ(f.timestamp_ns, 5 * kSecond + 2 * period);
  cam.release(f);
  // More than a period late: stamped now, and the schedule restarts there (no burst).
  clock.set_ns(7 * kSecond);
  ASSERT_EQ(cam.next_frame(f, 1000ms), CameraStatus::Ok);
  EXPECT_EQ(f.timestamp_ns, 7 * kSecond);
  cam.release(f);
  EXPECT_EQ(cam.next_frame(f, 1000ms), CameraStatus::Timeout);
  clock.advance(100ms);
  ASSERT_EQ(cam.next_frame(f, 1000ms), CameraStatus::Ok);
  EXPECT_EQ(f.timestamp_ns, 7 * kSecond + period);
}

TEST(FileCamera, NotRealtimeStampsWithTheClock) {
  TempDir dir;
  write_frames(dir.path, 2, 16, 16);
  MockClock clock(42);
  FileCamera cam({.path = dir.path.string(), .realtime = false, .clock = &clock});
  ASSERT_EQ(cam.start(config(16, 16)), CameraStatus::Ok);
  Frame a, b;
  ASSERT_EQ(cam.next_frame(a, 0ms), CameraStatus::Ok);
  ASSERT_EQ(cam.next_frame(b, 0ms), CameraStatus::Ok);  // no pacing, clock not moved
  EXPECT_EQ(a.timestamp_ns, 42u);
  EXPECT_EQ(b.timestamp_ns, 42u);
}

TEST(FileCamera, MissingPathIsNoCameraNamingThePath) {
  const std::string path = "/nonexistent/posegraph/replay_frames";
  FileCamera cam({.path = path});
  EXPECT_EQ(cam.start(config(64, 48)), CameraStatus::NoCamera);
  EXPECT_NE(cam.message().find(path), std::string::npos) << cam.message();
  Frame f;
  EXPECT_EQ(cam.next_frame(f, 10ms), CameraStatus::Error);  // not started: no crash
}

TEST(FileCamera, FolderWithoutFramesIsNoCamera) {
  TempDir dir;
  std::ofstream(dir.path / "readme.txt") << "nothing here\n";
  FileCamera cam({.path = dir.path.string()});
  EXPECT_EQ(cam.start(config(64, 48)), CameraStatus::NoCamera);
  EXPECT_NE(cam.message().find(dir.path.string()), std::string::npos) << cam.message();
}

TEST(FileCamera, UndecodableImageIsBadFrameAndSkipped) {
  TempDir dir;
  write_frames(dir.path, 3, 16, 16);
  std::ofstream(dir.path / "frame_00001.png", std::ios::trunc) << "this is not a PNG";
  FileCamera cam({.path = dir.path.string(), .realtime = false, .loop = false});
  ASSERT_EQ(cam.start(config(16, 16)), CameraStatus::Ok);
  Frame f;
  ASSERT_EQ(cam.next_frame(f, 10ms), CameraStatus::Ok);
  EXPECT_EQ(frame_index(f, 3), 0);
  cam.release(f);
  EXPECT_EQ(cam.next_frame(f, 10ms), CameraStatus::BadFrame);
  EXPECT_NE(cam.message().find("frame_00001.png"), std::string::npos) << cam.message();
  ASSERT_EQ(cam.next_frame(f, 10ms), CameraStatus::Ok);
  EXPECT_EQ(frame_index(f, 3), 2);
}

TEST(FileCamera, OneFrameHeldWhileTheNextDecodesAndNoMore) {
  TempDir dir;
  write_frames(dir.path, 4, 16, 16);
  FileCamera cam({.path = dir.path.string(), .realtime = false});
  ASSERT_EQ(cam.start(config(16, 16)), CameraStatus::Ok);
  Frame a, b, c;
  ASSERT_EQ(cam.next_frame(a, 10ms), CameraStatus::Ok);
  ASSERT_EQ(cam.next_frame(b, 10ms), CameraStatus::Ok);
  EXPECT_NE(a.view.planes[0], b.view.planes[0]);
  EXPECT_EQ(frame_index(a, 4), 0);  // a survives b's decode
  EXPECT_EQ(frame_index(b, 4), 1);
  EXPECT_EQ(cam.next_frame(c, 10ms), CameraStatus::Error);  // both buffers held
  EXPECT_NE(cam.message().find("held"), std::string::npos) << cam.message();
  const std::uint8_t* a_buffer = a.view.planes[0];
  cam.release(a);
  ASSERT_EQ(cam.next_frame(c, 10ms), CameraStatus::Ok);
  EXPECT_EQ(c.view.planes[0], a_buffer);  // the same buffer again: no growth
  EXPECT_EQ(frame_index(c, 4), 2);
  EXPECT_EQ(frame_index(b, 4), 1);
  // A frame from before a restart does not free a buffer of the new session.
  cam.stop();
  ASSERT_EQ(cam.start(config(16, 16)), CameraStatus::Ok);
  Frame d, e, g;
  ASSERT_EQ(cam.next_frame(d, 10ms), CameraStatus::Ok);
  ASSERT_EQ(cam.next_frame(e, 10ms), CameraStatus::Ok);
  cam.release(b);
  cam.release(c);
  EXPECT_EQ(cam.next_frame(g, 10ms), CameraStatus::Error);
}

TEST(FileCamera, ReleaseFromAnotherThreadWhileCapturing) {
  TempDir dir;
  write_frames(dir.path, 3, 16, 16);
  FileCamera cam({.path = dir.path.string(), .realtime = false});
  ASSERT_EQ(cam.start(config(16, 16)), CameraStatus::Ok);
  // The capture thread hands frames to a consumer thread, which checks and releases them.
  std::mutex mu;
  std::condition_variable cv;
  std::deque<Frame> handed;
  bool done = false;
  std::atomic<int> out_of_order{0}, consumed{0};
  std::thread consumer([&] {
    std::uint64_t expect = 0;
    for (;;) {
      std::unique_lock lock(mu);
      cv.wait(lock, [&] { return !handed.empty() || done; });
      if (handed.empty()) return;
      Frame f = handed.front();
      handed.pop_front();
      lock.unlock();
      if (f.sequence != expect || frame_index(f, 3) != static_cast<int>(expect % 3)) ++out_of_order;
      ++expect;
      cam.release(f);
      ++consumed;
    }
  });
  int got = 0;
  while (got < 60) {
    Frame f;
    const CameraStatus st = cam.next_frame(f, 100ms);
    if (st == CameraStatus::Error) {  // both buffers with the consumer: try again
      std::this_thread::yield();
      continue;
    }
    ASSERT_EQ(st, CameraStatus::Ok) << cam.message();
    ++got;
    std::lock_guard lock(mu);
    handed.push_back(f);
    cv.notify_one();
  }
  {
    std::lock_guard lock(mu);
    done = true;
    cv.notify_one();
  }
  consumer.join();
  EXPECT_EQ(consumed.load(), 60);
  EXPECT_EQ(out_of_order.load(), 0);
}

TEST(FileCamera, ReplaysAVideoAtItsOwnRate) {
  TempDir dir;
  const std::string path = (dir.path / "clip.avi").string();
  {
    cv::VideoWriter writer(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 12.0,
                           cv::Size(32, 32));
    if (!writer.isOpened()) GTEST_SKIP() << "OpenCV cannot write MJPEG AVI here";
    for (int i = 0; i < 5; ++i)
      writer.write(cv::Mat(32, 32, CV_8UC3, cv::Scalar(colour(i)[0], colour(i)[1], colour(i)[2])));
  }
  {
    FileCamera cam({.path = path, .realtime = false, .loop = false});
    ASSERT_EQ(cam.start(config(48, 40)), CameraStatus::Ok) << cam.message();
    EXPECT_NEAR(cam.fps(), 12.0, 1e-6);
    for (int i = 0; i < 5; ++i) {
      Frame f;
      ASSERT_EQ(cam.next_frame(f, 100ms), CameraStatus::Ok) << cam.message();
      EXPECT_EQ(f.view.width, 48);
      EXPECT_EQ(f.view.height, 40);
      EXPECT_EQ(frame_index(f, 5, 12), i);
      cam.release(f);
    }
    Frame f;
    EXPECT_EQ(cam.next_frame(f, 100ms), CameraStatus::EndOfStream);
  }
  FileCamera looping({.path = path, .realtime = false, .loop = true});
  ASSERT_EQ(looping.start(config(32, 32)), CameraStatus::Ok) << looping.message();
  for (int i = 0; i < 12; ++i) {
    Frame f;
    ASSERT_EQ(looping.next_frame(f, 100ms), CameraStatus::Ok) << looping.message();
    EXPECT_EQ(frame_index(f, 5, 12), i % 5) << "frame " << i;
    looping.release(f);
  }
}

TEST(FileCamera, FileThatIsNotAVideoIsAnError) {
  TempDir dir;
  const fs::path path = dir.path / "clip.mp4";
  std::ofstream(path) << "garbage, not a video";
  FileCamera cam({.path = path.string()});
  EXPECT_EQ(cam.start(config(32, 32)), CameraStatus::Error);
  EXPECT_NE(cam.message().find(path.string()), std::string::npos) << cam.message();
}

#else  // built without OpenCV: the stub

TEST(FileCamera, WithoutOpenCvIsNoCameraSayingWhy) {
  FileCamera cam({.path = "/nonexistent"});
  EXPECT_STREQ(cam.backend_name(), "file");
  EXPECT_EQ(cam.start(config(32, 32)), CameraStatus::NoCamera);
  EXPECT_EQ(cam.message(), "posegraphd was built without OpenCV: the file camera is not available");
  Frame f;
  EXPECT_EQ(cam.next_frame(f, 10ms), CameraStatus::NoCamera);
  cam.release(f);
  EXPECT_EQ(f.slot, -1);
  cam.stop();
  EXPECT_EQ(cam.frame_count(), 0u);
}

#endif  // POSEGRAPH_HAVE_OPENCV

// ---------------------------------------------------------------------------------------------
// MockCamera

namespace {

Image8 flat(int w, int h, std::uint8_t b, std::uint8_t g, std::uint8_t r) {
  Image8 img(w, h, 3);
  for (std::size_t i = 0; i < img.data.size(); i += 3) {
    img.data[i] = b;
    img.data[i + 1] = g;
    img.data[i + 2] = r;
  }
  return img;
}

}  // namespace

TEST(MockCamera, DeliversQueuedFramesInOrderAndLoops) {
  MockClock clock(1000);
  MockCamera cam(clock);
  for (int i = 0; i < 3; ++i) cam.queue_frame(flat(8, 6, colour(i)[0], colour(i)[1], colour(i)[2]));
  ASSERT_EQ(cam.start(config(8, 6)), CameraStatus::Ok);
  for (int i = 0; i < 5; ++i) {
    Frame f;
    ASSERT_EQ(cam.next_frame(f, 10ms), CameraStatus::Ok) << cam.message();
    EXPECT_EQ(f.view.width, 8);
    EXPECT_EQ(f.view.height, 6);
    EXPECT_EQ(f.view.format, PixelFormat::BGR24);
    EXPECT_EQ(frame_index(f, 3), i % 3);
    EXPECT_EQ(f.timestamp_ns, 1000u + static_cast<std::uint64_t>(i));
    EXPECT_EQ(f.sequence, static_cast<std::uint64_t>(i));
    clock.advance(1ns);
    cam.release(f);
  }
  EXPECT_EQ(cam.frames_delivered(), 5u);
  cam.set_loop(false);
  Frame f;
  ASSERT_EQ(cam.next_frame(f, 10ms), CameraStatus::Ok);  // the third frame
  EXPECT_EQ(frame_index(f, 3), 2);
  cam.release(f);
  EXPECT_EQ(cam.next_frame(f, 10ms), CameraStatus::Timeout);  // exhausted, no loop
}

TEST(MockCamera, StallTimesOutWhileTheClockIsBeforeItsEnd) {
  MockClock clock(kSecond);
  MockCamera cam(clock);
  cam.queue_frame(flat(4, 4, 1, 2, 3));
  ASSERT_EQ(cam.start(config(4, 4)), CameraStatus::Ok);
  cam.stall(500ms);
  Frame f;
  EXPECT_EQ(cam.next_frame(f, 10s), CameraStatus::Timeout);  // at once: the clock is a mock
  clock.advance(499ms);
  EXPECT_EQ(cam.next_frame(f, 10s), CameraStatus::Timeout);
  EXPECT_NE(cam.message().find("stall"), std::string::npos) << cam.message();
  clock.advance(1ms);
  ASSERT_EQ(cam.next_frame(f, 10s), CameraStatus::Ok);
  EXPECT_EQ(f.timestamp_ns, kSecond + 500'000'000u);
}

TEST(MockCamera, DisconnectedUntilStartedAgain) {
  MockClock clock;
  MockCamera cam(clock);
  cam.queue_frame(flat(4, 4, 1, 2, 3));
  ASSERT_EQ(cam.start(config(4, 4)), CameraStatus::Ok);
  cam.disconnect();
  Frame f;
  EXPECT_EQ(cam.next_frame(f, 10ms), CameraStatus::Disconnected);
  EXPECT_EQ(cam.next_frame(f, 10ms), CameraStatus::Disconnected);
  cam.stop();
  ASSERT_EQ(cam.start(config(4, 4)), CameraStatus::Ok);
  EXPECT_EQ(cam.next_frame(f, 10ms), CameraStatus::Ok);
  EXPECT_EQ(cam.starts(), 2);
}

TEST(MockCamera, FailStartsReturnsNoCameraThatManyTimes) {
  MockClock clock;
  MockCamera cam(clock);
  cam.fail_starts(2);
  EXPECT_EQ(cam.start(config(4, 4)), CameraStatus::NoCamera);
  EXPECT_EQ(cam.start(config(4, 4)), CameraStatus::NoCamera);
  EXPECT_FALSE(cam.running());
  Frame f;
  EXPECT_EQ(cam.next_frame(f, 10ms), CameraStatus::Error);
  EXPECT_EQ(cam.start(config(4, 4)), CameraStatus::Ok);
  EXPECT_EQ(cam.starts(), 1);
}

TEST(MockCamera, WrongSizeIsReportedAsBadFrameNotHandedOut) {
  MockClock clock;
  MockCamera cam(clock);
  cam.queue_frame(flat(8, 6, 1, 2, 3));
  cam.queue_frame(flat(10, 6, 4, 5, 6));  // queued at the wrong size too
  cam.set_loop(false);
  ASSERT_EQ(cam.start(config(8, 6)), CameraStatus::Ok);
  cam.wrong_size();
  Frame f;
  EXPECT_EQ(cam.next_frame(f, 10ms), CameraStatus::BadFrame);
  EXPECT_EQ(f.slot, -1);
  EXPECT_EQ(f.view.planes[0], nullptr);
  ASSERT_EQ(cam.next_frame(f, 10ms), CameraStatus::Ok);
  EXPECT_EQ(pixel(f, 0, 0), (Bgr{1, 2, 3}));
  cam.release(f);
  EXPECT_EQ(cam.next_frame(f, 10ms), CameraStatus::BadFrame);
  EXPECT_NE(cam.message().find("10x6"), std::string::npos) << cam.message();
  EXPECT_EQ(cam.bad_frames(), 2u);
  EXPECT_EQ(cam.frames_delivered(), 1u);
}

TEST(MockCamera, GarbageIsNoiseOfTheRightSize) {
  MockClock clock;
  MockCamera cam(clock);
  cam.queue_frame(flat(32, 24, 9, 9, 9));
  ASSERT_EQ(cam.start(config(32, 24)), CameraStatus::Ok);
  cam.garbage();
  Frame f;
  ASSERT_EQ(cam.next_frame(f, 10ms), CameraStatus::Ok);
  EXPECT_EQ(f.view.width, 32);
  EXPECT_EQ(f.view.height, 24);
  EXPECT_EQ(f.view.format, PixelFormat::BGR24);
  std::set<int> values;
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 32 * 3; ++x)
      values.insert(f.view.planes[0][static_cast<std::size_t>(y) * f.view.strides[0] + x]);
  EXPECT_GT(values.size(), 200u);  // noise, not the flat frame
  cam.release(f);
  ASSERT_EQ(cam.next_frame(f, 10ms), CameraStatus::Ok);  // the queued frame is still next
  EXPECT_EQ(pixel(f, 5, 5), (Bgr{9, 9, 9}));
}

TEST(MockCamera, RawYuv420Planes) {
  MockClock clock;
  MockCamera cam(clock);
  const int w = 6, h = 4, cw = 3, ch = 2;
  std::vector<std::uint8_t> data(w * h + 2 * cw * ch);
  for (int i = 0; i < w * h; ++i) data[static_cast<std::size_t>(i)] = 100;
  for (int i = 0; i < cw * ch; ++i) data[static_cast<std::size_t>(w * h + i)] = 50;
  for (int i = 0; i < cw * ch; ++i) data[static_cast<std::size_t>(w * h + cw * ch + i)] = 200;
  cam.queue_raw(PixelFormat::YUV420, w, h, data);
  CameraConfig cfg = config(w, h);
  ASSERT_EQ(cam.start(cfg), CameraStatus::Ok);
  Frame f;
  ASSERT_EQ(cam.next_frame(f, 10ms), CameraStatus::Ok);
  EXPECT_EQ(f.view.format, PixelFormat::YUV420);
  EXPECT_EQ(f.view.strides[0], w);
  EXPECT_EQ(f.view.strides[1], cw);
  EXPECT_EQ(f.view.strides[2], cw);
  EXPECT_EQ(f.view.planes[0][w * h - 1], 100);
  EXPECT_EQ(f.view.planes[1][cw * ch - 1], 50);
  EXPECT_EQ(f.view.planes[2][0], 200);
  cam.release(f);
  cam.garbage();  // noise keeps the queued frames' format
  ASSERT_EQ(cam.next_frame(f, 10ms), CameraStatus::Ok);
  EXPECT_EQ(f.view.format, PixelFormat::YUV420);
  EXPECT_NE(f.view.planes[2], nullptr);
}

TEST(MockCamera, HeldBuffersRunOutUntilReleased) {
  MockClock clock;
  MockCamera cam(clock);
  cam.queue_frame(flat(4, 4, 1, 2, 3));
  ASSERT_EQ(cam.start(config(4, 4)), CameraStatus::Ok);
  std::vector<Frame> frames(MockCamera::kSlots);
  for (auto& f : frames) ASSERT_EQ(cam.next_frame(f, 10ms), CameraStatus::Ok);
  EXPECT_EQ(cam.held(), MockCamera::kSlots);
  Frame extra;
  EXPECT_EQ(cam.next_frame(extra, 10ms), CameraStatus::Error);
  EXPECT_NE(cam.message().find("held"), std::string::npos) << cam.message();
  cam.release(frames[1]);
  cam.release(frames[1]);  // twice: a no-op
  EXPECT_EQ(cam.held(), MockCamera::kSlots - 1);
  EXPECT_EQ(cam.next_frame(extra, 10ms), CameraStatus::Ok);
  // After a restart, frames of the old session release nothing.
  cam.stop();
  ASSERT_EQ(cam.start(config(4, 4)), CameraStatus::Ok);
  Frame fresh;
  ASSERT_EQ(cam.next_frame(fresh, 10ms), CameraStatus::Ok);
  cam.release(frames[0]);
  EXPECT_EQ(cam.held(), 1);
}

TEST(MockCamera, CaptureThreadWakesWhenAFrameIsQueued) {
  SystemClock clock;  // real clock: next_frame blocks until the script queues a frame
  MockCamera cam(clock);
  ASSERT_EQ(cam.start(config(4, 4)), CameraStatus::Ok);
  std::atomic<int> status{-1};
  std::thread capture([&] {
    Frame f;
    const CameraStatus st = cam.next_frame(f, 30s);  // a bound, not a timed assertion
    if (st == CameraStatus::Ok) cam.release(f);
    status = static_cast<int>(st);
  });
  cam.queue_frame(flat(4, 4, 1, 2, 3));
  capture.join();
  EXPECT_EQ(status.load(), static_cast<int>(CameraStatus::Ok));
  EXPECT_EQ(cam.frames_delivered(), 1u);
}

TEST(MockCamera, DisconnectWakesABlockedCaptureThread) {
  SystemClock clock;
  MockCamera cam(clock);
  ASSERT_EQ(cam.start(config(4, 4)), CameraStatus::Ok);
  std::atomic<int> status{-1};
  std::thread capture([&] {
    Frame f;
    status = static_cast<int>(cam.next_frame(f, 30s));
  });
  cam.disconnect();
  capture.join();
  EXPECT_EQ(status.load(), static_cast<int>(CameraStatus::Disconnected));
}

// ---------------------------------------------------------------------------------------------
// libcamera (this machine has no camera)

TEST(LibcameraCamera, NoCameraFound) {
  if (!libcamera_supported()) GTEST_SKIP() << "built without libcamera";
  auto cam = make_libcamera_camera();
  EXPECT_STREQ(cam->backend_name(), "libcamera");
  const CameraStatus st = cam->start(config(640, 480));
  if (st == CameraStatus::Ok) GTEST_SKIP() << "a camera is attached to this machine";
  EXPECT_EQ(st, CameraStatus::NoCamera) << cam->message();
  EXPECT_NE(cam->message().find("no camera found"), std::string::npos) << cam->message();
  Frame f;
  EXPECT_EQ(cam->next_frame(f, 10ms), CameraStatus::Error);  // not started: at once
  cam->release(f);                                           // nothing held: a no-op
}

TEST(LibcameraCamera, UnknownIdIsNoCamera) {
  if (!libcamera_supported()) GTEST_SKIP() << "built without libcamera";
  auto cam = make_libcamera_camera();
  CameraConfig cfg = config(640, 480);
  cfg.id = "/base/posegraph/no-such-camera";
  EXPECT_EQ(cam->start(cfg), CameraStatus::NoCamera) << cam->message();
  EXPECT_NE(cam->message().find("no camera"), std::string::npos) << cam->message();
}

TEST(LibcameraCamera, StopIsIdempotentAndRestartWorks) {
  if (!libcamera_supported()) GTEST_SKIP() << "built without libcamera";
  auto cam = make_libcamera_camera();
  cam->stop();  // before any start
  cam->stop();
  for (int i = 0; i < 3; ++i) {
    const CameraStatus st = cam->start(config(640, 480));
    if (st == CameraStatus::Ok) GTEST_SKIP() << "a camera is attached to this machine";
    EXPECT_EQ(st, CameraStatus::NoCamera) << cam->message();
    cam->stop();
    cam->stop();
  }
  cam.reset();  // destructor after stops
}

TEST(LibcameraCamera, InstancesStartingConcurrentlyShareOneCameraManager) {
  if (!libcamera_supported()) GTEST_SKIP() << "built without libcamera";
  // libcamera aborts the process when a second CameraManager is built: two cameras starting
  // at the same time must share one (with a camera attached this exercises busy/acquire).
  std::atomic<int> no_camera{0}, other{0};
  auto run = [&] {
    auto cam = make_libcamera_camera();
    for (int i = 0; i < 10; ++i) {
      const CameraStatus st = cam->start(config(640, 480));
      (st == CameraStatus::NoCamera ? no_camera : other)++;
      if (i % 2 == 0) cam->stop();  // else the next start() or the destructor stops
    }
  };
  std::thread a(run), b(run);
  a.join();
  b.join();
  if (other.load() > 0) GTEST_SKIP() << "a camera is attached to this machine";
  EXPECT_EQ(no_camera.load(), 20);
}

TEST(CameraStatusName, EveryStatusHasItsOwnName) {
  std::set<std::string> names;
  for (CameraStatus s :
       {CameraStatus::Ok, CameraStatus::Timeout, CameraStatus::NoCamera, CameraStatus::Disconnected,
        CameraStatus::BadFrame, CameraStatus::EndOfStream, CameraStatus::Error}) {
    const std::string n = camera_status_name(s);
    EXPECT_NE(n, "unknown");
    names.insert(n);
  }
  EXPECT_EQ(names.size(), 7u);
  EXPECT_STREQ(camera_status_name(CameraStatus::Timeout), "timeout");
}
