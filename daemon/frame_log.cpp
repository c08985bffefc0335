#include "daemon/frame_log.h"

#include <array>
#include <cerrno>
#include <cstring>

#include "daemon/modbus/registers.h"

namespace posegraph::daemon {

Status FrameLog::open(const std::string& path) {
  close();
  f_ = std::fopen(path.c_str(), "we");
  if (!f_) return Error{path + ": cannot create the frame log (log.frames): " + std::strerror(errno)};
  return {};
}

void FrameLog::write(const PoseSnapshot& s, int joint_count) {
  if (!f_) return;
  RegisterLayout layout;
  layout.joint_count = joint_count;
  std::array<std::uint16_t, 18 + 3 * kMaxJoints> regs{};
  encode_pose_block(s, layout, true, regs);
  std::fprintf(f_, "%u %u %u %u %u", static_cast<unsigned>(s.sequence), static_cast<unsigned>(s.node),
               static_cast<unsigned>(regs[reg::kStatus]), static_cast<unsigned>(regs[reg::kError]),
               static_cast<unsigned>(regs[reg::kConfidence]));
  for (int i = 0; i < 3 * joint_count; ++i)
    std::fprintf(f_, " %d", static_cast<int>(static_cast<std::int16_t>(regs[static_cast<std::size_t>(reg::kAngles + i)])));
  std::fputc('\n', f_);
}

void FrameLog::close() {
  if (f_) std::fclose(f_);
  f_ = nullptr;
}

}  // namespace posegraph::daemon
