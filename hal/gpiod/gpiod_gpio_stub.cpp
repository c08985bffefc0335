// make_gpiod_gpio() for builds without libgpiod: open() always fails with ENOSYS.
#include <cerrno>

#include "hal/gpiod/gpiod_gpio.h"

namespace posegraph::hal {
namespace {

class NoGpiod final : public Gpio {
 public:
  explicit NoGpiod(std::string chip) : chip_(std::move(chip)) {}
  int open() override { return -ENOSYS; }
  void close() override {}
  int set(StatusLine, bool) override { return -EBADF; }
  std::string message() const override { return chip_ + ": posegraph was built without libgpiod"; }

 private:
  std::string chip_;
};

}  // namespace

std::unique_ptr<Gpio> make_gpiod_gpio(const GpiodConfig& cfg) {
  return std::make_unique<NoGpiod>(cfg.chip);
}

bool gpiod_supported() {
  return false;
}

}  // namespace posegraph::hal
