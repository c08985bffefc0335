#include "hal/gpiod/gpiod_gpio.h"

#include <gpiod.h>

#include <cerrno>
#include <cstring>

#include "hal/detail/status_message.h"

namespace posegraph::hal {
namespace {

struct ChipCloser {
  void operator()(gpiod_chip* c) const { gpiod_chip_close(c); }
};
using ChipPtr = std::unique_ptr<gpiod_chip, ChipCloser>;

int errno_or(int fallback) {
  return errno != 0 ? errno : fallback;
}

class GpiodGpio final : public Gpio {
 public:
  explicit GpiodGpio(GpiodConfig cfg) : cfg_(std::move(cfg)) {}
  ~GpiodGpio() override { close(); }
  GpiodGpio(const GpiodGpio&) = delete;
  GpiodGpio& operator=(const GpiodGpio&) = delete;

  int open() override {
    close();
    const char* chip_name = cfg_.chip.c_str();
    errno = 0;
    ChipPtr chip(gpiod_chip_open_lookup(chip_name));
    if (!chip) {
      const int err = errno_or(ENODEV);
      message_.set("%s: cannot open GPIO chip: %s", chip_name, std::strerror(err));
      return -err;
    }
    for (int i = 0; i < kStatusLineCount; ++i) {
      const int offset = cfg_.offsets[static_cast<std::size_t>(i)];
      if (offset < 0) continue;
      const int flags =
          cfg_.active_low[static_cast<std::size_t>(i)] ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
      gpiod_line* line = nullptr;
      const int err = request(chip.get(), offset, true, flags, &line);
      if (err != 0) {
        message_.set("%s line %d (%s): %s", chip_name, offset,
                     status_line_name(static_cast<StatusLine>(i)), std::strerror(err));
        release_lines();
        return -err;
      }
      outputs_[static_cast<std::size_t>(i)] = line;
    }
    if (cfg_.input_offset >= 0) {
      const int flags = cfg_.input_active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
      const int err = request(chip.get(), cfg_.input_offset, false, flags, &input_);
      if (err != 0) {
        message_.set("%s line %d (input): %s", chip_name, cfg_.input_offset, std::strerror(err));
        release_lines();
        return -err;
      }
    }
    chip_ = std::move(chip);
    message_.clear();
    return 0;
  }

  void close() override {
    release_lines();
    chip_.reset();
  }

  int set(StatusLine line, bool active) override {
    const auto i = static_cast<std::size_t>(line);
    if (i >= outputs_.size()) return -EINVAL;
    if (!chip_) {
      message_.set("%s: %s: GPIO not open", cfg_.chip.c_str(), status_line_name(line));
      return -EBADF;
    }
    gpiod_line* l = outputs_[i];
    if (!l) return 0;  // line not configured
    errno = 0;
    if (gpiod_line_set_value(l, active ? 1 : 0) < 0) {
      const int err = errno_or(EIO);
      message_.set("%s line %d (%s): set: %s", cfg_.chip.c_str(), cfg_.offsets[i],
                   status_line_name(line), std::strerror(err));
      return -err;
    }
    return 0;
  }

  bool has_input() const override { return cfg_.input_offset >= 0; }

  int read_input(bool& active) override {
    active = false;
    if (cfg_.input_offset < 0) return 0;
    if (!chip_ || !input_) {
      message_.set("%s line %d (input): GPIO not open", cfg_.chip.c_str(), cfg_.input_offset);
      return -EBADF;
    }
    errno = 0;
    const int v = gpiod_line_get_value(input_);
    if (v < 0) {
      const int err = errno_or(EIO);
      message_.set("%s line %d (input): read: %s", cfg_.chip.c_str(), cfg_.input_offset,
                   std::strerror(err));
      return -err;
    }
    active = v != 0;
    return 0;
  }

  std::string message() const override { return message_.get(); }

 private:
  // Requests one line; returns 0 or an errno value.
  int request(gpiod_chip* chip, int offset, bool output, int flags, gpiod_line** out) const {
    errno = 0;
    gpiod_line* line = gpiod_chip_get_line(chip, static_cast<unsigned int>(offset));
    if (!line) return errno_or(EINVAL);
    errno = 0;
    const int r = output ? gpiod_line_request_output_flags(line, cfg_.consumer.c_str(), flags, 0)
                         : gpiod_line_request_input_flags(line, cfg_.consumer.c_str(), flags);
    if (r < 0) return errno_or(EBUSY);
    *out = line;
    return 0;
  }

  void release_lines() {
    for (gpiod_line*& l : outputs_) {
      if (l) gpiod_line_release(l);
      l = nullptr;
    }
    if (input_) gpiod_line_release(input_);
    input_ = nullptr;
  }

  GpiodConfig cfg_;
  ChipPtr chip_;
  std::array<gpiod_line*, kStatusLineCount> outputs_{};
  gpiod_line* input_ = nullptr;
  detail::StatusMessage message_;
};

}  // namespace

std::unique_ptr<Gpio> make_gpiod_gpio(const GpiodConfig& cfg) {
  return std::make_unique<GpiodGpio>(cfg);
}

bool gpiod_supported() {
  return true;
}

}  // namespace posegraph::hal
