#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "algo/graph/graph.h"

#include "algo/core/read_file.h"
#include "algo/graph/node_stats.h"
#include "algo/mocap/posture.h"

namespace posegraph {
namespace {

constexpr char kMagic[8] = {'P', 'S', 'G', 'R', 'A', 'P', 'H', '1'};
constexpr std::uint32_t kByteOrderMark = 0x01020304;
constexpr std::size_t kHeaderSize = 64;
constexpr std::size_t kAlign = 64;

enum SectionId : std::uint32_t {
  kMeta = 1,
  kSkeleton,
  kCamera,
  kChannels,
  kPositions,
  kImages,
  kStats,
  kCoarse,
  kAdjOffsets,
  kAdj,
  kParts,
  kTwins,
  kChannelRange,
  kMaxSectionId = kChannelRange
};
const char* section_name(std::uint32_t id) {
  static const char* names[] = {"?",      "META",  "SKELETON", "CAMERA",      "CHANNELS", "POSITIONS",
                                "IMAGES", "STATS", "COARSE",   "ADJ_OFFSETS", "ADJ",      "PARTS",
                                "TWINS",  "CHANNEL_RANGE"};
  return id <= kMaxSectionId ? names[id] : "?";
}
// The sections of each version, in file order. Version 1 ended at ADJ; version 2 added PARTS
// and TWINS; version 3 stores no POSITIONS, STATS or COARSE (computed at load), its CHANNELS
// are int16 over a CHANNEL_RANGE, and its ADJ holds each edge once.
std::span<const std::uint32_t> version_sections(std::uint32_t version) {
  static constexpr std::uint32_t v1[] = {kMeta,  kSkeleton, kCamera,     kChannels, kPositions,
                                         kImages, kStats,   kCoarse,     kAdjOffsets, kAdj};
  static constexpr std::uint32_t v2[] = {kMeta,  kSkeleton, kCamera,     kChannels, kPositions, kImages,
                                         kStats, kCoarse,   kAdjOffsets, kAdj,      kParts,     kTwins};
  static constexpr std::uint32_t v3[] = {kMeta,   kSkeleton,   kCamera, kChannels, kChannelRange,
                                         kImages, kAdjOffsets, kAdj,    kParts,    kTwins};
  switch (version) {
    case 1: return v1;
    case 2: return v2;
    case 3: return v3;
    default: return {};
  }
}
constexpr int kChannelLevels = 32767;  // quantised channels run from -32767 to 32767

static_assert(std::endian::native == std::endian::little,
              "graph files are little-endian and used in place; big-endian hosts are unsupported");

std::uint32_t crc32(const std::uint8_t* p, std::size_t n) {
  static const auto table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) c = table[(c ^ p[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

class Writer {
 public:
  std::vector<std::uint8_t> out;
  template <class T>
  void put(T v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    out.insert(out.end(), p, p + sizeof(T));
  }
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    out.insert(out.end(), b, b + n);
  }
  void align() { out.resize((out.size() + kAlign - 1) / kAlign * kAlign, 0); }
};

class Reader {
 public:
  Reader(const std::uint8_t* p, std::size_t n) : p_(p), n_(n) {}
  template <class T>
  bool get(T& v) {
    if (n_ - pos_ < sizeof(T)) return false;
    std::memcpy(&v, p_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  bool bytes(std::string& s, std::size_t len) {
    if (n_ - pos_ < len) return false;
    s.assign(reinterpret_cast<const char*>(p_ + pos_), len);
    pos_ += len;
    return true;
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_, pos_ = 0;
};

Error fail(const std::string& name, const std::string& what) {
  return Error{name + ": " + what};
}

}  // namespace

Result<Graph> make_graph(const GraphContents& c, std::uint32_t version) {
  if (version != 2 && version != 3) return Error{"cannot write graph version " + std::to_string(version)};
  const std::size_t n = c.adjacency.size();
  const std::size_t ch = static_cast<std::size_t>(c.skeleton.channel_count);
  const std::size_t j = c.skeleton.joints.size();
  const std::size_t px = static_cast<std::size_t>(c.canonical.pixels());
  if (n == 0) return Error{"graph has no nodes"};
  if (c.canonical.width % kCoarseBlock || c.canonical.height % kCoarseBlock ||
      c.canonical.width <= 0 || c.canonical.height <= 0)
    return Error{"canonical size must be a positive multiple of 4 in both directions"};
  if (c.channels.size() != n * ch || c.images.size() != n * px ||
      (!c.parts.empty() && c.parts.size() != n * static_cast<std::size_t>(colour_sample_count(c.canonical))) || (!c.twins.empty() && c.twins.size() != 2 * n))
    return Error{"graph contents have inconsistent sizes"};
  for (std::uint8_t l : c.parts)
    if (l >= kPartLabelCount) return Error{"part label " + std::to_string(l) + " out of range"};
  for (std::uint32_t t : c.twins)
    if (t >= n) return Error{"twin node " + std::to_string(t) + " out of range"};
  if (c.meta.tpose_node >= n) return Error{"T-pose node out of range"};
  for (float v : c.channels)
    if (!std::isfinite(v)) return Error{"a channel value is not finite"};
  // Undirected edges, each once (lower end first), sorted.
  std::vector<std::vector<std::uint32_t>> half(n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t v : c.adjacency[i]) {
      if (v >= n || v == i) return Error{"adjacency of node " + std::to_string(i) + " is invalid"};
      half[std::min<std::size_t>(i, v)].push_back(static_cast<std::uint32_t>(std::max<std::size_t>(i, v)));
    }
  for (auto& l : half) {
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
  }

  const std::size_t stride = (px + 31) / 32 * 32;
  const std::size_t coarse_n = px / (kCoarseBlock * kCoarseBlock);

  std::array<Writer, kMaxSectionId + 1> sec;
  {
    Writer& w = sec[kMeta];
    w.put(c.meta.scale), w.put(c.meta.fps), w.put(c.meta.node_threshold), w.put(c.meta.edge_threshold);
    w.put(c.meta.tpose_node), w.put(c.meta.source_frames), w.put(c.meta.source_clips);
    w.put(static_cast<std::uint32_t>(n)), w.put(static_cast<std::uint32_t>(ch));
    w.put(static_cast<std::uint32_t>(j));
    w.put(static_cast<std::uint32_t>(c.canonical.width));
    w.put(static_cast<std::uint32_t>(c.canonical.height));
    w.put(static_cast<std::uint32_t>(stride)), w.put(static_cast<std::uint32_t>(coarse_n));
  }
  {
    Writer& w = sec[kSkeleton];
    w.put(static_cast<std::uint32_t>(j));
    for (const Joint& jt : c.skeleton.joints) {
      w.put(static_cast<std::uint32_t>(jt.name.size()));
      w.bytes(jt.name.data(), jt.name.size());
      w.put(static_cast<std::int32_t>(jt.parent));
      w.put(jt.offset.x), w.put(jt.offset.y), w.put(jt.offset.z);
      w.put(static_cast<std::uint32_t>(jt.channels.size()));
      for (Channel k : jt.channels) w.put(static_cast<std::uint8_t>(k));
      w.put(static_cast<std::uint8_t>(jt.has_end_site));
      w.put(jt.end_site.x), w.put(jt.end_site.y), w.put(jt.end_site.z);
    }
  }
  {
    Writer& w = sec[kCamera];
    w.put(static_cast<std::int32_t>(c.camera.width)), w.put(static_cast<std::int32_t>(c.camera.height));
    w.put(c.camera.fov_y_deg);
    for (const Vec3& v : {c.camera.position, c.camera.look_at, c.camera.up})
      w.put(v.x), w.put(v.y), w.put(v.z);
  }
  if (version == 3) {
    // Each channel over its own range: value = offset + step * q, |q| <= 32767, so a value is
    // kept to within half a step (rotations in degrees: about 0.003 degrees). The step is a
    // float and the offset a whole number of steps, so zero (a T-pose's rotations) stays exact.
    std::vector<std::int16_t> q(n * ch);
    for (std::size_t k = 0; k < ch; ++k) {
      float lo = c.channels[k], hi = lo;
      for (std::size_t i = 0; i < n; ++i) lo = std::min(lo, c.channels[i * ch + k]), hi = std::max(hi, c.channels[i * ch + k]);
      const double mid = (static_cast<double>(lo) + hi) / 2;
      // A hair over the range / 65533, so that rounding the step and the offset keeps |q| <= 32767.
      double step = static_cast<float>((static_cast<double>(hi) - lo) / (2 * kChannelLevels - 1) * (1 + 1e-6));
      if (!std::isfinite(step)) return Error{"channel " + std::to_string(k) + " has too wide a range"};
      if (hi > lo && step == 0) step = std::numeric_limits<float>::min();
      const double offset = step > 0 ? step * std::nearbyint(mid / step) : mid;
      sec[kChannelRange].put(offset), sec[kChannelRange].put(step);
      for (std::size_t i = 0; i < n; ++i) {
        const double v = step > 0 ? (static_cast<double>(c.channels[i * ch + k]) - offset) / step : 0;
        q[i * ch + k] = static_cast<std::int16_t>(std::clamp<long>(std::lround(v), -kChannelLevels, kChannelLevels));
      }
    }
    sec[kChannels].bytes(q.data(), q.size() * sizeof(std::int16_t));
  } else {
    sec[kChannels].bytes(c.channels.data(), c.channels.size() * sizeof(float));
    std::vector<Vec3> scratch(j);
    std::vector<double> frame(ch);
    std::vector<float> pos(3 * j);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t k = 0; k < ch; ++k) frame[k] = c.channels[i * ch + k];
      posture_vector(c.skeleton, frame, c.meta.scale, scratch, pos);
      sec[kPositions].bytes(pos.data(), pos.size() * sizeof(float));
    }
  }
  std::vector<std::uint16_t> coarse(coarse_n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* img = c.images.data() + i * px;
    sec[kImages].bytes(img, px);
    sec[kImages].out.resize((i + 1) * stride, 0);
    if (version == 2) {
      const NodeStats s = image_stats(img, c.canonical, coarse.data());
      sec[kStats].put(s);
      sec[kCoarse].bytes(coarse.data(), coarse_n * sizeof(std::uint16_t));
    }
  }
  // Version 3: each edge once, at its lower end; version 2: at both ends.
  std::vector<std::vector<std::uint32_t>> full;
  if (version == 2) {
    full.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t v : half[i]) full[i].push_back(v), full[v].push_back(static_cast<std::uint32_t>(i));
    for (auto& l : full) std::sort(l.begin(), l.end());
  }
  const auto& lists = version == 3 ? half : full;
  std::uint32_t off = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sec[kAdjOffsets].put(off);
    for (std::uint32_t v : lists[i]) sec[kAdj].put(v);
    off += static_cast<std::uint32_t>(lists[i].size());
  }
  sec[kAdjOffsets].put(off);
  {
    const std::size_t ns = static_cast<std::size_t>(colour_sample_count(c.canonical));
    std::vector<std::uint8_t> packed((ns + 1) / 2);
    for (std::size_t i = 0; i < n; ++i) {
      std::fill(packed.begin(), packed.end(), std::uint8_t{0});
      if (!c.parts.empty())
        for (std::size_t k = 0; k < ns; ++k)
          packed[k / 2] |= static_cast<std::uint8_t>(c.parts[i * ns + k] << (k & 1 ? 4 : 0));
      sec[kParts].bytes(packed.data(), packed.size());
      for (std::size_t k = 0; k < 2; ++k)
        sec[kTwins].put(c.twins.empty() ? static_cast<std::uint32_t>(i) : c.twins[2 * i + k]);
    }
  }

  const auto ids = version_sections(version);
  Writer file;
  file.out.resize(kHeaderSize, 0);
  const std::size_t table_at = file.out.size();
  file.out.resize(table_at + ids.size() * 24, 0);
  file.align();
  std::array<std::uint64_t, kMaxSectionId + 1> offsets{};
  for (std::uint32_t id : ids) {
    offsets[id] = file.out.size();
    file.bytes(sec[id].out.data(), sec[id].out.size());
    file.align();
  }
  Writer table;
  for (std::uint32_t id : ids) {
    table.put(id), table.put(std::uint32_t{0}), table.put(offsets[id]);
    table.put(static_cast<std::uint64_t>(sec[id].out.size()));
  }
  std::memcpy(file.out.data() + table_at, table.out.data(), table.out.size());
  Writer hdr;
  hdr.bytes(kMagic, 8);
  hdr.put(version), hdr.put(kByteOrderMark);
  hdr.put(static_cast<std::uint64_t>(file.out.size()));
  hdr.put(static_cast<std::uint32_t>(ids.size())), hdr.put(std::uint32_t{0});
  const std::uint64_t crc = crc32(file.out.data() + kHeaderSize, file.out.size() - kHeaderSize);
  hdr.put(crc);
  std::memcpy(file.out.data(), hdr.out.data(), hdr.out.size());
  return Graph::from_bytes(std::move(file.out), "<built graph>");
}

void seal_graph_bytes(std::span<std::uint8_t> bytes) {
  if (bytes.size() < kHeaderSize) return;
  const std::uint64_t size = bytes.size();
  const std::uint64_t crc = crc32(bytes.data() + kHeaderSize, bytes.size() - kHeaderSize);
  std::memcpy(bytes.data() + 16, &size, sizeof size);
  std::memcpy(bytes.data() + 32, &crc, sizeof crc);
}

Result<Graph> Graph::from_bytes(std::vector<std::uint8_t> bytes, const std::string& name) {
  Graph g;
  g.size_ = bytes.size();
  g.buf_.words.resize((bytes.size() + 7) / 8);
  if (!bytes.empty()) std::memcpy(g.buf_.data(), bytes.data(), bytes.size());
  if (Status s = g.parse(name); !s) return Error{s.error()};
  return g;
}

Result<Graph> Graph::load(const std::string& path) {
  Graph g;
  Status st = read_regular_file_into(path, kMaxGraphBytes, "graph file", [&g](std::size_t n) {
    g.size_ = n;
    g.buf_.words.resize((n + 7) / 8);
    return static_cast<void*>(g.buf_.data());
  });
  if (!st) return Error{st.error()};
  if (Status s = g.parse(path); !s) return Error{s.error()};
  return g;
}

Status Graph::parse(const std::string& name) {
  const std::uint8_t* p = buf_.data();
  if (size_ < kHeaderSize)
    return fail(name, "not a posegraph graph file (only " + std::to_string(size_) + " bytes)");
  if (std::memcmp(p, kMagic, 7) != 0) return fail(name, "not a posegraph graph file (bad magic)");
  Reader h(p + 8, kHeaderSize - 8);
  std::uint32_t version = 0, bom = 0, nsec = 0, reserved = 0;
  std::uint64_t fsize = 0, crc = 0;
  h.get(version), h.get(bom), h.get(fsize), h.get(nsec), h.get(reserved), h.get(crc);
  if (p[7] != kMagic[7] || version_sections(version).empty())
    return fail(name, "graph file version " + std::to_string(version) + ", this program reads versions 1 to " +
                          std::to_string(kGraphVersion) + "; rebuild the graph with `posegraph build`");
  if (bom != kByteOrderMark) return fail(name, "byte-order mark is wrong (file is not little-endian?)");
  if (fsize != size_)
    return fail(name, "truncated or extended: header says " + std::to_string(fsize) + " bytes, file has " +
                          std::to_string(size_));
  if (crc32(p + kHeaderSize, size_ - kHeaderSize) != crc) return fail(name, "checksum mismatch (corrupt file)");
  const auto want = version_sections(version);
  if (nsec != want.size())
    return fail(name, "unexpected section count " + std::to_string(nsec) + " for version " + std::to_string(version));

  struct Sec {
    std::uint64_t off = 0, size = 0;
    bool seen = false;
  };
  std::array<Sec, kMaxSectionId + 1> secs{};
  Reader t(p + kHeaderSize, size_ - kHeaderSize);
  for (std::uint32_t i = 0; i < nsec; ++i) {
    std::uint32_t id = 0, res = 0;
    Sec s;
    if (!t.get(id) || !t.get(res) || !t.get(s.off) || !t.get(s.size)) return fail(name, "section table truncated");
    if (std::find(want.begin(), want.end(), id) == want.end())
      return fail(name, "unknown section id " + std::to_string(id) + " for version " + std::to_string(version));
    if (secs[id].seen) return fail(name, std::string("section ") + section_name(id) + " listed twice");
    if (s.off % kAlign || s.off > size_ || s.size > size_ - s.off)
      return fail(name, std::string("section ") + section_name(id) + " lies outside the file");
    s.seen = true;
    secs[id] = s;
  }
  // Sections lie inside the mapped file (checked above), so their sizes fit size_t on 32 bits.
  auto sec = [&](std::uint32_t id) {
    return Reader(p + secs[id].off, static_cast<std::size_t>(secs[id].size));
  };

  std::uint32_t n = 0, ch = 0, nj = 0, cw = 0, chh = 0, stride = 0, coarse_n = 0;
  {
    Reader r = sec(kMeta);
    bool ok = r.get(meta_.scale) && r.get(meta_.fps) && r.get(meta_.node_threshold) &&
              r.get(meta_.edge_threshold) && r.get(meta_.tpose_node) && r.get(meta_.source_frames) &&
              r.get(meta_.source_clips) && r.get(n) && r.get(ch) && r.get(nj) && r.get(cw) && r.get(chh) &&
              r.get(stride) && r.get(coarse_n);
    if (!ok) return fail(name, "META section truncated");
  }
  if (n == 0 || n > (1u << 24)) return fail(name, "node count " + std::to_string(n) + " out of range");
  if (nj == 0 || nj > 4096 || ch > 6 * nj) return fail(name, "skeleton size out of range");
  // Every size product in 64 bits: 32-bit products of file fields can wrap (0x40000010 x 4).
  const std::uint64_t pixels = std::uint64_t{cw} * chh;
  if (cw == 0 || chh == 0 || cw % kCoarseBlock || chh % kCoarseBlock || pixels > (1u << 20))
    return fail(name, "canonical size " + std::to_string(cw) + "x" + std::to_string(chh) + " invalid");
  if (stride < pixels || stride > pixels + kAlign || coarse_n != pixels / (kCoarseBlock * kCoarseBlock))
    return fail(name, "image stride or coarse size inconsistent");
  if (meta_.tpose_node >= n) return fail(name, "T-pose node out of range");
  canon_ = {static_cast<int>(cw), static_cast<int>(chh)};
  n_ = static_cast<int>(n), stride_ = static_cast<int>(stride), coarse_n_ = static_cast<int>(coarse_n);

  {
    Reader r = sec(kSkeleton);
    std::uint32_t count = 0;
    if (!r.get(count) || count != nj) return fail(name, "SKELETON joint count disagrees with META");
    skel_ = Skeleton{};
    int first = 0;
    for (std::uint32_t i = 0; i < count; ++i) {
      Joint jt;
      std::uint32_t len = 0, nch = 0;
      std::int32_t parent = 0;
      if (!r.get(len) || len > 1024 || !r.bytes(jt.name, len) || !r.get(parent) || !r.get(jt.offset.x) ||
          !r.get(jt.offset.y) || !r.get(jt.offset.z) || !r.get(nch) || nch > 6)
        return fail(name, "SKELETON section truncated or invalid at joint " + std::to_string(i));
      if (parent >= static_cast<std::int32_t>(i) || parent < -1 || (i == 0) != (parent == -1))
        return fail(name, "SKELETON joint " + std::to_string(i) + " has an invalid parent");
      jt.parent = parent;
      for (std::uint32_t k = 0; k < nch; ++k) {
        std::uint8_t c = 0;
        if (!r.get(c) || c > static_cast<std::uint8_t>(Channel::Zrotation))
          return fail(name, "SKELETON joint " + std::to_string(i) + " has an invalid channel");
        jt.channels.push_back(static_cast<Channel>(c));
      }
      std::uint8_t has_end = 0;
      if (!r.get(has_end) || !r.get(jt.end_site.x) || !r.get(jt.end_site.y) || !r.get(jt.end_site.z))
        return fail(name, "SKELETON section truncated");
      jt.has_end_site = has_end != 0;
      jt.first_channel = first;
      first += static_cast<int>(nch);
      skel_.joints.push_back(std::move(jt));
    }
    skel_.channel_count = first;
    if (static_cast<std::uint32_t>(first) != ch) return fail(name, "SKELETON channel count disagrees with META");
  }
  {
    Reader r = sec(kCamera);
    std::int32_t w = 0, hh = 0;
    bool ok = r.get(w) && r.get(hh) && r.get(cam_.fov_y_deg);
    for (Vec3* v : {&cam_.position, &cam_.look_at, &cam_.up}) ok = ok && r.get(v->x) && r.get(v->y) && r.get(v->z);
    if (!ok || w < 16 || hh < 16 || w > 8192 || hh > 8192 || !(cam_.fov_y_deg > 0 && cam_.fov_y_deg < 180))
      return fail(name, "CAMERA section invalid");
    cam_.width = w, cam_.height = hh;
  }
  auto need = [&](std::uint32_t id, std::uint64_t bytes) -> Status {
    if (secs[id].size != bytes)
      return fail(name, std::string("section ") + section_name(id) + " has " + std::to_string(secs[id].size) +
                            " bytes, expected " + std::to_string(bytes));
    return {};
  };
  const std::uint64_t N = n;
  const bool v3 = version >= 3;
  derived_ = Derived{};
  if (Status s = need(kChannels, N * ch * (v3 ? 2 : 4)); !s) return s;
  if (v3) {
    if (Status s = need(kChannelRange, std::uint64_t{ch} * 16); !s) return s;
  } else {
    if (Status s = need(kPositions, N * nj * 12); !s) return s;
  }
  if (Status s = need(kImages, N * stride); !s) return s;
  if (!v3) {
    if (Status s = need(kStats, N * sizeof(NodeStats)); !s) return s;
    if (Status s = need(kCoarse, N * coarse_n * 2); !s) return s;
  }
  if (Status s = need(kAdjOffsets, (N + 1) * 4); !s) return s;
  images_ = p + secs[kImages].off;
  const auto* off = reinterpret_cast<const std::uint32_t*>(p + secs[kAdjOffsets].off);
  if (off[0] != 0) return fail(name, "adjacency offsets do not start at 0");
  for (std::uint32_t i = 0; i < n; ++i)
    if (off[i + 1] < off[i]) return fail(name, "adjacency offsets decrease at node " + std::to_string(i));
  if (Status s = need(kAdj, std::uint64_t{off[n]} * 4); !s) return s;
  const auto* adj = reinterpret_cast<const std::uint32_t*>(p + secs[kAdj].off);
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::uint32_t k = off[i]; k < off[i + 1]; ++k) {
      if (adj[k] >= n || adj[k] == i)
        return fail(name, "edge list of node " + std::to_string(i) + " names an invalid node");
      // Version 3 lists each edge once, at its lower end, in ascending order; versions 1 and 2 at
      // both ends, also ascending (the tracker's step test is a binary search).
      if (v3 && (adj[k] < i || (k > off[i] && adj[k] <= adj[k - 1])))
        return fail(name, "ADJ: edge list of node " + std::to_string(i) + " is not ascending above the node");
      if (!v3 && k > off[i] && adj[k] <= adj[k - 1])
        return fail(name, "ADJ: edge list of node " + std::to_string(i) + " is not in ascending order");
    }
  if (v3) {
    if (Status s = derive(name, p + secs[kChannels].off, p + secs[kChannelRange].off, off, adj); !s) return s;
  } else {
    channels_ = reinterpret_cast<const float*>(p + secs[kChannels].off);
    positions_ = reinterpret_cast<const float*>(p + secs[kPositions].off);
    stats_ = reinterpret_cast<const NodeStats*>(p + secs[kStats].off);
    coarse_ = reinterpret_cast<const std::uint16_t*>(p + secs[kCoarse].off);
    adj_off_ = {off, static_cast<std::size_t>(N + 1)};
    adj_ = {adj, off[n]};
  }
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::uint32_t c = 0; c < ch; ++c)
      if (!std::isfinite(channels_[std::size_t{i} * ch + c]))
        return fail(name, "node " + std::to_string(i) + " has a non-finite channel value");
  parts_ = nullptr, twins_ = nullptr;
  if (version == 1) return {};
  const std::uint64_t pstride = static_cast<std::uint64_t>(parts_stride());
  if (Status s = need(kParts, N * pstride); !s) return s;
  if (Status s = need(kTwins, N * 8); !s) return s;
  const std::uint8_t* parts = p + secs[kParts].off;
  for (std::uint64_t k = 0; k < N * pstride; ++k)
    if ((parts[k] & 15) >= kPartLabelCount || (parts[k] >> 4) >= kPartLabelCount)
      return fail(name, "PARTS: node " + std::to_string(k / pstride) + " has an invalid part label");
  const auto* twins = reinterpret_cast<const std::uint32_t*>(p + secs[kTwins].off);
  for (std::uint64_t k = 0; k < 2 * N; ++k)
    if (twins[k] >= n) return fail(name, "TWINS: node " + std::to_string(k / 2) + " names an invalid twin");
  parts_ = parts, twins_ = twins;
  return {};
}

