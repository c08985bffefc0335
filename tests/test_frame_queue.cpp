// The capture -> vision hand-over: bounded, drops the oldest, counts drops, lossless on request.
#include <gtest/gtest.h>

#include <thread>

#include "daemon/frame_queue.h"

using namespace posegraph;
using namespace posegraph::daemon;

namespace {
hal::Frame frame_of(Image8& img, std::uint64_t seq) {
  img.data[0] = static_cast<std::uint8_t>(seq);
  hal::Frame f;
  f.view = img.view_bgr();
  f.sequence = seq;
  f.timestamp_ns = seq * 1000;
  return f;
}
}  // namespace

TEST(FrameQueue, DropsTheOldestWhenFull) {
  FrameQueue q(3, 8, 4);
  Image8 img(8, 4, 3);
  std::atomic<bool> stop{false};
  for (std::uint64_t s = 1; s <= 5; ++s) ASSERT_TRUE(q.push(frame_of(img, s), false, stop));
  EXPECT_EQ(q.dropped(), 2u);
  for (std::uint64_t want : {3u, 4u, 5u}) {
    QueuedFrame* f = q.pop(std::chrono::milliseconds(10));
    ASSERT_NE(f, nullptr);
    EXPECT_EQ(f->sequence, want);
    EXPECT_EQ(f->view.planes[0][0], want);  // the pixels were copied with the frame
    q.done(f);
  }
  EXPECT_EQ(q.pop(std::chrono::milliseconds(10)), nullptr);
  q.reset_dropped();
  EXPECT_EQ(q.dropped(), 0u);
}

TEST(FrameQueue, AHeldFrameIsNeverOverwritten) {
  FrameQueue q(2, 8, 4);
  Image8 img(8, 4, 3);
  std::atomic<bool> stop{false};
  ASSERT_TRUE(q.push(frame_of(img, 1), false, stop));
  QueuedFrame* held = q.pop(std::chrono::milliseconds(10));
  ASSERT_NE(held, nullptr);
  for (std::uint64_t s = 2; s <= 20; ++s) ASSERT_TRUE(q.push(frame_of(img, s), false, stop));
  EXPECT_EQ(held->sequence, 1u);
  EXPECT_EQ(held->view.planes[0][0], 1);
  q.done(held);
}

TEST(FrameQueue, LosslessProducerWaitsAndStops) {
  FrameQueue q(2, 8, 4);
  Image8 img(8, 4, 3);
  std::atomic<bool> stop{false};
  std::thread producer([&] {
    Image8 local(8, 4, 3);
    for (std::uint64_t s = 1; s <= 50; ++s) q.push(frame_of(local, s), true, stop);
  });
  std::uint64_t expect = 1;
  while (expect <= 50) {
    QueuedFrame* f = q.pop(std::chrono::milliseconds(2000));
    ASSERT_NE(f, nullptr);
    EXPECT_EQ(f->sequence, expect++);
    q.done(f);
  }
  producer.join();
  EXPECT_EQ(q.dropped(), 0u);
  // A producer blocked on a full queue returns when stop is raised.
  ASSERT_TRUE(q.push(frame_of(img, 1), true, stop));
  ASSERT_TRUE(q.push(frame_of(img, 2), true, stop));
  std::thread blocked([&] { EXPECT_FALSE(q.push(frame_of(img, 3), true, stop)); });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  stop = true;
  q.wake();
  blocked.join();
}

TEST(FrameQueue, RefusesFramesLargerThanItsBuffers) {
  FrameQueue q(2, 8, 4);
  Image8 big(16, 8, 3);
  std::atomic<bool> stop{false};
  EXPECT_FALSE(q.push(frame_of(big, 1), false, stop));
}
