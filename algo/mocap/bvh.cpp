// BVH reader, writer and forward kinematics (see bvh.h).
//
// The reader works on the whole file held in memory: a hand-written scanner walks the buffer
// once, counting lines, and parses numbers with std::from_chars. The hierarchy is parsed with an
// explicit stack (no recursion) whose depth is capped, and nothing is reserved from the claimed
// frame count beyond what the remaining bytes could possibly hold, so arbitrary input can
// neither crash the reader nor make it allocate without bound.
#include "algo/mocap/bvh.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <system_error>

#include "algo/core/read_file.h"

namespace posegraph {

namespace {

constexpr std::size_t kMaxDepth = 256;  // nesting limit of JOINT / End Site blocks
constexpr int kMaxChannelsPerJoint = 6;

constexpr std::array<const char*, 6> kChannelNames = {"Xposition", "Yposition", "Zposition",
                                                      "Xrotation", "Yrotation", "Zrotation"};

char lower(char c) {
  return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (lower(a[i]) != lower(b[i])) return false;
  return true;
}

// Whitespace within a line ('\n' ends a line and is handled separately).
bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

// A token quoted for an error message: at most 40 bytes, non-printable bytes escaped.
std::string quoted(std::string_view s) {
  std::string out = "'";
  const std::size_t n = std::min<std::size_t>(s.size(), 40);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  if (s.size() > n) out += "...";
  out += "'";
  return out;
}

// A finite double; accepts a leading '+', which std::from_chars does not.
bool parse_double(std::string_view s, double& out) {
  const char* b = s.data();
  const char* e = b + s.size();
  if (b != e && *b == '+') {
    ++b;
    if (b == e || *b == '+' || *b == '-') return false;
  }
  if (b == e) return false;
  const auto [ptr, ec] = std::from_chars(b, e, out);
  return ec == std::errc() && ptr == e && std::isfinite(out);
}

bool parse_uint(std::string_view s, std::uint64_t& out) {
  const char* b = s.data();
  const char* e = b + s.size();
  if (b != e && *b == '+') ++b;
  if (b == e) return false;
  const auto [ptr, ec] = std::from_chars(b, e, out);
  return ec == std::errc() && ptr == e;
}

struct Token {
  std::string_view text;  // empty at end of input
  std::int64_t line = 0;
};

class Parser {
 public:
  Parser(std::string_view text, const std::string& name, const BvhReadOptions& opt)
      : p_(text.data()), end_(text.data() + text.size()), name_(name), opt_(opt) {}

  Result<Motion> run();

 private:
  Error error(std::int64_t line, const std::string& what) const {
    return Error{name_ + ":" + std::to_string(line) + ": " + what};
  }

  // Skips blanks and line ends.
  void skip_space() {
    while (p_ != end_) {
      if (*p_ == '\n') {
        ++line_;
      } else if (!is_blank(*p_)) {
        return;
      }
      ++p_;
    }
  }
  void skip_blanks() {
    while (p_ != end_ && is_blank(*p_)) ++p_;
  }
  bool at_line_end() {
    skip_blanks();
    return p_ == end_ || *p_ == '\n';
  }
  // Next whitespace-separated token; '{' and '}' are tokens of their own.
  Token next() {
    skip_space();
    Token t{{}, line_};
    if (p_ == end_) return t;
    const char* b = p_;
    if (*p_ == '{' || *p_ == '}') {
      ++p_;
    } else {
      while (p_ != end_ && *p_ != '\n' && !is_blank(*p_) && *p_ != '{' && *p_ != '}') ++p_;
    }
    t.text = std::string_view(b, static_cast<std::size_t>(p_ - b));
    return t;
  }
  // Next token on the current line only (empty if the line has no more tokens).
  Token next_on_line() {
    if (at_line_end()) return Token{{}, line_};
    return next();
  }
  // The rest of the current line, trimmed; a trailing '{' is split off into `brace`.
  std::string_view rest_of_line(bool& brace) {
    skip_blanks();
    const char* b = p_;
    while (p_ != end_ && *p_ != '\n') ++p_;
    const char* e = p_;
    while (e != b && is_blank(e[-1])) --e;
    brace = false;
    if (e != b && e[-1] == '{') {
      brace = true;
      --e;
      while (e != b && is_blank(e[-1])) --e;
    }
    return std::string_view(b, static_cast<std::size_t>(e - b));
  }

