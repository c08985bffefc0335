#include "config.h"

#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "algo/core/read_file.h"
#include "algo/core/toml_input.h"
#include "algo/track/tracker.h"

namespace posegraph::daemon {
namespace {

// Reads typed values out of one table and remembers which keys were consumed, so that every
// key left over can be reported as unknown with its line.
class Table {
 public:
  Table(const toml::table* t, std::string prefix, const std::string& file, std::string& err)
      : t_(t), prefix_(std::move(prefix)), file_(file), err_(err) {}

  std::string where(const toml::node& n, const std::string& key) const {
    return file_ + ":" + std::to_string(n.source().begin.line) + ": " + prefix_ + key + ": ";
  }
  void fail(const toml::node& n, const std::string& key, const std::string& msg) {
    if (err_.empty()) err_ = where(n, key) + msg;
  }
  const toml::node* get(const std::string& key) {
    seen_.insert(key);
    return t_ ? t_->get(key) : nullptr;
  }

  void str(const std::string& key, std::string& out, std::initializer_list<const char*> allowed = {}) {
    const toml::node* n = get(key);
    if (!n) return;
    if (!n->is_string()) return fail(*n, key, "expected a string");
    const std::string v = n->as_string()->get();
    if (allowed.size()) {
      std::string list;
      for (const char* a : allowed) {
        if (v == a) {
          out = v;
          return;
        }
        list += list.empty() ? std::string("\"") + a + "\"" : std::string(", \"") + a + "\"";
      }
      return fail(*n, key, "\"" + v + "\" is not one of " + list);
    }
    out = v;
  }
  void boolean(const std::string& key, bool& out) {
    const toml::node* n = get(key);
    if (!n) return;
    if (!n->is_boolean()) return fail(*n, key, "expected true or false");
    out = n->as_boolean()->get();
  }
  void integer(const std::string& key, int& out, long lo, long hi) {
    const toml::node* n = get(key);
    if (!n) return;
    if (!n->is_integer()) return fail(*n, key, "expected an integer");
    const long v = static_cast<long>(n->as_integer()->get());
    if (v < lo || v > hi)
      return fail(*n, key, std::to_string(v) + " is out of range " + std::to_string(lo) + ".." + std::to_string(hi));
    out = static_cast<int>(v);
  }
  void integer(const std::string& key, int& out, const IntLimit& limit) { integer(key, out, limit.lo, limit.hi); }
  void number(const std::string& key, double& out, double lo, double hi) {
    const toml::node* n = get(key);
    if (!n) return;
    double v = 0;
    if (n->is_floating_point()) v = n->as_floating_point()->get();
    else if (n->is_integer()) v = static_cast<double>(n->as_integer()->get());
    else return fail(*n, key, "expected a number");
    if (!(v >= lo && v <= hi)) {
      std::ostringstream s;
      s << v << " is out of range " << lo << ".." << hi;
      return fail(*n, key, s.str());
    }
    out = v;
  }
  void strings(const std::string& key, std::vector<std::string>& out) {
    const toml::node* n = get(key);
    if (!n) return;
    if (!n->is_array()) return fail(*n, key, "expected an array of strings");
    out.clear();
    for (const toml::node& e : *n->as_array()) {
      if (!e.is_string()) return fail(e, key, "expected an array of strings");
      out.push_back(e.as_string()->get());
    }
  }
  // Reports keys nobody asked for.
  void finish() {
    if (!t_) return;
    for (const auto& [k, v] : *t_) {
      const std::string key(k.str());
      if (!seen_.count(key)) fail(v, key, v.is_table() ? "unknown table" : "unknown key");
    }
  }
  const toml::table* sub(const std::string& key) {
    const toml::node* n = get(key);
    if (!n) return nullptr;
    if (!n->is_table()) {
      fail(*n, key, "expected a table");
      return nullptr;
    }
    return n->as_table();
  }

