#pragma once
// Shared helpers for the tests: small hand-made graphs and the motion-capture location.
#include <algorithm>
#include <chrono>
#include <functional>
#include <thread>
#include <cmath>
#include <cstdlib>
#include <stdlib.h>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>

#include "algo/graph/graph.h"
#include "tests/mocap_dir.h"

namespace posegraph::test {

// The CMU clips: mocap_dir() (tests/mocap_dir.h).

// A fresh folder under $TMPDIR, removed with everything in it at the end of the scope.
struct TempFolder {
  std::filesystem::path path;
  TempFolder() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "posegraph-test-XXXXXX").string();
    path = mkdtemp(tmpl.data());
  }
  ~TempFolder() { std::filesystem::remove_all(path); }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};
inline bool have_mocap() { return std::filesystem::exists(mocap_dir() + "/02_01.bvh"); }
#define POSEGRAPH_REQUIRE_MOCAP()                                                                   \
  do {                                                                                              \
    if (!::posegraph::test::have_mocap())                                                           \
      GTEST_SKIP() << "CMU motion capture not found at " << ::posegraph::test::mocap_dir()          \
                   << " (set POSEGRAPH_MOCAP_DIR to a folder of CMU BVH clips to run this test)";  \
  } while (0)

// Polls `pred` until it holds or `timeout_ms` (real time) passes: for conditions that
// threads of the code under test bring about on their own. Returns the last answer.
inline bool eventually(const std::function<bool()>& pred, int timeout_ms = 10000) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return pred();
}

// Smooth synthetic "distance images": distance to a few random discs.
inline void smooth_image(std::mt19937& rng, CanonicalSize size, std::uint8_t* out) {
  std::uniform_real_distribution<double> ux(0, size.width), uy(0, size.height), ur(2, 8);
  double cx[3], cy[3], r[3];
  for (int k = 0; k < 3; ++k) cx[k] = ux(rng), cy[k] = uy(rng), r[k] = ur(rng);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      double d = 1e9;
      for (int k = 0; k < 3; ++k) d = std::min(d, std::hypot(x - cx[k], y - cy[k]) - r[k]);
      out[y * size.width + x] = static_cast<std::uint8_t>(std::clamp(d * 8.0, 0.0, 255.0));
    }
}

// A graph of `n` nodes on a two-joint skeleton with smooth random images and ring edges.
inline GraphContents small_contents(int n, CanonicalSize size, unsigned seed = 1) {
  GraphContents c;
  Joint root;
  root.name = "Hips";
  root.channels = {Channel::Xposition, Channel::Yposition, Channel::Zposition,
                   Channel::Zrotation, Channel::Yrotation, Channel::Xrotation};
  Joint head;
  head.name = "Head";
  head.parent = 0;
  head.offset = {0, 10, 0};
  head.channels = {Channel::Zrotation, Channel::Yrotation, Channel::Xrotation};
  head.first_channel = 6;
  head.has_end_site = true;
  head.end_site = {0, 3, 0};
  c.skeleton.joints = {root, head};
  c.skeleton.channel_count = 9;
  c.canonical = size;
  c.meta.fps = 30;
  std::mt19937 rng(seed);
  c.images.resize(static_cast<std::size_t>(n) * size.pixels());
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 9; ++k) c.channels.push_back(static_cast<float>(i) * 10.0f + static_cast<float>(k));
    smooth_image(rng, size, c.images.data() + static_cast<std::size_t>(i) * size.pixels());
  }
  c.adjacency.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n && n > 1; ++i) {
    const auto a = static_cast<std::uint32_t>((i + 1) % n), b = static_cast<std::uint32_t>((i + n - 1) % n);
    c.adjacency[i] = a == b ? std::vector<std::uint32_t>{a} : std::vector<std::uint32_t>{std::min(a, b), std::max(a, b)};
  }
  return c;
}

}  // namespace posegraph::test