  bool read_number(double& v, Error& err) {
    const Token t = next();
    if (t.text.empty()) {
      err = error(t.line, "unexpected end of file, expected a number");
      return false;
    }
    if (!parse_double(t.text, v)) {
      err = error(t.line, "not a number: " + quoted(t.text));
      return false;
    }
    return true;
  }

  Status parse_hierarchy(Skeleton& skel);
  Result<Motion> parse_motion(Motion& m);

  const char* p_;
  const char* end_;
  std::int64_t line_ = 1;
  const std::string& name_;
  const BvhReadOptions& opt_;
};

Result<Motion> Parser::run() {
  if (end_ - p_ >= 3 && std::memcmp(p_, "\xEF\xBB\xBF", 3) == 0) p_ += 3;  // UTF-8 BOM
  Motion m;
  m.source = name_;
  const Token first = next();
  if (first.text.empty()) return error(1, "empty file");
  if (!iequals(first.text, "HIERARCHY"))
    return error(first.line, "missing HIERARCHY (file starts with " + quoted(first.text) + ")");
  if (Status s = parse_hierarchy(m.skeleton); !s.ok()) return Error{s.error()};
  return parse_motion(m);
}

// Everything after HIERARCHY up to and including MOTION.
Status Parser::parse_hierarchy(Skeleton& skel) {
  struct Open {
    int joint;          // the joint this block belongs to (for an End Site: its owner)
    bool end_site;      // an End Site block
    std::int64_t line;  // line of its '{'
    bool has_offset = false;
    bool has_channels = false;
    bool has_children = false;
  };
  std::vector<Open> stack;
  bool root_done = false;

  // Reads the '{' that must follow ROOT/JOINT/End Site (unless it ended that line).
  auto open_block = [&](int joint, bool end_site, bool brace_seen,
                        std::int64_t keyword_line) -> Status {
    std::int64_t line = keyword_line;
    if (!brace_seen) {
      const Token t = next();
      if (t.text != "{")
        return error(
            t.line,
            "expected '{' after " +
                (end_site ? std::string("End Site") : "joint " + quoted(skel.joints[joint].name)) +
                (t.text.empty() ? ", found end of file" : ", found " + quoted(t.text)));
      line = t.line;
    }
    if (stack.size() >= kMaxDepth)
      return error(line, "joints nested deeper than " + std::to_string(kMaxDepth) + " levels");
    stack.push_back(Open{joint, end_site, line});
    return {};
  };

  auto add_joint = [&](int parent, std::int64_t line) -> Status {
    bool brace = false;
    const std::string_view name = rest_of_line(brace);
    if (name.empty()) return error(line, "missing joint name");
    Joint j;
    j.name = std::string(name);
    j.parent = parent;
    j.first_channel = skel.channel_count;
    skel.joints.push_back(std::move(j));
    return open_block(static_cast<int>(skel.joints.size()) - 1, false, brace, line);
  };

  for (;;) {
    const Token t = next();
    if (t.text.empty()) {
      if (!stack.empty()) {
        const Open& o = stack.back();
        return error(t.line, "unexpected end of file: unbalanced braces, '{' of " +
                                 (o.end_site ? std::string("an End Site of ") : std::string()) +
                                 "joint " + quoted(skel.joints[o.joint].name) + " at line " +
                                 std::to_string(o.line) + " is not closed");
      }
      if (!root_done) return error(t.line, "missing ROOT");
      return error(t.line, "missing MOTION");
    }

    if (stack.empty()) {
      if (iequals(t.text, "MOTION")) {
        if (!root_done) return error(t.line, "MOTION before any ROOT");
        return {};
      }
      if (iequals(t.text, "ROOT")) {
        if (root_done) return error(t.line, "more than one ROOT is not supported");
        if (Status s = add_joint(-1, t.line); !s.ok()) return s;
        continue;
      }
      if (t.text == "}") return error(t.line, "unbalanced braces: '}' without a matching '{'");
      if (iequals(t.text, "JOINT") || iequals(t.text, "End") || iequals(t.text, "OFFSET") ||
          iequals(t.text, "CHANNELS"))
        return error(t.line, quoted(t.text) + " outside the ROOT block");
      return error(t.line, "unexpected " + quoted(t.text) +
                               (root_done ? ", expected MOTION" : ", expected ROOT"));
    }

    Open& top = stack.back();
    Joint& joint = skel.joints[top.joint];
    if (iequals(t.text, "OFFSET")) {
      if (top.has_offset) return error(t.line, "second OFFSET in joint " + quoted(joint.name));
      Vec3 v;
      Error err;
      if (!read_number(v.x, err) || !read_number(v.y, err) || !read_number(v.z, err)) return err;
      (top.end_site ? joint.end_site : joint.offset) = v;
      top.has_offset = true;
    } else if (t.text == "}") {
      if (!top.has_offset)
        return error(t.line, "missing OFFSET in " +
                                 (top.end_site ? std::string("End Site of ") : std::string()) +
                                 "joint " + quoted(joint.name));
      const bool was_root = !top.end_site && joint.parent < 0;
      stack.pop_back();
      if (was_root) root_done = true;
    } else if (top.end_site) {
      if (iequals(t.text, "MOTION"))
        return error(t.line, "unbalanced braces: MOTION inside an End Site ('{' at line " +
                                 std::to_string(top.line) + " is not closed)");
      return error(t.line, "unexpected " + quoted(t.text) + " in End Site, expected OFFSET or '}'");
    } else if (iequals(t.text, "CHANNELS")) {
      if (top.has_channels) return error(t.line, "second CHANNELS in joint " + quoted(joint.name));
      if (top.has_children)
        return error(t.line, "CHANNELS of joint " + quoted(joint.name) + " after its child joints");
      top.has_channels = true;
      const Token c = next_on_line();
      std::uint64_t n = 0;
      if (c.text.empty() || !parse_uint(c.text, n) || n > kMaxChannelsPerJoint)
        return error(c.line, "bad CHANNELS count " +
                                 (c.text.empty() ? std::string("(missing)") : quoted(c.text)) +
                                 ", expected 0 to 6");
      joint.first_channel = skel.channel_count;
      for (std::uint64_t i = 0; i < n; ++i) {
        const Token ct = next();
        Channel ch{};
        if (ct.text.empty())
          return error(ct.line,
                       "unexpected end of file in CHANNELS of joint " + quoted(joint.name));
        if (!parse_channel(ct.text, ch))
          return error(ct.line, "unknown channel name " + quoted(ct.text));
        if (std::find(joint.channels.begin(), joint.channels.end(), ch) != joint.channels.end())
          return error(ct.line, "duplicate channel " + quoted(ct.text));
        joint.channels.push_back(ch);
      }
      skel.channel_count += static_cast<int>(n);
    } else if (iequals(t.text, "JOINT")) {
      top.has_children = true;
      const int parent = top.joint;
      if (Status s = add_joint(parent, t.line); !s.ok()) return s;
    } else if (iequals(t.text, "End")) {
      if (joint.has_end_site)
        return error(t.line, "second End Site in joint " + quoted(joint.name));
      joint.has_end_site = true;
      bool brace = false;
      (void)rest_of_line(brace);  // "Site"
      const int owner = top.joint;
      if (Status s = open_block(owner, true, brace, t.line); !s.ok()) return s;
    } else if (iequals(t.text, "MOTION")) {
      return error(t.line, "unbalanced braces: MOTION inside joint " + quoted(joint.name) +
                               " ('{' at line " + std::to_string(top.line) + " is not closed)");
    } else if (t.text == "{") {
      return error(t.line, "unbalanced braces: unexpected '{' in joint " + quoted(joint.name));
    } else {
      return error(t.line, "unexpected " + quoted(t.text) + " in joint " + quoted(joint.name));
    }
  }
}

Result<Motion> Parser::parse_motion(Motion& m) {
  // Frames: N
  const Token f = next();
  if (f.text.empty()) return error(f.line, "missing Frames: after MOTION (end of file)");
  if (!iequals(f.text, "Frames:"))
    return error(f.line, "missing Frames: after MOTION (found " + quoted(f.text) + ")");
  const Token n_tok = next_on_line();
  std::uint64_t frames = 0;
  if (n_tok.text.empty()) return error(n_tok.line, "missing frame count after Frames:");
  if (!parse_uint(n_tok.text, frames))
    return error(n_tok.line, "bad frame count " + quoted(n_tok.text));
  if (frames > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
    return error(n_tok.line, "frame count " + quoted(n_tok.text) + " is too large");
  if (!at_line_end()) return error(line_, "unexpected text after the frame count");

  // Frame Time: t
  const Token ft = next();
  const Token ft2 = iequals(ft.text, "Frame") ? next_on_line() : Token{};
  if (!iequals(ft2.text, "Time:"))
    return error(ft.line, "missing Frame Time: after Frames:" +
                              (ft.text.empty() ? std::string(" (end of file)")
                                               : " (found " + quoted(ft.text) + ")"));
  const Token t_tok = next_on_line();
  if (t_tok.text.empty()) return error(t_tok.line, "missing value after Frame Time:");
  double frame_time = 0;
  if (!parse_double(t_tok.text, frame_time))
    return error(t_tok.line, "not a number: " + quoted(t_tok.text));
  if (!(frame_time > 0)) return error(t_tok.line, "Frame Time must be positive");
  if (!at_line_end()) return error(line_, "unexpected text after the frame time");
  m.frame_time = frame_time;

  const auto cc = static_cast<std::size_t>(m.skeleton.channel_count);
  if (cc == 0) {
    skip_space();
    if (frames > 0 || p_ != end_)
      return error(line_, "the HIERARCHY declares no channels, so frames cannot be read");
    return std::move(m);
  }

  // Reserve no more than the remaining bytes could hold: a value takes at least two bytes
  // (one digit and a separator), except possibly the file's very last one.
  const auto remaining = static_cast<std::uint64_t>(end_ - p_);
  const std::uint64_t possible = remaining / (2 * cc) + 1;
  m.values.reserve(static_cast<std::size_t>(std::min(frames, possible)) * cc);

  for (std::uint64_t fr = 0; fr < frames; ++fr) {
    skip_space();
    if (p_ == end_)
      return error(line_, "truncated file: Frames: says " + std::to_string(frames) +
                              " frames but only " + std::to_string(fr) + " are present");
    const std::int64_t frame_line = line_;
    const std::size_t base = m.values.size();
    m.values.resize(base + cc);
    double* out = m.values.data() + base;
    std::size_t got = 0;
    bool all_zero = true;
    while (!at_line_end()) {
      const char* b = p_;
      while (p_ != end_ && *p_ != '\n' && !is_blank(*p_)) ++p_;
      const std::string_view tok(b, static_cast<std::size_t>(p_ - b));
      double v = 0;
      if (!parse_double(tok, v)) return error(frame_line, "not a number: " + quoted(tok));
      if (got < cc) out[got] = v;
      all_zero = all_zero && v == 0;
      ++got;
    }
    if (got != cc)
      return error(frame_line, "frame " + std::to_string(fr) + " has " + std::to_string(got) +
                                   " values, expected " + std::to_string(cc));
    if (opt_.skip_zero_frames && all_zero) {
      m.values.resize(base);
      ++m.skipped_zero_frames;
    }
  }
  skip_space();
  if (p_ != end_)
    return error(line_,
                 "more data than the " + std::to_string(frames) + " frames that Frames: declares");
  return std::move(m);
}

// Output helpers for the writer.
void append_fixed(std::string& out, double v) {
  std::array<char, 400> buf{};  // fixed notation of the largest double fits
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed, 6);
  out.append(buf.data(), r.ptr);
}

void append_shortest(std::string& out, double v) {
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  out.append(buf.data(), r.ptr);
}

std::string writable_name(const std::string& name, std::size_t index) {
  if (name.empty()) return "joint" + std::to_string(index);
  std::string s = name;
  for (char& c : s)
    if (c == '\n' || is_blank(c) || c == '{' || c == '}') c = '_';
  return s;
}

}  // namespace

bool parse_channel(std::string_view name, Channel& out) {
  for (std::size_t i = 0; i < kChannelNames.size(); ++i) {
    if (iequals(name, kChannelNames[i])) {
      out = static_cast<Channel>(i);
      return true;
    }
  }
  return false;
}

const char* channel_name(Channel c) {
  const auto i = static_cast<std::size_t>(c);
  return i < kChannelNames.size() ? kChannelNames[i] : "?";
}

int Skeleton::find(std::string_view name) const {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == name) return static_cast<int>(i);
  return -1;
}