 private:
  const toml::table* t_;
  std::string prefix_;
  const std::string& file_;
  std::string& err_;
  std::set<std::string> seen_;
};

}  // namespace

Result<DaemonConfig> parse_config(std::string_view text, const std::string& name) {
  auto parsed = parse_toml(text, name, kMaxConfigBytes);
  if (!parsed) return Error{parsed.error()};
  const toml::table& root = *parsed;
  DaemonConfig c;
  c.source = name;
  std::string err;
  Table top(&root, "", name, err);

  Table graph(top.sub("graph"), "graph.", name, err);
  graph.str("path", c.graph_path);
  graph.finish();

  Table cam(top.sub("camera"), "camera.", name, err);
  cam.str("backend", c.camera_backend, {"libcamera", "file"});
  cam.str("id", c.camera_id);
  cam.str("file", c.file_path);
  cam.boolean("loop", c.file_loop);
  cam.boolean("realtime", c.file_realtime);
  cam.integer("width", c.width, 16, 8192);
  cam.integer("height", c.height, 16, 8192);
  cam.number("fps", c.fps, 1, 240);
  cam.integer("timeout_ms", c.timeout_ms, 50, 600000);
  cam.integer("retry_initial_ms", c.retry_initial_ms, 10, 600000);
  cam.integer("retry_max_ms", c.retry_max_ms, 10, 3600000);
  cam.finish();

  Table tr(top.sub("tracking"), "tracking.", name, err);
  tr.integer("lag", c.lag, 0, 60);
  tr.number("lost_threshold", c.lost_threshold, 0, 1);
  tr.integer("lost_frames", c.lost_frames, 1, 10000);
  tr.integer("queue_depth", c.queue_depth, 1, 64);
  tr.number("colour_weight", c.colour_weight, 0, 8);
  tr.number("turn_cost", c.turn_cost, 0, 8);
  tr.integer("blend", c.blend, 1, kMaxBlend);
  tr.integer("temporal", c.temporal, 0, kMaxTemporal);
  tr.finish();

  Table mb(top.sub("modbus"), "modbus.", name, err);
  mb.boolean("enabled", c.modbus_enabled);
  mb.str("bind", c.modbus_bind);
  mb.integer("port", c.modbus_port, modbus_limits::kPort);
  mb.integer("unit_id", c.unit_id, modbus_limits::kUnitId);
  mb.strings("allow", c.allow);
  mb.integer("max_clients", c.max_clients, modbus_limits::kMaxClients);
  mb.integer("idle_timeout_ms", c.idle_timeout_ms, modbus_limits::kIdleTimeoutMs);
  mb.integer("evict_idle_ms", c.evict_idle_ms, modbus_limits::kEvictIdleMs);
  mb.boolean("allow_writes", c.allow_writes);
  mb.strings("joints", c.joints);
  mb.boolean("floats", c.floats);
  std::string order = c.float_low_word_first ? "low_first" : "high_first";
  mb.str("float_word_order", order, {"high_first", "low_first"});
  c.float_low_word_first = order == "low_first";
  mb.finish();

  Table gp(top.sub("gpio"), "gpio.", name, err);
  gp.str("backend", c.gpio_backend, {"gpiod", "none"});
  gp.str("chip", c.gpio_chip);
  static const char* const kLines[] = {"ready", "tracking", "fault", "heartbeat"};
  for (int i = 0; i < 4; ++i) {
    gp.integer(std::string(kLines[i]) + "_line", c.line_offsets[i], -1, 4095);
    gp.boolean(std::string(kLines[i]) + "_active_low", c.line_active_low[i]);
  }
  gp.integer("reacquire_line", c.reacquire_offset, -1, 4095);
  gp.boolean("reacquire_active_low", c.reacquire_active_low);
  gp.finish();

  Table sg(top.sub("segment"), "segment.", name, err);
  sg.str("plate", c.plate_path);
  sg.str("state_dir", c.state_dir);
  sg.boolean("learn_plate", c.learn_plate);
  sg.integer("plate_frames", c.plate_frames, 1, 10000);
  sg.integer("absorb_still_s", c.absorb_still_s, 0, 86400);
  sg.boolean("mix_person", c.mix_person);
  sg.str("ignore_mask", c.ignore_mask);
  if (const toml::node* n = sg.get("ignore")) {
    const toml::array* a = n->as_array();
    if (!a) {
      sg.fail(*n, "ignore", "expected an array of [x, y, width, height] rectangles");
    } else {
      for (const toml::node& e : *a) {
        const toml::array* r = e.as_array();
        bool ok = r && r->size() == 4;
        DaemonConfig::Rect4 q;
        int* f[4] = {&q.x, &q.y, &q.width, &q.height};
        for (std::size_t i = 0; ok && i < 4; ++i) {
          const toml::node* v = r->get(i);
          ok = v && v->is_integer() && v->as_integer()->get() >= 0 && v->as_integer()->get() <= 8192;
          if (ok) *f[i] = static_cast<int>(v->as_integer()->get());
        }
        if (!ok || q.width <= 0 || q.height <= 0) {
          sg.fail(e, "ignore", "expected [x, y, width, height] with x, y >= 0 and width, height > 0");
          break;
        }
        c.ignore.push_back(q);
      }
    }
  }
  sg.finish();

  Table lg(top.sub("log"), "log.", name, err);
  lg.str("level", c.log_level, {"debug", "info", "warn", "error"});
  lg.str("frames", c.frames_log);
  lg.finish();
  top.finish();
  if (!err.empty()) return Error{err};

  // Cross-field checks (reported at the table's line where possible).
  auto line_of = [&](const char* table) {
    const toml::node* n = root.get(table);
    return name + ":" + std::to_string(n ? n->source().begin.line : 1) + ": ";
  };
  if (c.graph_path.empty()) return Error{line_of("graph") + "graph.path: missing key (the graph file to load)"};
  // Relative paths are relative to the configuration file's folder, not the working directory.
  const std::filesystem::path base = std::filesystem::path(name).parent_path();
  auto resolve = [&](std::string& p) {
    if (!p.empty() && std::filesystem::path(p).is_relative()) p = (base / p).lexically_normal().string();
  };
  resolve(c.graph_path);
  resolve(c.file_path);
  resolve(c.plate_path);
  resolve(c.ignore_mask);
  for (const auto& r : c.ignore)
    if (r.x + r.width > c.width || r.y + r.height > c.height)
      return Error{line_of("segment") + "segment.ignore: rectangle [" + std::to_string(r.x) + ", " + std::to_string(r.y) +
                   ", " + std::to_string(r.width) + ", " + std::to_string(r.height) + "] is outside the " +
                   std::to_string(c.width) + "x" + std::to_string(c.height) + " frame"};
  resolve(c.frames_log);
  if (c.camera_backend == "file" && c.file_path.empty())
    return Error{line_of("camera") + "camera.file: missing key (required with backend = \"file\")"};
  if (c.retry_max_ms < c.retry_initial_ms)
    return Error{line_of("camera") + "camera.retry_max_ms: must be at least camera.retry_initial_ms"};
  if (c.gpio_backend == "gpiod") {
    std::set<int> used;
    for (int i = 0; i < 4; ++i)
      if (c.line_offsets[i] >= 0 && !used.insert(c.line_offsets[i]).second)
        return Error{line_of("gpio") + "gpio." + kLines[i] + "_line: offset " + std::to_string(c.line_offsets[i]) +
                     " is used twice"};
    if (c.reacquire_offset >= 0 && used.count(c.reacquire_offset))
      return Error{line_of("gpio") + "gpio.reacquire_line: offset is also an output"};
  }
  return c;
}

Result<DaemonConfig> load_config(const std::string& path) {
  auto text = read_regular_file(path, kMaxConfigBytes, "configuration file");
  if (!text) return Error{text.error()};
  return parse_config(*text, path);
}

}  // namespace posegraph::daemon
