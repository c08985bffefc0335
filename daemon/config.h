#pragma once
// posegraphd's configuration (TOML). Every key is documented in config/posegraphd.toml.
// Unknown keys, wrong types and out-of-range values are refused with "FILE:LINE: key: message";
// the daemon then exits with 78 (EX_CONFIG) so systemd does not restart it in a loop.
#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "algo/core/result.h"
#include "daemon/modbus/limits.h"

namespace posegraph::daemon {

inline constexpr int kExitConfig = 78;  // EX_CONFIG

struct DaemonConfig {
  std::string source;  // the file it was read from (for messages)

  // [graph]
  std::string graph_path;

  // [camera]
  std::string camera_backend = "libcamera";  // libcamera | file
  std::string camera_id;                     // libcamera: camera id, "" = first
  std::string file_path;                     // file: video or frame folder
  bool file_loop = true;
  bool file_realtime = true;  // false: as fast as processing allows, lossless (tests, replay)
  int width = 640, height = 480;
  double fps = 30.0;
  int timeout_ms = 1000;       // no frame for this long -> FAULT (camera timeout)
  int retry_initial_ms = 500;  // restart back-off after a camera fault, doubling ...
  int retry_max_ms = 10000;    // ... up to this

  // [tracking]
  int lag = 6;
  double lost_threshold = 0.85;
  int lost_frames = 8;
  int queue_depth = 4;
  double colour_weight = 1.0;  // the live colour cue against heading flips (0: silhouette only)
  double turn_cost = 0.25;     // what a step that turns the heading round costs the path
  int blend = 8;               // published angles: blend of up to this many best candidates (1: the node's)
  int temporal = 3;            // ... and over this many frames each side (at most lag; 0: the frame only)

  bool modbus_enabled = true;
  // [modbus]: defaults and ranges in daemon/modbus/limits.h, shared with ModbusServerConfig.
  std::string modbus_bind = modbus_limits::kBind;
  int modbus_port = modbus_limits::kPort.def;
  int unit_id = modbus_limits::kUnitId.def;
  std::vector<std::string> allow;
  int max_clients = modbus_limits::kMaxClients.def;
  int idle_timeout_ms = modbus_limits::kIdleTimeoutMs.def;
  int evict_idle_ms = modbus_limits::kEvictIdleMs.def;  // when full, a new client evicts one idle this long
  bool allow_writes = false;
  std::vector<std::string> joints;  // empty = the major joints
  bool floats = false;
  bool float_low_word_first = false;

  // [gpio]
  std::string gpio_backend = "none";  // gpiod | none
  std::string gpio_chip = "gpiochip0";
  std::array<int, 4> line_offsets{-1, -1, -1, -1};  // ready, tracking, fault, heartbeat
  std::array<bool, 4> line_active_low{};
  int reacquire_offset = -1;
  bool reacquire_active_low = false;

  // [segment]
  // The clean plate file; "" = plate.pgplate in the state directory ($STATE_DIRECTORY from
  // systemd's StateDirectory=, else state_dir); none of them: learned plates are not kept.
  std::string plate_path;
  std::string state_dir;
  bool learn_plate = true;     // learn one at start (and on request) when nobody is in view
  int plate_frames = 30;       // consecutive frames without a person to learn from
  // A foreground that stands still this long while no posture matches it (furniture moved in
  // after the plate was made) is learned into the plate; 0 = never.
  int absorb_still_s = 30;
  // SegmentOptions::mix_person: blurred limbs and gaps are cut as mixtures of screen and person
  // (for fast motion or long exposures; about 1.5 times the segmentation cost).
  bool mix_person = false;
  struct Rect4 {
    int x = 0, y = 0, width = 0, height = 0;
  };
  std::vector<Rect4> ignore;   // never the person: [[x, y, width, height], ...] in pixels
  std::string ignore_mask;     // never the person: a frame-sized binary PGM, non-zero = ignore

  // [log]
  std::string log_level = "info";
  std::string frames_log;  // one line per processed frame (daemon/frame_log.h); "" = off
};

Result<DaemonConfig> load_config(const std::string& path);
Result<DaemonConfig> parse_config(std::string_view text, const std::string& name);

}  // namespace posegraph::daemon
