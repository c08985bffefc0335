// The Clock role's waiting (hal/clock.h): SystemClock waits in real time, MockClock only as far
// as a test moves it, and a notified event ends a wait on either.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "hal/mock/mock_clock.h"
#include "hal/system/system_clock.h"

using namespace posegraph::hal;
using namespace std::chrono_literals;

TEST(SystemClock, SleepUntilReachesTheDeadline) {
  SystemClock clock;
  const std::uint64_t deadline = clock.now_ns() + 2'000'000;
  EXPECT_TRUE(clock.sleep_until(deadline));
  EXPECT_GE(clock.now_ns(), deadline);
  EXPECT_TRUE(clock.sleep_until(0));  // in the past: at once
}

TEST(SystemClock, WaitEndsWhenNotified) {
  SystemClock clock;
  std::mutex mu;
  std::condition_variable cv;
  bool ready = false;
  std::thread t([&] {
    std::lock_guard lock(mu);
    ready = true;
    cv.notify_all();
  });
  std::unique_lock lock(mu);
  const std::uint64_t deadline = clock.now_ns() + 30'000'000'000ull;  // a bound, not a timing
  while (!ready && clock.wait_until(lock, cv, deadline)) {
  }
  EXPECT_TRUE(ready);
  EXPECT_LT(clock.now_ns(), deadline);
  lock.unlock();
  t.join();
}

TEST(MockClock, WaitGivesUpWithTheClockBeforeTheDeadline) {
  MockClock clock(1000);
  std::mutex mu;
  std::condition_variable cv;
  std::unique_lock lock(mu);
  EXPECT_FALSE(clock.wait_until(lock, cv, 5000));
  EXPECT_EQ(clock.now_ns(), 1000u);  // nothing moved it
  EXPECT_FALSE(clock.sleep_until(5000));
  clock.set_ns(5000);
  EXPECT_FALSE(clock.wait_until(lock, cv, 5000));  // reached: a real timeout
  EXPECT_TRUE(clock.sleep_until(5000));
}

TEST(MockClock, SleepUntilInClockTimeFollowsTheTest) {
  MockClock clock(0);
  std::atomic<bool> woke{false};
  std::thread sleeper([&] {
    while (!clock.sleep_until(1'000'000'000)) {  // as the daemon's back-off does
    }
    woke = true;
  });
  clock.advance(500ms);
  std::this_thread::sleep_for(20ms);  // the sleeper keeps waiting in clock time
  EXPECT_FALSE(woke.load());
  clock.advance(500ms);
  sleeper.join();
  EXPECT_TRUE(woke.load());
}