bool Skeleton::same_structure(const Skeleton& o) const {
  if (joints.size() != o.joints.size() || channel_count != o.channel_count) return false;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const Joint& a = joints[i];
    const Joint& b = o.joints[i];
    if (a.name != b.name || a.parent != b.parent || a.channels != b.channels ||
        a.first_channel != b.first_channel)
      return false;
  }
  return true;
}

Result<Motion> parse_bvh(std::string_view text, const std::string& name_for_errors,
                         const BvhReadOptions& opt) {
  Parser parser(text, name_for_errors, opt);
  return parser.run();
}

Result<Motion> read_bvh(const std::string& path, const BvhReadOptions& opt) {
  auto text = read_regular_file(path, kMaxBvhBytes, "BVH file");
  if (!text) return Error{text.error()};
  return parse_bvh(*text, path, opt);
}

std::string format_bvh(const Motion& motion) {
  const Skeleton& skel = motion.skeleton;
  const std::size_t n = skel.joints.size();
  std::string out;
  const int frames = motion.frame_count();
  out.reserve(4096 + n * 160 +
              static_cast<std::size_t>(frames) * static_cast<std::size_t>(skel.channel_count) * 11);

  // Children lists (joint order), then an iterative depth-first walk.
  std::vector<std::vector<int>> children(n);
  std::vector<int> roots;
  for (std::size_t i = 0; i < n; ++i) {
    const int p = skel.joints[i].parent;
    if (p >= 0 && static_cast<std::size_t>(p) < i)
      children[static_cast<std::size_t>(p)].push_back(static_cast<int>(i));
    else
      roots.push_back(static_cast<int>(i));
  }
  std::vector<int> order;  // joints in the order their CHANNELS are written
  order.reserve(n);

  auto indent = [&](std::size_t depth) { out.append(depth, '\t'); };
  auto offset_line = [&](std::size_t depth, const Vec3& v) {
    indent(depth);
    out += "OFFSET ";
    append_fixed(out, v.x);
    out += ' ';
    append_fixed(out, v.y);
    out += ' ';
    append_fixed(out, v.z);
    out += '\n';
  };

  out += "HIERARCHY\n";
  struct Item {
    int joint;
    std::size_t next_child;
  };
  std::vector<Item> stack;
  for (const int r : roots) {
    auto open = [&](int j) {
      const Joint& jt = skel.joints[static_cast<std::size_t>(j)];
      const std::size_t depth = stack.size();
      indent(depth);
      out += (jt.parent < 0 || depth == 0) ? "ROOT " : "JOINT ";
      out += writable_name(jt.name, static_cast<std::size_t>(j));
      out += '\n';
      indent(depth);
      out += "{\n";
      offset_line(depth + 1, jt.offset);
      indent(depth + 1);
      out += "CHANNELS ";
      out += std::to_string(jt.channels.size());
      for (const Channel c : jt.channels) {
        out += ' ';
        out += channel_name(c);
      }
      out += '\n';
      order.push_back(j);
      stack.push_back(Item{j, 0});
    };
    open(r);
    while (!stack.empty()) {
      Item& top = stack.back();
      const auto& ch = children[static_cast<std::size_t>(top.joint)];
      if (top.next_child < ch.size()) {
        const int c = ch[top.next_child++];
        open(c);
        continue;
      }
      const Joint& jt = skel.joints[static_cast<std::size_t>(top.joint)];
      const std::size_t depth = stack.size() - 1;
      if (jt.has_end_site) {
        indent(depth + 1);
        out += "End Site\n";
        indent(depth + 1);
        out += "{\n";
        offset_line(depth + 2, jt.end_site);
        indent(depth + 1);
        out += "}\n";
      }
      indent(depth);
      out += "}\n";
      stack.pop_back();
    }
  }

  out += "MOTION\nFrames: ";
  out += std::to_string(frames);
  out += "\nFrame Time: ";
  append_shortest(out, motion.frame_time);
  out += '\n';
  for (int f = 0; f < frames; ++f) {
    const std::span<const double> v = motion.frame(f);
    bool first = true;
    for (const int j : order) {
      const Joint& jt = skel.joints[static_cast<std::size_t>(j)];
      for (std::size_t k = 0; k < jt.channels.size(); ++k) {
        const std::size_t idx = static_cast<std::size_t>(jt.first_channel) + k;
        if (!first) out += ' ';
        first = false;
        append_fixed(out, idx < v.size() ? v[idx] : 0.0);
      }
    }
    out += '\n';
  }
  return out;
}

