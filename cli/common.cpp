#include "cli/common.h"

#include <fnmatch.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

namespace posegraph::cli {
namespace fs = std::filesystem;

int fail(const std::string& msg) {
  std::fprintf(stderr, "posegraph: error: %s\n", msg.c_str());
  return kExitFail;
}

int write_text_file(const std::string& path, const std::function<void(std::FILE*)>& write) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) return fail(tmp + ": cannot create");
  write(f);
  const bool ok = !std::ferror(f);
  if (std::fclose(f) != 0 || !ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return fail(path + ": cannot write");
  }
  return 0;
}

ProgressLine::ProgressLine() : tty_(isatty(2) != 0) {}

void ProgressLine::operator()(const char* stage, int done, int total) {
  const auto now = std::chrono::steady_clock::now();
  const bool finished = done >= total;
  if (!finished && now - last_ < std::chrono::milliseconds(200) && stage == stage_) return;
  last_ = now;
  stage_ = stage;
  if (tty_) {
    std::fprintf(stderr, "\r  %-10s %d/%d", stage, done, total);
    if (finished) std::fputc('\n', stderr);
  } else if (finished) {
    std::fprintf(stderr, "  %-10s %d/%d done\n", stage, done, total);
  }
}

namespace {

std::vector<std::string> collect_bvh(const std::vector<std::string>& inputs, const std::vector<std::string>& exclude,
                                     std::string& err) {
  std::vector<std::string> files;
  for (const std::string& in : inputs) {
    std::error_code ec;
    if (fs::is_directory(in, ec)) {
      std::vector<std::string> found;
      for (const auto& e : fs::directory_iterator(in, ec))
        if (e.is_regular_file() && (e.path().extension() == ".bvh" || e.path().extension() == ".BVH"))
          found.push_back(e.path().string());
      std::sort(found.begin(), found.end());
      if (found.empty()) err = in + ": no .bvh files in this folder";
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::exists(in, ec)) {
      files.push_back(in);
    } else {
      err = in + ": no such file or folder";
    }
  }
  std::erase_if(files, [&](const std::string& f) {
    const std::string base = fs::path(f).filename().string();
    return std::any_of(exclude.begin(), exclude.end(),
                       [&](const std::string& pat) { return fnmatch(pat.c_str(), base.c_str(), 0) == 0; });
  });
  return files;
}

}  // namespace

Result<std::vector<Motion>> read_clips(const std::vector<std::string>& inputs, const std::vector<std::string>& exclude,
                                       std::vector<std::string>& files) {
  std::string err;
  files = collect_bvh(inputs, exclude, err);
  if (!err.empty()) return Error{err};
  if (files.empty()) return Error{"no BVH files left (--exclude left out every one)"};
  std::vector<Motion> clips;
  ProgressLine progress;
  for (std::size_t i = 0; i < files.size(); ++i) {
    Result<Motion> m = read_bvh(files[i]);
    if (!m) return Error{m.error()};
    clips.push_back(std::move(m).value());
    progress("reading", static_cast<int>(i + 1), static_cast<int>(files.size()));
  }
  return clips;
}

Result<CameraModel> camera_or_default(const std::string& path) {
  if (path.empty()) return CameraModel{};
  return load_camera(path);
}

Motion motion_of_nodes(const Graph& g, const std::vector<std::uint32_t>& nodes, double frame_time) {
  Motion m;
  m.skeleton = g.skeleton();
  m.frame_time = frame_time;
  m.values.reserve(nodes.size() * static_cast<std::size_t>(m.skeleton.channel_count));
  for (std::uint32_t v : nodes) {
    const auto c = g.channels(static_cast<int>(v));
    m.values.insert(m.values.end(), c.begin(), c.end());
  }
  return m;
}

Motion motion_of_outputs(const Graph& g, const std::vector<TrackOutput>& outs, double frame_time) {
  Motion m;
  m.skeleton = g.skeleton();
  m.frame_time = frame_time;
  const std::size_t nc = static_cast<std::size_t>(m.skeleton.channel_count);
  m.values.resize(outs.size() * nc);
  std::vector<float> pose(nc);
  for (std::size_t i = 0; i < outs.size(); ++i) {
    blend_channels(g, outs[i], pose);
    std::copy(pose.begin(), pose.end(), m.values.begin() + static_cast<std::ptrdiff_t>(i * nc));
  }
  return m;
}

bool parse_canonical(const std::string& s, CanonicalSize& out) {
  int w = 0, h = 0;
  char tail = 0;
  if (std::sscanf(s.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w <= 0 || h <= 0 || w % 4 || h % 4) return false;
  out = {w, h};
  return true;
}

CLI::Validator canonical_size_validator() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        CanonicalSize size;
        if (parse_canonical(s, size)) return {};
        return "'" + s + "' is not WxH with both multiples of 4, e.g. 32x48";
      },
      "WxH");
}

}  // namespace posegraph::cli