// Version 3: the channels from their quantised values, the joint positions by forward
// kinematics, the image statistics and coarse sums, and both ends of every edge. Everything
// named in the file has been bounds-checked by parse().
Status Graph::derive(const std::string& name, const std::uint8_t* channels, const std::uint8_t* ranges,
                     const std::uint32_t* half_off, const std::uint32_t* half_adj) {
  const std::size_t n = static_cast<std::size_t>(n_), ch = static_cast<std::size_t>(skel_.channel_count);
  const std::size_t nj = skel_.joints.size();
  if (!(std::isfinite(meta_.scale) && meta_.scale > 0)) return fail(name, "META scale is not a positive number");
  if (half_off[n] > (1u << 31) - 1) return fail(name, "ADJ: too many edges");
  std::vector<double> offset(ch), step(ch);
  for (std::size_t k = 0; k < ch; ++k) {
    std::memcpy(&offset[k], ranges + 16 * k, 8), std::memcpy(&step[k], ranges + 16 * k + 8, 8);
    if (!std::isfinite(offset[k]) || !std::isfinite(step[k]) || step[k] < 0 ||
        !(std::fabs(offset[k]) + step[k] * kChannelLevels < 1e30))
      return fail(name, "CHANNEL_RANGE of channel " + std::to_string(k) + " is invalid");
  }
  Derived& d = derived_;
  d.channels.resize(n * ch);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < ch; ++k) {
      std::int16_t q = 0;
      std::memcpy(&q, channels + 2 * (i * ch + k), 2);
      if (q < -kChannelLevels) return fail(name, "CHANNELS: node " + std::to_string(i) + " has an invalid value");
      d.channels[i * ch + k] = static_cast<float>(offset[k] + step[k] * q);
    }
  d.positions.resize(n * nj * 3);
  std::vector<Vec3> scratch(nj);
  std::vector<double> frame(ch);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < ch; ++k) frame[k] = d.channels[i * ch + k];
    const std::span<float> out{d.positions.data() + i * nj * 3, nj * 3};
    posture_vector(skel_, frame, meta_.scale, scratch, out);
    for (float v : out)
      if (!std::isfinite(v)) return fail(name, "node " + std::to_string(i) + ": joint positions are not finite");
  }
  d.stats.resize(n);
  d.coarse.resize(n * static_cast<std::size_t>(coarse_n_));
  for (std::size_t i = 0; i < n; ++i)
    d.stats[i] = image_stats(image(static_cast<int>(i)), canon_, d.coarse.data() + i * static_cast<std::size_t>(coarse_n_));
  // Both ends of every edge: node v lists its lower neighbours (in ascending order, as the
  // nodes below it are visited in order), then its own list, all above it: sorted.
  d.adj_off.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = half_off[i]; k < half_off[i + 1]; ++k) ++d.adj_off[i + 1], ++d.adj_off[half_adj[k] + 1];
  for (std::size_t i = 0; i < n; ++i) d.adj_off[i + 1] += d.adj_off[i];
  d.adj.resize(d.adj_off[n]);
  std::vector<std::uint32_t> fill(d.adj_off.begin(), d.adj_off.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t k = half_off[i]; k < half_off[i + 1]; ++k) {
      const std::uint32_t v = half_adj[k];
      d.adj[fill[v]++] = static_cast<std::uint32_t>(i);
    }
  }
  // The lower neighbours went in first (above); now each node's own list after them.
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = half_off[i]; k < half_off[i + 1]; ++k) d.adj[fill[i]++] = half_adj[k];
  channels_ = d.channels.data();
  positions_ = d.positions.data();
  stats_ = d.stats.data();
  coarse_ = d.coarse.data();
  adj_off_ = d.adj_off;
  adj_ = d.adj;
  return {};
}

Status Graph::save(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Error{tmp + ": cannot create: " + std::strerror(errno)};
  std::size_t done = 0;
  while (done < size_) {
    const ssize_t w = ::write(fd, buf_.data() + done, size_ - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const std::string err = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      return Error{tmp + ": write failed: " + err};
    }
    done += static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    return Error{tmp + ": cannot flush: " + err};
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    return Error{path + ": cannot rename into place: " + err};
  }
  return {};
}

std::size_t Graph::bytes_per_node() const { return n_ ? size_ / static_cast<std::size_t>(n_) : 0; }

}  // namespace posegraph
