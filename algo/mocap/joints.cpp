#include "algo/mocap/joints.h"

#include <array>
#include <cmath>
#include <cstring>
#include <cctype>
#include <string>

namespace posegraph {
namespace {

using Role = JointRole;
constexpr JointSide kNone = JointSide::None, kLeft = JointSide::Left, kRight = JointSide::Right;

bool starts_with(std::string_view s, std::string_view p) {
  return s.substr(0, p.size()) == p;
}
bool ends_with(std::string_view s, std::string_view p) {
  return s.size() >= p.size() && s.substr(s.size() - p.size()) == p;
}

Role sided_role(std::string_view w) {
  struct Entry {
    std::string_view word;
    Role role;
  };
  static constexpr Entry kExact[] = {
      {"hipjoint", Role::HipJoint}, {"upleg", Role::UpLeg},      {"thigh", Role::UpLeg},
      {"hip", Role::UpLeg},         {"upperleg", Role::UpLeg},   {"femur", Role::UpLeg},
      {"legupper", Role::UpLeg},    {"leg", Role::Leg},          {"shin", Role::Leg},
      {"knee", Role::Leg},          {"lowerleg", Role::Leg},     {"calf", Role::Leg},
      {"leglower", Role::Leg},      {"foot", Role::Foot},        {"ankle", Role::Foot},
      {"toebase", Role::Toe},       {"toe", Role::Toe},          {"toes", Role::Toe},
      {"ball", Role::Toe},          {"shoulder", Role::Collar},  {"collar", Role::Collar},
      {"clavicle", Role::Collar},   {"clav", Role::Collar},      {"arm", Role::UpperArm},
      {"upperarm", Role::UpperArm}, {"humerus", Role::UpperArm}, {"armupper", Role::UpperArm},
      {"forearm", Role::ForeArm},   {"elbow", Role::ForeArm},    {"lowerarm", Role::ForeArm},
      {"armlower", Role::ForeArm},  {"hand", Role::Hand},        {"wrist", Role::Hand},
  };
  for (const Entry& e : kExact)
    if (w == e.word) return e.role;
  if (starts_with(w, "thumb") || starts_with(w, "handthumb")) return Role::Thumb;
  static constexpr std::string_view kFingers[] = {"finger",   "index",    "middle",    "ring",
                                                  "pinky",    "little",   "handindex", "handmiddle",
                                                  "handring", "handpinky"};
  for (std::string_view f : kFingers)
    if (starts_with(w, f)) return Role::Finger;
  return Role::Unknown;
}

Role central_role(std::string_view w) {
  static constexpr std::string_view kHips[] = {"hips", "hip", "pelvis", "hipcenter", "spinebase"};
  static constexpr std::string_view kSpine[] = {"lowerback", "spine",  "chest",   "upperchest",
                                                "abdomen",   "torso",  "back",    "upperback",
                                                "waist",     "thorax", "spinemid"};
  for (std::string_view h : kHips)
    if (w == h) return Role::Hips;
  for (std::string_view s : kSpine)
    if (w == s) return Role::Spine;
  if (w == "neck") return Role::Neck;
  if (w == "head") return Role::Head;
  return Role::Unknown;
}

}  // namespace

// Case, separators, namespaces ("mixamorig:"), "Bip01" prefixes and trailing digits ("Spine1",
// "Neck1", "LeftHandIndex1") are ignored.
JointLabel classify_joint(std::string_view name) {
  if (const auto p = name.find_last_of(":|"); p != std::string_view::npos)
    name = name.substr(p + 1);
  // Tokens: lowercase alphanumeric runs.
  std::array<std::string, 8> tok;
  std::size_t nt = 0;
  std::string cur;
  for (std::size_t i = 0; i <= name.size(); ++i) {
    const char c = i < name.size() ? name[i] : ' ';
    if (std::isalnum(static_cast<unsigned char>(c))) {
      cur += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else if (!cur.empty()) {
      if (nt < tok.size() && !starts_with(cur, "bip0") && cur != "def" && cur != "mixamorig")
        tok[nt++] = cur;
      cur.clear();
    }
  }
  if (nt == 0) return {};
  JointLabel out;
  std::string rest;
  if (nt > 1 && (tok[0] == "l" || tok[0] == "r")) {
    out.side = tok[0] == "l" ? kLeft : kRight;
    for (std::size_t i = 1; i < nt; ++i) rest += tok[i];
  } else if (nt > 1 && (tok[nt - 1] == "l" || tok[nt - 1] == "r")) {
    out.side = tok[nt - 1] == "l" ? kLeft : kRight;
    for (std::size_t i = 0; i + 1 < nt; ++i) rest += tok[i];
  } else {
    for (std::size_t i = 0; i < nt; ++i) rest += tok[i];
    if (starts_with(rest, "left")) {
      out.side = kLeft, rest.erase(0, 4);
    } else if (starts_with(rest, "right")) {
      out.side = kRight, rest.erase(0, 5);
    } else if (ends_with(rest, "left")) {
      out.side = kLeft, rest.erase(rest.size() - 4);
    } else if (ends_with(rest, "right")) {
      out.side = kRight, rest.erase(rest.size() - 5);
    }
  }
  if (ends_with(rest, "end") || ends_with(rest, "nub") || ends_with(rest, "top") ||
      ends_with(rest, "tip") || ends_with(rest, "site")) {
    out.role = Role::EndMarker;
    return out;
  }
  while (!rest.empty() && std::isdigit(static_cast<unsigned char>(rest.back()))) rest.pop_back();
  if (out.side == kNone && rest.size() > 1 && (rest[0] == 'l' || rest[0] == 'r')) {
    // "LHipJoint", "RThumb", "lknee".
    const Role r = sided_role(std::string_view(rest).substr(1));
    if (r != Role::Unknown) return {r, rest[0] == 'l' ? kLeft : kRight};
  }
  if (out.side != kNone) {
    out.role = sided_role(rest);
  } else {
    out.role = central_role(rest);
  }
  return out;
}

namespace {

bool is_twist(std::string_view name) {
  std::string s;
  for (char c : name) s += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s.find("roll") != std::string::npos || s.find("twist") != std::string::npos;
}

}  // namespace

std::vector<JointLabel> label_joints(const Skeleton& skel) {
  const int n = static_cast<int>(skel.joints.size());
  std::vector<JointLabel> lab(n);
  std::vector<std::vector<int>> children(n);
  for (int j = 0; j < n; ++j) {
    const Joint& jt = skel.joints[j];
    lab[j] = classify_joint(jt.name);
    const int p = jt.parent;
    if (p >= 0 && p < j) children[p].push_back(j);
  }
  // Roll/twist helpers inherit their parent's segment.
  for (int j = 0; j < n; ++j) {
    const int p = skel.joints[j].parent;
    if (lab[j].role == Role::Unknown && p >= 0 && p < j && is_twist(skel.joints[j].name))
      lab[j] = lab[p];
  }
  auto has_child_role = [&](int j, Role r) {
    for (int c : children[j])
      if (lab[c].role == r) return true;
    return false;
  };
  // Structural disambiguation: a "shoulder" whose child is the elbow is the arm joint itself
  // (Kinect, "l_shoulder"); a "hip" whose child is another thigh joint is a hip offset bone.
  for (int j = 0; j < n; ++j) {
    if (lab[j].role == Role::Collar && !has_child_role(j, Role::UpperArm) &&
        has_child_role(j, Role::ForeArm))
      lab[j].role = Role::UpperArm;
    if (lab[j].role == Role::UpLeg && has_child_role(j, Role::UpLeg)) lab[j].role = Role::HipJoint;
  }
  bool hips = false;
  for (int j = 0; j < n && !hips; ++j) hips = lab[j].role == Role::Hips;
  if (!hips && n > 0 && lab[0].role == Role::Unknown) lab[0].role = Role::Hips;
  return lab;
}

int first_joint(std::span<const JointLabel> labels, JointRole role, JointSide side) {
  for (std::size_t j = 0; j < labels.size(); ++j)
    if (labels[j].role == role && labels[j].side == side) return static_cast<int>(j);
  return -1;
}

std::vector<int> major_joints(const Skeleton& skel) {
  const std::vector<JointLabel> lab = label_joints(skel);
  const int neck = first_joint(lab, Role::Neck, kNone);
  // The spine joint: the nearest spine joint above the neck (CMU "Spine1"), else the last one.
  int spine = -1;
  for (int j = neck >= 0 ? skel.joints[static_cast<std::size_t>(neck)].parent : -1; j >= 0 && spine < 0;
       j = skel.joints[static_cast<std::size_t>(j)].parent)
    if (lab[static_cast<std::size_t>(j)].role == Role::Spine) spine = j;
  for (std::size_t j = 0; j < lab.size() && neck < 0; ++j)
    if (lab[j].role == Role::Spine) spine = static_cast<int>(j);
  return {first_joint(lab, Role::UpLeg, kLeft),    first_joint(lab, Role::UpLeg, kRight),
          first_joint(lab, Role::Leg, kLeft),      first_joint(lab, Role::Leg, kRight),
          first_joint(lab, Role::Foot, kLeft),     first_joint(lab, Role::Foot, kRight),
          spine,                                   neck,
          first_joint(lab, Role::Head, kNone),     first_joint(lab, Role::UpperArm, kLeft),
          first_joint(lab, Role::UpperArm, kRight), first_joint(lab, Role::ForeArm, kLeft),
          first_joint(lab, Role::ForeArm, kRight), first_joint(lab, Role::Hand, kLeft),
          first_joint(lab, Role::Hand, kRight)};
}

std::vector<int> mirror_joints(const Skeleton& skel) {
  const std::size_t n = skel.joints.size();
  std::vector<int> out(n);
  auto find = [&](const std::string& name) {
    for (std::size_t j = 0; j < n; ++j)
      if (skel.joints[j].name == name) return static_cast<int>(j);
    return -1;
  };
  auto swapped = [](std::string s) {
    static const std::pair<const char*, const char*> words[] = {
        {"Left", "Right"}, {"left", "right"}, {"LEFT", "RIGHT"}, {"Right", "Left"}, {"right", "left"}, {"RIGHT", "LEFT"}};
    for (const auto& [a, b] : words)
      if (const auto at = s.find(a); at != std::string::npos) return s.replace(at, std::strlen(a), b);
    const auto upper = [](char c) { return c >= 'A' && c <= 'Z'; };
    if (s.size() > 1 && (s[0] == 'L' || s[0] == 'R') && upper(s[1])) return s[0] = s[0] == 'L' ? 'R' : 'L', s;
    if (s.size() > 2 && (s[0] == 'l' || s[0] == 'r') && s[1] == '_') return s[0] = s[0] == 'l' ? 'r' : 'l', s;
    if (s.size() > 2 && (s.back() == 'l' || s.back() == 'r') && s[s.size() - 2] == '_')
      return s.back() = s.back() == 'l' ? 'r' : 'l', s;
    return std::string{};
  };
  for (std::size_t j = 0; j < n; ++j) {
    const std::string other = swapped(skel.joints[j].name);
    const int k = other.empty() ? -1 : find(other);
    out[j] = k >= 0 ? k : static_cast<int>(j);
  }
  return out;
}

double posture_heading(const Vec3* major) {
  // hips L/R are major joints 0 and 1, shoulders L/R 9 and 10.
  const Vec3 lat = (major[0] - major[1]) + (major[9] - major[10]);
  return std::atan2(-lat.z, lat.x);
}

std::uint8_t posture_heading_256(const Skeleton& skel, std::span<const int> major, std::span<const float> posture) {
  if (major.size() < 11 || posture.size() < 3 * skel.joints.size()) return 0;
  for (int k : {0, 1, 9, 10})
    if (major[static_cast<std::size_t>(k)] < 0) return 0;
  std::array<Vec3, 11> m{};
  for (std::size_t k = 0; k < m.size(); ++k) {
    const int j = major[k];
    if (j >= 0) m[k] = {posture[3 * static_cast<std::size_t>(j)], posture[3 * static_cast<std::size_t>(j) + 1],
                        posture[3 * static_cast<std::size_t>(j) + 2]};
  }
  const double turns = posture_heading(m.data()) / (2 * kPi);
  return static_cast<std::uint8_t>(static_cast<int>(std::lround(turns * 256)) & 255);
}

}  // namespace posegraph
