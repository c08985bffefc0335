// GPIO backends: libgpiod on a machine without a GPIO chip, and the recording mock.
#include <gtest/gtest.h>

#include <cerrno>
#include <chrono>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "hal/gpio.h"
#include "hal/gpiod/gpiod_gpio.h"
#include "hal/mock/mock_clock.h"
#include "hal/mock/mock_gpio.h"

using namespace posegraph::hal;
using namespace std::chrono_literals;

namespace {

void expect_open_fails_naming(const std::string& chip) {
  GpiodConfig cfg;
  cfg.chip = chip;
  cfg.offsets = {17, 27, -1, 22};
  cfg.input_offset = 5;
  auto gpio = make_gpiod_gpio(cfg);
  EXPECT_LT(gpio->set(StatusLine::Ready, true), 0);  // before open
  EXPECT_NE(gpio->message().find(chip), std::string::npos) << gpio->message();
  const int r = gpio->open();
  EXPECT_LT(r, 0);
  EXPECT_NE(gpio->message().find(chip), std::string::npos) << gpio->message();
  EXPECT_LT(gpio->set(StatusLine::Ready, true), 0);  // after the failed open
  EXPECT_LT(gpio->set(StatusLine::Fault, false), 0);
  EXPECT_TRUE(gpio->has_input());
  bool active = true;
  EXPECT_LT(gpio->read_input(active), 0);
  EXPECT_FALSE(active);
  gpio->close();
  gpio->close();
  EXPECT_LT(gpio->open(), 0);  // retrying is fine too
}

}  // namespace

TEST(GpiodGpio, MissingChipFailsOpenNamingTheChip) {
  if (!gpiod_supported()) GTEST_SKIP() << "built without libgpiod";
  expect_open_fails_naming("posegraph-no-such-chip");
  if (!std::filesystem::exists("/dev/gpiochip0")) {
    GpiodConfig cfg;  // the default chip, absent on this machine
    auto gpio = make_gpiod_gpio(cfg);
    EXPECT_EQ(gpio->open(), -ENOENT);
    EXPECT_NE(gpio->message().find("gpiochip0"), std::string::npos) << gpio->message();
    expect_open_fails_naming("gpiochip0");
  }
}

TEST(GpiodGpio, NoInputConfigured) {
  auto gpio = make_gpiod_gpio(GpiodConfig{});
  EXPECT_FALSE(gpio->has_input());
  bool active = true;
  EXPECT_EQ(gpio->read_input(active), 0);
  EXPECT_FALSE(active);
}

TEST(MockGpio, RecordsLevelChangesWithClockTimes) {
  MockClock clock(1'000);
  MockGpio gpio(clock);
  EXPECT_EQ(gpio.set(StatusLine::Ready, true), -EBADF);  // not open
  ASSERT_EQ(gpio.open(), 0);
  EXPECT_EQ(gpio.set(StatusLine::Ready, false), 0);  // already inactive: no change
  EXPECT_EQ(gpio.set(StatusLine::Ready, true), 0);
  EXPECT_EQ(gpio.set(StatusLine::Ready, true), 0);  // same level: not recorded
  clock.advance(5ms);
  EXPECT_EQ(gpio.set(StatusLine::Heartbeat, true), 0);
  clock.advance(5ms);
  EXPECT_EQ(gpio.set(StatusLine::Heartbeat, false), 0);
  EXPECT_EQ(gpio.set(StatusLine::Fault, true), 0);

  const std::vector<GpioTransition> want = {
      {StatusLine::Ready, true, 1'000},
      {StatusLine::Heartbeat, true, 5'001'000},
      {StatusLine::Heartbeat, false, 10'001'000},
      {StatusLine::Fault, true, 10'001'000},
  };
  EXPECT_EQ(gpio.transitions(), want);
  EXPECT_TRUE(gpio.level(StatusLine::Ready));
  EXPECT_FALSE(gpio.level(StatusLine::Tracking));
  EXPECT_TRUE(gpio.level(StatusLine::Fault));
  EXPECT_FALSE(gpio.level(StatusLine::Heartbeat));

  gpio.clear_transitions();
  EXPECT_TRUE(gpio.transitions().empty());
  EXPECT_TRUE(gpio.level(StatusLine::Ready));  // levels survive clearing the record
}

TEST(MockGpio, ReopenDrivesActiveLinesInactive) {
  MockClock clock(7);
  MockGpio gpio(clock);
  ASSERT_EQ(gpio.open(), 0);
  ASSERT_EQ(gpio.set(StatusLine::Tracking, true), 0);
  gpio.close();
  EXPECT_EQ(gpio.set(StatusLine::Tracking, false), -EBADF);
  clock.set_ns(99);
  ASSERT_EQ(gpio.open(), 0);
  EXPECT_FALSE(gpio.level(StatusLine::Tracking));
  const std::vector<GpioTransition> want = {{StatusLine::Tracking, true, 7},
                                            {StatusLine::Tracking, false, 99}};
  EXPECT_EQ(gpio.transitions(), want);
  EXPECT_EQ(gpio.opens(), 2);
}

TEST(MockGpio, InputScripting) {
  MockClock clock;
  MockGpio gpio(clock);
  bool active = true;
  EXPECT_FALSE(gpio.has_input());
  EXPECT_EQ(gpio.read_input(active), 0);
  EXPECT_FALSE(active);
  gpio.set_has_input(true);
  gpio.set_input(true);
  EXPECT_TRUE(gpio.has_input());
  EXPECT_EQ(gpio.read_input(active), -EBADF);  // not open yet
  ASSERT_EQ(gpio.open(), 0);
  EXPECT_EQ(gpio.read_input(active), 0);
  EXPECT_TRUE(active);
  gpio.set_input(false);
  EXPECT_EQ(gpio.read_input(active), 0);
  EXPECT_FALSE(active);

  MockGpio with_input(clock, true);
  EXPECT_TRUE(with_input.has_input());
}

TEST(MockGpio, InjectedOpenAndSetFailures) {
  MockClock clock;
  MockGpio gpio(clock);
  gpio.fail_open(EACCES);
  EXPECT_EQ(gpio.open(), -EACCES);
  EXPECT_FALSE(gpio.is_open());
  EXPECT_NE(gpio.message().find("Permission denied"), std::string::npos) << gpio.message();
  EXPECT_EQ(gpio.set(StatusLine::Fault, true), -EBADF);
  gpio.fail_open(0);
  ASSERT_EQ(gpio.open(), 0);
  EXPECT_EQ(gpio.opens(), 1);
  gpio.fail_set(EIO);
  EXPECT_EQ(gpio.set(StatusLine::Fault, true), -EIO);
  EXPECT_FALSE(gpio.level(StatusLine::Fault));
  EXPECT_NE(gpio.message().find("fault"), std::string::npos) << gpio.message();
  gpio.fail_set(0);
  EXPECT_EQ(gpio.set(StatusLine::Fault, true), 0);
  EXPECT_EQ(gpio.transitions().size(), 1u);
}

TEST(StatusLineName, EveryLineHasItsOwnName) {
  std::set<std::string> names;
  for (int i = 0; i < kStatusLineCount; ++i) {
    const std::string n = status_line_name(static_cast<StatusLine>(i));
    EXPECT_NE(n, "unknown");
    names.insert(n);
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(kStatusLineCount));
  EXPECT_STREQ(status_line_name(StatusLine::Heartbeat), "heartbeat");
}
