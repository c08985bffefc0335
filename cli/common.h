#pragma once
// Helpers shared by the posegraph subcommands: error exit, progress on stderr, BVH input
// lists, camera files and the CLI11 validators that are not built in.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "algo/core/result.h"
#include "algo/graph/graph.h"
#include "algo/mocap/bvh.h"
#include "algo/track/tracker.h"
#include "algo/vision/camera_model.h"
#include "algo/vision/encode.h"

namespace posegraph::cli {

constexpr int kExitFail = 1;   // the command ran and failed (bad input, unwritable output)
constexpr int kExitUsage = 2;  // the command line itself is wrong
// The generated training set of the demo and of `build --generated`.
constexpr unsigned kGeneratedSeeds = 4;
constexpr double kGeneratedSeconds = 5;

// Prints "posegraph: error: MSG" on stderr; returns kExitFail.
int fail(const std::string& msg);

// Writes a text file through `write` to PATH.tmp, then renames it over `path`: a reader never
// sees half a file, and a failed write leaves neither file behind. 0, or fail()'s code naming
// the file.
int write_text_file(const std::string& path, const std::function<void(std::FILE*)>& write);

// Progress on stderr, redrawn in place on a terminal, one line per stage otherwise.
class ProgressLine {
 public:
  ProgressLine();
  void operator()(const char* stage, int done, int total);

 private:
  bool tty_;
  std::string stage_;
  std::chrono::steady_clock::time_point last_{};
};

// Reads the BVH files named in `inputs` or found in its folders (sorted per folder), minus the
// file names that match an `exclude` pattern (fnmatch); `files` receives their paths. The first
// error names the input or file (and line) and stops.
Result<std::vector<Motion>> read_clips(const std::vector<std::string>& inputs, const std::vector<std::string>& exclude,
                                       std::vector<std::string>& files);
// The camera file, or the default camera when `path` is empty.
Result<CameraModel> camera_or_default(const std::string& path);
// One BVH frame per entry of `nodes`: the node's channels.
Motion motion_of_nodes(const Graph& g, const std::vector<std::uint32_t>& nodes, double frame_time);
// The tracker's output poses (blend_channels: the blend of each committed frame's best candidates).
Motion motion_of_outputs(const Graph& g, const std::vector<TrackOutput>& outs, double frame_time);

// "WxH", both positive multiples of 4 (the encoder's block size). False when malformed.
bool parse_canonical(const std::string& s, CanonicalSize& out);
// A CLI11 validator for parse_canonical.
CLI::Validator canonical_size_validator();

}  // namespace posegraph::cli
