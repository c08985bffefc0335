// make_camera() and the file camera module (daemon/backends.cpp): OpenCV is mapped into the
// process only once the file backend is made, the module is found relative to posegraphd as
// the package installs it, and a posegraphd without its module says so instead of failing.
// Built only with OpenCV (natively): without it the file backend is the stub in posegraph_hal.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "daemon/backends.h"
#include "daemon/daemon.h"
#include "hal/system/system_clock.h"

using namespace posegraph;
using namespace posegraph::daemon;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

const std::string kFrames = std::string(POSEGRAPH_SOURCE_DIR) + "/tests/data/golden/frames";

bool mapped(const std::string& name) {
  std::ifstream maps("/proc/self/maps");
  for (std::string line; std::getline(maps, line);)
    if (line.find(name) != std::string::npos) return true;
  return false;
}

// Runs "COMMAND 2>&1"; returns the exit status and the output.
int run(const std::string& command, std::string& out) {
  out.clear();
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return -1;
  char buf[512];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int st = ::pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("posegraph_backends_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

// A --check-config file for the file backend replaying the golden frames.
std::string file_config(const fs::path& dir) {
  const std::string path = (dir / "file.toml").string();
  std::ofstream(path) << "[graph]\npath = \"" << POSEGRAPH_DEFAULT_GRAPH << "\"\n[camera]\nbackend = \"file\"\nfile = \""
                      << kFrames << "\"\n[gpio]\nbackend = \"none\"\n";
  return path;
}

}  // namespace

// First in this program: nothing has loaded the module yet.
TEST(Backends, OpenCvIsMappedOnlyOnceTheFileBackendIsMade) {
  ASSERT_FALSE(mapped("libopencv_core")) << "this test program must not link OpenCV";
  const hal::SystemClock clock;
  DaemonConfig cfg;
  {
    const auto camera = make_camera(cfg, clock);
    EXPECT_STREQ(camera->backend_name(), "libcamera");
  }
  EXPECT_FALSE(mapped("posegraph_file_camera.so"));
  EXPECT_FALSE(mapped("libopencv_imgcodecs"));

  cfg.camera_backend = "file";
  cfg.file_path = kFrames;
  cfg.file_loop = false;
  cfg.file_realtime = false;
  const auto camera = make_camera(cfg, clock);
  EXPECT_TRUE(mapped("posegraph_file_camera.so"));
  EXPECT_TRUE(mapped("libopencv_imgcodecs"));
  EXPECT_STREQ(camera->backend_name(), "file");
  EXPECT_TRUE(camera->lossless());
  ASSERT_EQ(camera->start(camera_config(cfg)), hal::CameraStatus::Ok) << camera->message();
  hal::Frame f;
  ASSERT_EQ(camera->next_frame(f, 1000ms), hal::CameraStatus::Ok) << camera->message();
  EXPECT_EQ(f.view.format, PixelFormat::BGR24);
  EXPECT_EQ(f.view.width, cfg.width);
  EXPECT_EQ(f.view.height, cfg.height);
  camera->release(f);
  camera->stop();
  // A second camera reuses the loaded module.
  EXPECT_EQ(make_camera(cfg, clock)->start(camera_config(cfg)), hal::CameraStatus::Ok);
}

// As the package installs it: posegraphd in sbin, the module in libdir/posegraph, under any
// prefix; and a posegraphd whose module is missing reports the file backend as not available,
// naming the module, instead of failing.
TEST(Backends, ModuleFoundRelativeToPosegraphdAndItsAbsenceExplained) {
  TempDir dir;
  const fs::path sbin = dir.path / "prefix" / "sbin";
  fs::create_directories(sbin);
  fs::copy_file(POSEGRAPHD_PATH, sbin / "posegraphd");
  const std::string config = file_config(dir.path);
  const std::string daemon = (sbin / "posegraphd").string();

  std::string out;
  EXPECT_EQ(run(daemon + " --check-config " + config, out), 0) << out;
  EXPECT_NE(out.find("camera: not available now: file camera: cannot load its module"), std::string::npos) << out;
  EXPECT_NE(out.find("posegraph_file_camera.so"), std::string::npos) << out;

  const fs::path module_dir = sbin / POSEGRAPH_FILE_CAMERA_MODULE_DIR;
  fs::create_directories(module_dir);
  fs::copy_file(POSEGRAPH_FILE_CAMERA_MODULE_PATH, module_dir / "posegraph_file_camera.so");
  EXPECT_EQ(run(daemon + " --check-config " + config, out), 0) << out;
  EXPECT_NE(out.find(": OK (graph"), std::string::npos) << out;
  EXPECT_EQ(out.find("not available"), std::string::npos) << out;
}