Status write_bvh(const std::string& path, const Motion& motion) {
  auto finite = [](const Vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
  };
  for (const Joint& j : motion.skeleton.joints)
    if (!finite(j.offset) || !finite(j.end_site))
      return Error{path + ": cannot write: joint '" + j.name + "' has a non-finite offset"};
  for (const double v : motion.values)
    if (!std::isfinite(v)) return Error{path + ": cannot write: non-finite channel value"};
  if (!(motion.frame_time > 0) || !std::isfinite(motion.frame_time))
    return Error{path + ": cannot write: frame time must be positive"};

  const std::string text = format_bvh(motion);
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return Error{path + ": cannot write " + tmp + ": " + std::strerror(errno)};
  const std::size_t written = std::fwrite(text.data(), 1, text.size(), f);
  int err = errno;
  bool ok = written == text.size();
  if (std::fflush(f) != 0) {
    ok = false;
    err = errno;
  }
  if (std::fclose(f) != 0 && ok) {
    ok = false;
    err = errno;
  }
  if (!ok) {
    std::remove(tmp.c_str());
    return Error{path + ": cannot write " + tmp + ": " + std::strerror(err)};
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    err = errno;
    std::remove(tmp.c_str());
    return Error{path + ": cannot rename " + tmp + " to it: " + std::strerror(err)};
  }
  return {};
}

