#pragma once
// The per-frame record ([log] frames = PATH): one line per processed frame with what a PLC
// reads, for replay tests (tests/test_golden_replay.cpp) and diagnosis. Off by default.
//   sequence node status error confidence angle0 angle1 ...   (registers as decimal numbers;
//   angles are the int16 registers, 0.01 degree)
// Lines are buffered by stdio: no allocation per frame after the first.
#include <cstdio>
#include <string>

#include "algo/core/result.h"
#include "daemon/snapshot.h"

namespace posegraph::daemon {

class FrameLog {
 public:
  FrameLog() = default;
  ~FrameLog() { close(); }
  FrameLog(const FrameLog&) = delete;
  FrameLog& operator=(const FrameLog&) = delete;

  Status open(const std::string& path);  // truncates; the error names the file
  bool is_open() const { return f_ != nullptr; }
  void write(const PoseSnapshot& s, int joint_count);
  void close();

 private:
  std::FILE* f_ = nullptr;
};

}  // namespace posegraph::daemon
