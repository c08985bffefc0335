#include "algo/core/read_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <new>

namespace posegraph {
namespace {

const char* not_regular(mode_t m) {
  if (S_ISDIR(m)) return "is a directory";
  if (S_ISFIFO(m)) return "is a FIFO (named pipe), not a regular file";
  if (S_ISCHR(m)) return "is a character device, not a regular file";
  if (S_ISBLK(m)) return "is a block device, not a regular file";
  if (S_ISSOCK(m)) return "is a socket, not a regular file";
  return S_ISREG(m) ? nullptr : "is not a regular file";
}

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

Status read_regular_file_into(const std::string& path, std::uint64_t max_bytes, const char* what,
                              const std::function<void*(std::size_t)>& buffer) {
  const std::string head = path + ": cannot read " + what + ": ";
  // O_NONBLOCK: opening a FIFO that has no writer returns at once instead of blocking.
  const Fd fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC));
  if (fd.get() < 0) return Error{head + std::strerror(errno)};
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) return Error{head + std::strerror(errno)};
  if (const char* why = not_regular(st.st_mode)) return Error{head + why};
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size > max_bytes)
    return Error{head + "it has " + std::to_string(size) + " bytes, more than the " + std::to_string(max_bytes) +
                 "-byte limit for a " + what};
  void* dst = nullptr;
  try {
    dst = buffer(static_cast<std::size_t>(size));
  } catch (const std::bad_alloc&) {
    return Error{head + "out of memory for " + std::to_string(size) + " bytes"};
  }
  auto* p = static_cast<char*>(dst);
  std::uint64_t got = 0;
  while (got < size) {
    const ssize_t r = ::read(fd.get(), p + got, static_cast<std::size_t>(size - got));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return Error{head + std::strerror(errno)};
    if (r == 0) break;
    got += static_cast<std::uint64_t>(r);
  }
  if (got != size)
    return Error{head + "the file shrank while it was read (" + std::to_string(got) + " of " +
                 std::to_string(size) + " bytes)"};
  return {};
}

Result<std::string> read_regular_file(const std::string& path, std::uint64_t max_bytes, const char* what) {
  std::string s;
  Status st = read_regular_file_into(path, max_bytes, what, [&](std::size_t n) {
    s.resize(n);
    return s.data();
  });
  if (!st) return Error{st.error()};
  return s;
}

}  // namespace posegraph
