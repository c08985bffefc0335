#pragma once
// Gpio through libgpiod (v1 C API, character device). No libgpiod type appears here.
#include <array>
#include <memory>
#include <string>

#include "hal/gpio.h"

namespace posegraph::hal {

struct GpiodConfig {
  std::string chip = "gpiochip0";  // name, number, path or label (gpiod_chip_open_lookup)
  std::array<int, kStatusLineCount> offsets{-1, -1, -1, -1};  // per StatusLine; -1 = unused
  std::array<bool, kStatusLineCount> active_low{};
  int input_offset = -1;  // the REACQUIRE input; -1 = none
  bool input_active_low = false;
  std::string consumer = "posegraphd";
};

// open() requests every configured line (outputs start inactive) and returns 0 or -errno;
// message() then names the chip and line ("gpiochip0 line 17: Device or resource busy").
// set() on an unused line is a no-op returning 0; set()/read_input() before open() or after
// a failed one return -EBADF. close() releases the lines and the chip; the destructor closes.
// Not thread-safe: call it from one thread (the daemon's vision loop).
std::unique_ptr<Gpio> make_gpiod_gpio(const GpiodConfig& cfg);

// False when posegraph was built without libgpiod (make_gpiod_gpio then fails open()).
bool gpiod_supported();

}  // namespace posegraph::hal
