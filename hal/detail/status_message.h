#pragma once
// The "last error" text of a backend. Setting it never allocates (a fixed buffer), so a
// failure that repeats every frame for months costs nothing; message() copies it out.
// Thread-safe: libcamera's thread and the capture thread may both set it.
#include <cstdarg>
#include <cstdio>
#include <mutex>
#include <string>

namespace posegraph::hal::detail {

class StatusMessage {
 public:
  [[gnu::format(printf, 2, 3)]] void set(const char* fmt, ...) {
    std::lock_guard lock(mu_);
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(text_, sizeof text_, fmt, ap);
    va_end(ap);
  }
  void clear() {
    std::lock_guard lock(mu_);
    text_[0] = '\0';
  }
  std::string get() const {
    std::lock_guard lock(mu_);
    return std::string(text_);
  }

 private:
  mutable std::mutex mu_;
  char text_[512] = {};
};

}  // namespace posegraph::hal::detail
