#pragma once
// Where the CMU motion capture clips are, for the tests and the benchmarks:
// $POSEGRAPH_MOCAP_DIR, else ../shared/mocap/train beside the checkout (POSEGRAPH_SOURCE_DIR,
// defined by the tests' and benchmarks' CMake). The data is never in the repository.
#include <cstdlib>
#include <string>

namespace posegraph::test {

inline std::string mocap_dir() {
  if (const char* e = std::getenv("POSEGRAPH_MOCAP_DIR"); e && *e) return e;
  return std::string(POSEGRAPH_SOURCE_DIR) + "/../shared/mocap/train";
}

}  // namespace posegraph::test
