#include "algo/vision/camera_model.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <exception>
#include <string>

#include "algo/core/read_file.h"
#include "algo/core/toml_input.h"

namespace posegraph {
namespace {

constexpr double kNearPlane = 0.05;  // metres; closer points are not projected

const char* type_name(toml::node_type t) {
  switch (t) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a floating-point number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

std::string format_number(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, res.ptr);
  // TOML needs a decimal point or exponent to read a float back as a float.
  if (std::isfinite(v) && s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

// Reads the [camera] table, collecting the first error as "FILE:LINE: camera.KEY: message".
class CameraReader {
 public:
  explicit CameraReader(const std::string& file) : file_(file) {}

  Error error(const toml::source_region& where, const std::string& msg) const {
    return Error{file_ + ":" + std::to_string(where.begin.line) + ": " + msg};
  }
  Error key_error(const toml::node& n, const char* key, const std::string& msg) const {
    return error(n.source(), std::string("camera.") + key + ": " + msg);
  }

  // Each getter returns true on success, else false with `err` set.
  bool get_int(const toml::table& t, const char* key, int lo, int hi, int& out, Error& err) const {
    const toml::node* n = t.get(key);
    if (!n) return missing(t, key, err);
    if (!n->is_integer()) {
      err = key_error(*n, key, std::string("expected an integer, got ") + type_name(n->type()));
      return false;
    }
    const std::int64_t v = n->as_integer()->get();
    if (v < lo || v > hi) {
      err = key_error(
          *n, key,
          std::to_string(v) + " is out of range " + std::to_string(lo) + ".." + std::to_string(hi));
      return false;
    }
    out = static_cast<int>(v);
    return true;
  }

  static bool number_of(const toml::node& n, double& out) {
    if (n.is_integer()) {
      out = static_cast<double>(n.as_integer()->get());
      return true;
    }
    if (n.is_floating_point()) {
      out = n.as_floating_point()->get();
      return true;
    }
    return false;
  }

  bool get_number(const toml::table& t, const char* key, double lo, double hi, double& out,
                  Error& err) const {
    const toml::node* n = t.get(key);
    if (!n) return missing(t, key, err);
    if (!number_of(*n, out)) {
      err = key_error(*n, key, std::string("expected a number, got ") + type_name(n->type()));
      return false;
    }
    if (!(out >= lo && out <= hi)) {
      err = key_error(
          *n, key,
          format_number(out) + " is out of range " + format_number(lo) + ".." + format_number(hi));
      return false;
    }
    return true;
  }

  bool get_vec3(const toml::table& t, const char* key, bool required, Vec3& out, Error& err) const {
    const toml::node* n = t.get(key);
    if (!n) return required ? missing(t, key, err) : true;
    const toml::array* a = n->as_array();
    if (!a) {
      err = key_error(*n, key,
                      std::string("expected an array of 3 numbers, got ") + type_name(n->type()));
      return false;
    }
    if (a->size() != 3) {
      err = key_error(
          *n, key,
          "expected an array of 3 numbers, got " + std::to_string(a->size()) + " elements");
      return false;
    }
    double v[3];
    for (std::size_t i = 0; i < 3; ++i) {
      const toml::node& e = *a->get(i);
      if (!number_of(e, v[i])) {
        err = key_error(
            e, key,
            "element " + std::to_string(i) + ": expected a number, got " + type_name(e.type()));
        return false;
      }
      if (!std::isfinite(v[i])) {
        err = key_error(e, key, "element " + std::to_string(i) + ": not a finite number");
        return false;
      }
    }
    out = {v[0], v[1], v[2]};
    return true;
  }

 private:
  bool missing(const toml::table& t, const char* key, Error& err) const {
    err = error(t.source(), std::string("camera.") + key + ": missing key");
    return false;
  }
  const std::string& file_;
};

}  // namespace

Result<CameraModel> parse_camera(std::string_view toml_text, const std::string& name_for_errors) {
  auto parsed = parse_toml(toml_text, name_for_errors, kMaxCameraBytes);
  if (!parsed) return Error{parsed.error()};
  const toml::table& root = *parsed;
  const CameraReader rd(name_for_errors);

  for (auto&& [k, v] : root) {
    if (k.str() != "camera") {
      const auto& src = k.source().begin.line ? k.source() : v.source();
      return rd.error(src, std::string(v.is_table() ? "unknown table [" : "unknown key ") +
                               std::string(k.str()) + (v.is_table() ? "]" : ""));
    }
  }
  const toml::node* cn = root.get("camera");
  if (!cn) return Error{name_for_errors + ":1: missing table [camera]"};
  const toml::table* t = cn->as_table();
  if (!t)
    return rd.error(cn->source(),
                    std::string("camera: expected a table, got ") + type_name(cn->type()));

  static constexpr const char* kKeys[] = {"width",      "height",    "fov_y_deg",
                                          "position_m", "look_at_m", "up"};
  for (auto&& [k, v] : *t) {
    bool known = false;
    for (const char* key : kKeys) known = known || k.str() == key;
    if (!known) {
      const auto& src = k.source().begin.line ? k.source() : v.source();
      return rd.error(src, "unknown key camera." + std::string(k.str()));
    }
  }

  CameraModel cam;
  Error err;
  if (!rd.get_int(*t, "width", 16, 8192, cam.width, err)) return err;
  if (!rd.get_int(*t, "height", 16, 8192, cam.height, err)) return err;
  if (!rd.get_number(*t, "fov_y_deg", 1.0, 170.0, cam.fov_y_deg, err)) return err;
  if (!rd.get_vec3(*t, "position_m", true, cam.position, err)) return err;
  if (!rd.get_vec3(*t, "look_at_m", true, cam.look_at, err)) return err;
  if (!rd.get_vec3(*t, "up", false, cam.up, err)) return err;

  const Vec3 fwd = cam.look_at - cam.position;
  if (norm(fwd) < 1e-9) return rd.key_error(*t->get("look_at_m"), "look_at_m", "equals position_m");
  const toml::node* up_node = t->get("up");
  const toml::node& up_where = up_node ? *up_node : static_cast<const toml::node&>(*t);
  if (norm(cam.up) < 1e-9) return rd.key_error(up_where, "up", "must not be zero");
  if (norm(cross(normalized(fwd), normalized(cam.up))) < 1e-6)
    return rd.key_error(up_where, "up", "is parallel to the viewing direction");
  return cam;
}

Result<CameraModel> load_camera(const std::string& path) {
  auto text = read_regular_file(path, kMaxCameraBytes, "camera file");
  if (!text) return Error{text.error()};
  return parse_camera(*text, path);
}

std::string format_camera(const CameraModel& cam) {
  auto vec = [](const Vec3& v) {
    return "[" + format_number(v.x) + ", " + format_number(v.y) + ", " + format_number(v.z) + "]";
  };
  std::string s = "[camera]\n";
  s += "width = " + std::to_string(cam.width) + "\n";
  s += "height = " + std::to_string(cam.height) + "\n";
  s += "fov_y_deg = " + format_number(cam.fov_y_deg) + "\n";
  s += "position_m = " + vec(cam.position) + "\n";
  s += "look_at_m = " + vec(cam.look_at) + "\n";
  s += "up = " + vec(cam.up) + "\n";
  return s;
}

Projector::Projector(const CameraModel& cam) : cam_(cam) {
  fwd_ = normalized(cam.look_at - cam.position);
  if (norm(fwd_) == 0) fwd_ = {0, 0, -1};
  right_ = cross(fwd_, cam.up);
  if (norm(right_) < 1e-12)
    right_ = cross(fwd_, std::abs(fwd_.y) < 0.9 ? Vec3{0, 1, 0} : Vec3{0, 0, 1});
  right_ = normalized(right_);
  up_ = cross(right_, fwd_);
  f_ = 0.5 * cam.height / std::tan(0.5 * deg2rad(cam.fov_y_deg));
}

bool Projector::project(const Vec3& world, double& px, double& py, double& depth) const {
  const Vec3 d = world - cam_.position;
  depth = dot(d, fwd_);
  if (!(depth > kNearPlane)) return false;
  const double inv = f_ / depth;
  px = 0.5 * cam_.width + dot(d, right_) * inv;
  py = 0.5 * cam_.height - dot(d, up_) * inv;
  return true;
}

}  // namespace posegraph
