// Test-only LD_PRELOAD shim: lets libcamera's virtual camera run on a machine without camera
// hardware, for the libcamera integration tests. Never installed or shipped.
//
// 1. The camera manager refuses to start without a sysfs media-device folder ("No valid sysfs
//    media device directory"): opendir() of those folders, when the real one fails, opens
//    $POSEGRAPH_SHIM_MEDIA_DIR instead (an empty folder the test creates: no media devices).
// 2. Buffer allocation needs a dma-buf provider ("Could not open any dma-buf provider"):
//    open("/dev/udmabuf"), when there is none, returns a memfd standing in for it, and
//    UDMABUF_CREATE on that fd returns a duplicate of the caller's memfd, which maps like a
//    dma-buf. DMA_BUF_IOCTL_SYNC and DMA_BUF_SET_NAME on a memfd succeed as no-ops.
// Everything else goes to libc unchanged.
#define _GNU_SOURCE
#include <dirent.h>
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <linux/dma-buf.h>
#include <linux/udmabuf.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

static const char kFakeName[] = "posegraph-udmabuf";

// open()'s mode argument is there only with O_CREAT or O_TMPFILE.
#define READ_MODE(mode, flags, last)        \
  do {                                      \
    if ((flags) & (O_CREAT | O_TMPFILE)) {  \
      va_list ap;                           \
      va_start(ap, last);                   \
      mode = va_arg(ap, mode_t);            \
      va_end(ap);                           \
    }                                       \
  } while (0)
// The next definition of fn (libc's), looked up once.
#define REAL(fn)                         \
  static __typeof__(&fn) real = NULL;    \
  if (!real) real = (__typeof__(&fn))dlsym(RTLD_NEXT, #fn)

static int is_media_dir(const char* path) {
  return path && (strcmp(path, "/sys/subsystem/media/devices") == 0 ||
                  strcmp(path, "/sys/bus/media/devices") == 0 ||
                  strcmp(path, "/sys/class/media/devices") == 0);
}

DIR* opendir(const char* name) {
  REAL(opendir);
  DIR* d = real(name);
  if (d || !is_media_dir(name)) return d;
  const char* empty = getenv("POSEGRAPH_SHIM_MEDIA_DIR");
  if (!empty || !*empty) return NULL;
  return real(empty);
}

// The memfd's name as /proc shows it ("/memfd:NAME (deleted)"), or "" when fd is no memfd.
static void fd_target(int fd, char* out, size_t n) {
  char link[64];
  snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  const ssize_t len = readlink(link, out, n - 1);
  out[len > 0 ? len : 0] = '\0';
}

static int is_memfd(int fd) { return fcntl(fd, F_GET_SEALS) >= 0; }

static int is_fake_udmabuf(int fd) {
  char t[256];
  fd_target(fd, t, sizeof t);
  return strncmp(t, "/memfd:", 7) == 0 && strncmp(t + 7, kFakeName, sizeof kFakeName - 1) == 0;
}

static int fake_udmabuf(const char* path, int flags, int real_fd) {
  if (real_fd >= 0 || !path || strcmp(path, "/dev/udmabuf") != 0 || errno != ENOENT) return real_fd;
  return memfd_create(kFakeName, (flags & O_CLOEXEC) ? MFD_CLOEXEC : 0);
}

#define OPEN_WRAPPER(fn)                                       \
  int fn(const char* path, int flags, ...) {                   \
    REAL(fn);                  \
    mode_t mode = 0;                                           \
    READ_MODE(mode, flags, flags);                             \
    return fake_udmabuf(path, flags, real(path, flags, mode)); \
  }
#define OPENAT_WRAPPER(fn)                                            \
  int fn(int dirfd, const char* path, int flags, ...) {               \
    REAL(fn);                    \
    mode_t mode = 0;                                                  \
    READ_MODE(mode, flags, flags);                                    \
    return fake_udmabuf(path, flags, real(dirfd, path, flags, mode)); \
  }
OPEN_WRAPPER(open)
OPEN_WRAPPER(open64)
OPENAT_WRAPPER(openat)
OPENAT_WRAPPER(openat64)

// For the tests: the shim is loaded (dlsym(RTLD_DEFAULT, "posegraph_libcamera_shim")).
int posegraph_libcamera_shim(void) { return 1; }

int ioctl(int fd, unsigned long request, ...) {
  REAL(ioctl);
  va_list ap;
  va_start(ap, request);
  void* arg = va_arg(ap, void*);
  va_end(ap);
  if (request == UDMABUF_CREATE && is_fake_udmabuf(fd)) {
    const struct udmabuf_create* c = (const struct udmabuf_create*)arg;
    if (c->offset != 0 || !is_memfd((int)c->memfd)) {
      errno = EINVAL;
      return -1;
    }
    return fcntl((int)c->memfd, (c->flags & UDMABUF_FLAGS_CLOEXEC) ? F_DUPFD_CLOEXEC : F_DUPFD, 0);
  }
  const int r = real(fd, request, arg);
  if (r < 0 && (request == DMA_BUF_IOCTL_SYNC || request == DMA_BUF_SET_NAME) && is_memfd(fd))
    return 0;
  return r;
}