void forward_kinematics(const Skeleton& skel, std::span<const double> frame, double scale,
                        std::span<Vec3> joints, std::span<Vec3> ends, std::span<Mat3> rotations) {
  const std::size_t n = skel.joints.size();
  // The caller's spans hold the results when they are large enough (the usual case, no
  // allocation); otherwise per-thread scratch that only grows.
  thread_local std::vector<Vec3> scratch_pos;
  thread_local std::vector<Mat3> scratch_rot;
  Vec3* pos = joints.data();
  Mat3* rot = rotations.data();
  if (joints.size() < n) {
    if (scratch_pos.size() < n) scratch_pos.resize(n);
    pos = scratch_pos.data();
  }
  if (rotations.size() < n) {
    if (scratch_rot.size() < n) scratch_rot.resize(n);
    rot = scratch_rot.data();
  }

  for (std::size_t i = 0; i < n; ++i) {
    const Joint& j = skel.joints[i];
    Vec3 t = j.offset;
    Mat3 local;
    const std::size_t first =
        j.first_channel >= 0 ? static_cast<std::size_t>(j.first_channel) : frame.size();
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
      const std::size_t idx = first + k;
      const double v = idx < frame.size() ? frame[idx] : 0.0;
      const Channel c = j.channels[k];
      if (is_rotation(c)) {
        local = local * axis_rotation(channel_axis(c), v);
      } else {
        (channel_axis(c) == 0 ? t.x : channel_axis(c) == 1 ? t.y : t.z) += v;
      }
    }
    const bool has_parent = j.parent >= 0 && static_cast<std::size_t>(j.parent) < i;
    if (has_parent) {
      const auto p = static_cast<std::size_t>(j.parent);
      pos[i] = pos[p] + rot[p] * (t * scale);
      rot[i] = rot[p] * local;
    } else {
      pos[i] = t * scale;
      rot[i] = local;
    }
  }

  if (pos != joints.data()) std::copy_n(pos, std::min(n, joints.size()), joints.begin());
  if (rot != rotations.data()) std::copy_n(rot, std::min(n, rotations.size()), rotations.begin());
  const std::size_t ne = std::min(n, ends.size());
  for (std::size_t i = 0; i < ne; ++i) {
    const Joint& j = skel.joints[i];
    ends[i] = j.has_end_site ? pos[i] + rot[i] * (j.end_site * scale) : pos[i];
  }
}

std::array<double, 3> euler_of(const Mat3& r, const std::array<int, 3>& ax, const std::array<double, 3>& near) {
  const int i = ax[0], j = ax[1], k = ax[2];
  const double sg = (j - i + 3) % 3 == 1 ? 1.0 : -1.0;  // an even permutation of x, y, z
  const double b = std::asin(std::clamp(sg * r.m[i][k], -1.0, 1.0));
  const double a = std::atan2(-sg * r.m[j][k], r.m[k][k]);
  const double c = std::atan2(-sg * r.m[i][j], r.m[i][i]);
  const std::array<double, 3> one{rad2deg(a), rad2deg(b), rad2deg(c)};
  const std::array<double, 3> two{one[0] + 180, 180 - one[1], one[2] + 180};
  auto far = [&](const std::array<double, 3>& e) {
    double d = 0;
    for (int q = 0; q < 3; ++q) d += std::fabs(std::remainder(e[q] - near[q], 360.0));
    return d;
  };
  std::array<double, 3> best = far(two) < far(one) ? two : one;
  for (int q = 0; q < 3; ++q) best[q] = near[q] + std::remainder(best[q] - near[q], 360.0);
  return best;
}

}  // namespace posegraph
