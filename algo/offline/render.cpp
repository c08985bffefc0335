#include "algo/offline/render.h"

#include "algo/mocap/joints.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>

namespace posegraph {
namespace {

// Body part ids (Capsule::part). The renderer's `parts` image holds id + 1.
enum Part : std::uint8_t {
  kHead,
  kNeck,
  kTorso,
  kPelvis,
  kUpperArmL,
  kForeArmL,
  kHandL,
  kUpperArmR,
  kForeArmR,
  kHandR,
  kThighL,
  kShinL,
  kFootL,
  kThighR,
  kShinR,
  kFootR,
  kOther,
  kFace,  // drawn as a patch on the head capsule (BodyModel::face)
  kPartCount
};

using Role = JointRole;
using Side = JointSide;
using Label = JointLabel;
constexpr Side kLeft = Side::Left, kRight = Side::Right;

std::uint8_t side_part(Side s, Part left, Part right) {
  return s == kRight ? right : (s == kLeft ? left : kOther);
}

}  // namespace

PartLabel part_label_of(std::uint8_t part_value) {
  if (part_value == 0) return PartLabel::None;
  switch (part_value - 1) {
    case kHead: return PartLabel::Hair;
    case kFace:
    case kNeck: return PartLabel::Face;
    case kPelvis: return PartLabel::Pelvis;
    case kUpperArmL: return PartLabel::UpperArmL;
    case kUpperArmR: return PartLabel::UpperArmR;
    case kForeArmL:
    case kHandL: return PartLabel::ForeArmL;
    case kForeArmR:
    case kHandR: return PartLabel::ForeArmR;
    case kThighL: return PartLabel::ThighL;
    case kThighR: return PartLabel::ThighR;
    case kShinL: return PartLabel::ShinL;
    case kShinR: return PartLabel::ShinR;
    case kFootL:
    case kFootR: return PartLabel::Feet;
    default: return PartLabel::Torso;
  }
}

BodyModel::BodyModel(const Skeleton& skel, double girth) : joints_(static_cast<int>(skel.joints.size())) {
  const int n = joints_;
  const std::vector<Label> lab = label_joints(skel);
  std::vector<Vec3> rest(n);  // rest-pose positions, BVH units
  std::vector<std::vector<int>> children(n);
  for (int j = 0; j < n; ++j) {
    const int p = skel.joints[j].parent;
    rest[j] = (p >= 0 && p < j ? rest[p] : Vec3{}) + skel.joints[j].offset;
    if (p >= 0 && p < j) children[p].push_back(j);
  }
  int hips = -1;
  for (int j = 0; j < n && hips < 0; ++j)
    if (lab[j].role == Role::Hips) hips = j;
  auto first_of = [&](Role r, Side s) {
    for (int j = 0; j < n; ++j)
      if (lab[j].role == r && lab[j].side == s) return j;
    return -1;
  };
  const int arm_l = first_of(Role::UpperArm, kLeft), arm_r = first_of(Role::UpperArm, kRight);
  const int leg_l = first_of(Role::UpLeg, kLeft), leg_r = first_of(Role::UpLeg, kRight);

  // Torso radius from rest-pose height between the hips (h = 0) and the shoulder line (h = 1):
  // widest at the waist/chest, narrowing towards the armpits and the neck.
  Vec3 hip_pos = hips >= 0 ? rest[hips] : Vec3{};
  Vec3 top_pos = hip_pos;
  if (arm_l >= 0 && arm_r >= 0) {
    top_pos = (rest[arm_l] + rest[arm_r]) * 0.5;
  } else {
    for (int j = 0; j < n; ++j)
      if ((lab[j].role == Role::Spine || lab[j].role == Role::Neck) &&
          norm(rest[j] - hip_pos) > norm(top_pos - hip_pos))
        top_pos = rest[j];
  }
  const Vec3 up_axis = top_pos - hip_pos;
  const double up_len2 = dot(up_axis, up_axis);
  auto torso_r = [&](int j) {
    const double h = up_len2 > 0 ? dot(rest[j] - hip_pos, up_axis) / up_len2 : 0.0;
    if (h <= 0.5) return 0.14 + 0.02 * std::max(h, 0.0);
    return std::max(0.15 - 0.12 * (h - 0.5), 0.06);
  };

  const int J = n;
  auto add = [&](int from, int to, double r0, double r1, std::uint8_t part) {
    capsules_.push_back(Capsule{from, to, r0 * girth, r1 * girth, part});
    if (part == kHead && face_.head_from < 0) face_.head_from = from, face_.head_to = to, face_.radius = 0.5 * (r0 + r1) * girth;
  };
  auto bone_len = [&](int j) { return norm(skel.joints[j].offset); };
  constexpr double kZero = 1e-9;

  // Hands: one capsule from the wrist to the farthest finger point (thumb excluded).
  std::vector<bool> in_hand(n, false);
  for (int h = 0; h < n; ++h) {
    if (lab[h].role != Role::Hand) continue;
    int best = -1;
    double best_d = 0;
    auto consider = [&](int point, const Vec3& pos) {
      const double d = norm(pos - rest[h]);
      if (d > best_d + kZero) best = point, best_d = d;
    };
    if (skel.joints[h].has_end_site) consider(J + h, rest[h] + skel.joints[h].end_site);
    // Descendants follow their ancestors in file order.
    std::vector<bool> below(n, false), thumb(n, false);
    below[h] = true;
    for (int j = h + 1; j < n; ++j) {
      const int p = skel.joints[j].parent;
      if (p < 0 || !below[p]) continue;
      below[j] = in_hand[j] = true;
      thumb[j] = thumb[p] || lab[j].role == Role::Thumb;
      const Role r = lab[j].role;
      if (thumb[j] || (r != Role::Finger && r != Role::EndMarker)) continue;
      consider(j, rest[j]);
      if (skel.joints[j].has_end_site) consider(J + j, rest[j] + skel.joints[j].end_site);
    }
    const std::uint8_t part = side_part(lab[h].side, kHandL, kHandR);
    if (best >= 0)
      add(h, best, 0.04, 0.035, part);
    else
      add(h, h, 0.045, 0.045, part);
  }

  // One capsule per bone, shaped by the role of the joint it starts at (and where it goes).
  auto bone = [&](int p, int to, Role child_role, double len) {
    if (len <= kZero) return;
    const Label lp = lab[p];
    switch (lp.role) {
      case Role::EndMarker:
        return;
      case Role::Hips:
      case Role::Spine:
        if (child_role == Role::Spine || child_role == Role::Neck || child_role == Role::Head) {
          const double r1 = to < J ? torso_r(to) : 0.11;
          if (child_role == Role::Head ||
              (child_role == Role::Neck && lp.role == Role::Spine && torso_r(p) < 0.08))
            add(p, to, 0.06, 0.055, kNeck);
          else
            add(p, to, torso_r(p), child_role == Role::Neck ? std::min(r1, 0.09) : r1, kTorso);
        } else if (child_role == Role::HipJoint || child_role == Role::UpLeg) {
          add(p, to, 0.085, 0.085, kPelvis);
        } else if (child_role == Role::Collar || child_role == Role::UpperArm) {
          add(p, to, std::min(torso_r(p), 0.09), child_role == Role::Collar ? 0.07 : 0.065, kTorso);
        } else {
          add(p, to, 0.03, 0.03, kOther);
        }
        return;
      case Role::Neck:
        add(p, to, 0.06, 0.055, kNeck);
        return;
      case Role::Head:
        add(p, to, 0.085, 0.095, kHead);
        return;
      case Role::HipJoint:
        add(p, to, 0.085, 0.085, kPelvis);
        return;
      case Role::UpLeg:
        add(p, to, 0.085, 0.06, side_part(lp.side, kThighL, kThighR));
        return;
      case Role::Leg:
        add(p, to, 0.06, 0.045, side_part(lp.side, kShinL, kShinR));
        return;
      case Role::Foot:
        add(p, to, 0.045, 0.04, side_part(lp.side, kFootL, kFootR));
        return;
      case Role::Toe:
        add(p, to, 0.04, 0.035, side_part(lp.side, kFootL, kFootR));
        return;
      case Role::Collar:
        if (child_role == Role::UpperArm)
          add(p, to, 0.075, 0.06, kTorso);
        else
          add(p, to, 0.03, 0.03, kOther);
        return;
      case Role::UpperArm:
        add(p, to, 0.055, 0.045, side_part(lp.side, kUpperArmL, kUpperArmR));
        return;
      case Role::ForeArm:
        add(p, to, 0.045, 0.035, side_part(lp.side, kForeArmL, kForeArmR));
        return;
      case Role::Hand:
        return;  // the hand capsule above
      case Role::Finger:
        add(p, to, 0.015, 0.015, side_part(lp.side, kHandL, kHandR));
        return;
      case Role::Thumb:
        add(p, to, 0.02, 0.02, side_part(lp.side, kHandL, kHandR));
        return;
      case Role::Unknown:
        if (in_hand[p])
          add(p, to, 0.015, 0.015, side_part(lab[p].side, kHandL, kHandR));
        else
          add(p, to, 0.03, 0.03, kOther);
        return;
    }
  };
  for (int j = 0; j < n; ++j) {
    const int p = skel.joints[j].parent;
    if (p >= 0 && p < j) bone(p, j, lab[j].role, bone_len(j));
    if (skel.joints[j].has_end_site) bone(j, J + j, Role::EndMarker, norm(skel.joints[j].end_site));
  }
  // Heads and feet without any bone of their own still get a sphere.
  for (int j = 0; j < n; ++j) {
    const bool leaf = children[j].empty() &&
                      (!skel.joints[j].has_end_site || norm(skel.joints[j].end_site) <= kZero);
    if (!leaf) continue;
    if (lab[j].role == Role::Head) add(j, j, 0.10, 0.10, kHead);
    if (lab[j].role == Role::Foot) add(j, j, 0.05, 0.05, side_part(lab[j].side, kFootL, kFootR));
  }
  // Broad shoulders and hips: capsules across the body between the left and right joints.
  if (arm_l >= 0 && arm_r >= 0 && norm(rest[arm_l] - rest[arm_r]) > kZero)
    add(arm_l, arm_r, 0.06, 0.06, kTorso);
  if (leg_l >= 0 && leg_r >= 0 && norm(rest[leg_l] - rest[leg_r]) > kZero)
    add(leg_l, leg_r, 0.085, 0.085, kPelvis);
  face_.shoulder_l = arm_l, face_.shoulder_r = arm_r;
  if (arm_l < 0 || arm_r < 0) face_.head_from = face_.head_to = -1;
}

SilhouetteRenderer::SilhouetteRenderer(const BodyModel& model, const CameraModel& cam)
    : model_(model), cam_(cam), proj_(cam) {}

namespace {

// Rasterises a 2-D tapered capsule: a pixel (centre at +0.5) is inside when its distance to
// the segment a-b is at most the radius interpolated at the closest point, or it lies in one
// of the end discs.
// A decal (the face) only relabels pixels that are already person.
void fill_capsule(double ax, double ay, double ra, double bx, double by, double rb, Image8& mask,
                  Image8* parts, std::uint8_t part_value, bool decal = false) {
  const int w = mask.width, h = mask.height;
  const double x_lo = std::min(ax - ra, bx - rb), x_hi = std::max(ax + ra, bx + rb);
  const double y_lo = std::min(ay - ra, by - rb), y_hi = std::max(ay + ra, by + rb);
  if (!(x_hi >= 0 && y_hi >= 0 && x_lo < w && y_lo < h)) return;  // also rejects NaN
  const int x0 = std::max(0, static_cast<int>(std::floor(x_lo)));
  const int x1 = std::min(w - 1, static_cast<int>(std::ceil(x_hi)));
  const int y0 = std::max(0, static_cast<int>(std::floor(y_lo)));
  const int y1 = std::min(h - 1, static_cast<int>(std::ceil(y_hi)));
  const double vx = bx - ax, vy = by - ay;
  const double len2 = vx * vx + vy * vy;
  const double inv_len2 = len2 > 1e-12 ? 1.0 / len2 : 0.0;
  const double ra2 = ra * ra, rb2 = rb * rb, dr = rb - ra;
  for (int y = y0; y <= y1; ++y) {
    std::uint8_t* m = mask.row(y);
    std::uint8_t* pr = parts ? parts->row(y) : nullptr;
    const double wy = y + 0.5 - ay;
    const double wy_b = y + 0.5 - by;
    for (int x = x0; x <= x1; ++x) {
      const double wx = x + 0.5 - ax;
      const double t = std::clamp((wx * vx + wy * vy) * inv_len2, 0.0, 1.0);
      const double dx = wx - t * vx, dy = wy - t * vy;
      const double r = ra + t * dr;
      const double wx_b = x + 0.5 - bx;
      const bool inside = dx * dx + dy * dy <= r * r || wx * wx + wy * wy <= ra2 ||
                          wx_b * wx_b + wy_b * wy_b <= rb2;
      if (inside && decal) {
        if (m[x] && pr) pr[x] = part_value;
      } else if (inside) {
        m[x] = 255;
        if (pr) pr[x] = part_value;
      }
    }
  }
}

void reset(Image8& img, int w, int h) {
  if (img.width != w || img.height != h || img.channels != 1 ||
      img.data.size() != static_cast<std::size_t>(w) * h)
    img = Image8(w, h, 1, 0);
  else
    std::memset(img.data.data(), 0, img.data.size());
}

}  // namespace

void SilhouetteRenderer::render(std::span<const Vec3> points, Image8& mask, Image8* parts) const {
  reset(mask, cam_.width, cam_.height);
  if (parts) reset(*parts, cam_.width, cam_.height);
  const auto caps = model_.capsules();
  const std::size_t np = static_cast<std::size_t>(model_.joint_count()) * 2;
  if (points.size() < np) return;
  constexpr double kNear = 0.0501;  // just beyond the projector's near plane
  const double f = proj_.focal_px();

  // The face patch: a sphere inside the head capsule, towards its front (forward = the
  // person's left x up), lower than the crown so that hair stays on top.
  const auto& fg = model_.face();
  Vec3 face_centre;
  bool has_face = false;
  if (parts && fg.head_from >= 0 && static_cast<std::size_t>(std::max(fg.head_from, fg.head_to)) < np &&
      static_cast<std::size_t>(std::max(fg.shoulder_l, fg.shoulder_r)) < np) {
    const Vec3 h0 = points[fg.head_from], h1 = points[fg.head_to];
    const Vec3 up = normalized(h1 - h0);
    Vec3 fwd = cross(points[fg.shoulder_l] - points[fg.shoulder_r], up);
    fwd = normalized(fwd - up * dot(fwd, up));
    // Only where the head's front faces the camera (not by the decal's depth order alone: see below).
    if (norm(fwd) > 0.5 && dot(fwd, cam_.position - (h0 + h1) * 0.5) > 0) {
      face_centre = (h0 + h1) * 0.5 + fwd * (0.25 * fg.radius) - up * (0.2 * norm(h1 - h0));
      has_face = true;
    }
  }
  auto draw_face = [&] {
    double x = 0, y = 0, d = 0;
    if (!proj_.project(face_centre, x, y, d)) return;
    const double r = 0.8 * fg.radius * f / d;
    fill_capsule(x, y, r, x, y, r, mask, parts, static_cast<std::uint8_t>(kFace + 1), true);
  };

  auto draw = [&](const Capsule& c) {
    if (c.from < 0 || c.to < 0 || static_cast<std::size_t>(c.from) >= np ||
        static_cast<std::size_t>(c.to) >= np)
      return;
    Vec3 a = points[c.from], b = points[c.to];
    double r0 = c.r0, r1 = c.r1;
    double ax = 0, ay = 0, da = 0, bx = 0, by = 0, db = 0;
    const bool va = proj_.project(a, ax, ay, da);
    const bool vb = proj_.project(b, bx, by, db);
    if (!va && !vb) return;
    if (!va || !vb) {  // clip the segment at the near plane
      const double t = (kNear - da) / (db - da);
      const Vec3 m = a + (b - a) * t;
      const double rm = r0 + (r1 - r0) * t;
      double mx = 0, my = 0, dm = 0;
      if (!proj_.project(m, mx, my, dm)) return;
      if (!va)
        a = m, ax = mx, ay = my, da = dm, r0 = rm;
      else
        b = m, bx = mx, by = my, db = dm, r1 = rm;
    }
    fill_capsule(ax, ay, r0 * f / da, bx, by, r1 * f / db, mask, parts,
                 static_cast<std::uint8_t>(c.part + 1));
  };

  if (!parts) {
    for (const Capsule& c : caps) draw(c);
    return;
  }
  // Part ids: paint far to near so each pixel keeps the nearest capsule.
  std::vector<std::pair<double, std::size_t>> order;
  order.reserve(caps.size());
  const Vec3 fwd = normalized(cam_.look_at - cam_.position);
  std::optional<double> head_depth;
  if (fg.head_from >= 0 && static_cast<std::size_t>(std::max(fg.head_from, fg.head_to)) < np)
    head_depth = dot((points[fg.head_from] + points[fg.head_to]) * 0.5 - cam_.position, fwd);
  for (std::size_t i = 0; i < caps.size(); ++i) {
    const Capsule& c = caps[i];
    if (c.from < 0 || c.to < 0 || static_cast<std::size_t>(c.from) >= np ||
        static_cast<std::size_t>(c.to) >= np)
      continue;
    const Vec3 mid = (points[c.from] + points[c.to]) * 0.5;
    double depth = dot(mid - cam_.position, fwd);
    // The neck never covers the head: where the two overlap (round the joint between them) the
    // broader head is the nearer surface from every side. Ordered by its own centre, a neck a
    // little nearer than the head's centre (a person facing away whose head leans forward) was
    // painted over the back of the head, a skin patch inside the hair where a face would be.
    if (c.part == kNeck && head_depth) depth = std::max(depth, *head_depth);
    order.emplace_back(depth, i);
  }
  // The face decal is painted right after the head, never before it. Its centre sits below the
  // head's centre along the head, so by its own depth a bowed head facing the camera hid its face
  // under the head capsule (and one facing away showed a face on the back of the head).
  if (has_face)
    order.emplace_back(head_depth ? std::min(dot(face_centre - cam_.position, fwd), *head_depth)
                                  : dot(face_centre - cam_.position, fwd),
                       caps.size());
  std::sort(order.begin(), order.end(), [](const auto& l, const auto& r) {
    return l.first > r.first || (l.first == r.first && l.second < r.second);
  });
  for (const auto& o : order) o.second < caps.size() ? draw(caps[o.second]) : draw_face();
}

namespace {

using Bgr = BodyPalette::Bgr;

Bgr part_colour(int part, const BodyPalette& p) {
  switch (part) {
    case kHead:
      return p.hair;
    case kFace:
    case kNeck:
    case kHandL:
    case kHandR:
    case kForeArmL:
    case kForeArmR:
      return p.skin;
    case kTorso:
      return p.shirt;
    case kUpperArmL:
    case kUpperArmR:
      return p.sleeve;
    case kPelvis:
    case kThighL:
    case kThighR:
    case kShinL:
    case kShinR:
      return p.trousers;
    case kFootL:
    case kFootR:
      return p.shoes;
    default:
      return p.other;
  }
}

}  // namespace

BodyPalette palette_from_seed(unsigned seed) {
  BodyPalette p;
  if (seed == 0) return p;
  std::uint32_t st = seed * 2654435761u + 0x6D2B79F5u;
  auto next = [&] {
    st ^= st << 13, st ^= st >> 17, st ^= st << 5;
    return (st >> 8) / 16777216.0;  // [0, 1)
  };
  // Clothes: any hue but green's, any brightness a camera can still segment.
  auto cloth = [&] {
    for (;;) {
      const Bgr c{30 + 200 * next(), 30 + 200 * next(), 30 + 200 * next()};
      if (c.g < std::max(c.b, c.r) + 10) return c;
    }
  };
  constexpr Bgr kSkins[] = {{125, 155, 225}, {95, 130, 200}, {60, 90, 150}, {40, 60, 100}, {150, 180, 235}};
  constexpr Bgr kHairs[] = {{25, 30, 40}, {35, 45, 70}, {60, 110, 170}, {150, 150, 155}, {30, 50, 120}};
  p.skin = kSkins[static_cast<int>(next() * 5) % 5];
  p.hair = kHairs[static_cast<int>(next() * 5) % 5];
  p.shirt = cloth();
  p.sleeve = next() < 0.5 ? p.shirt : cloth();
  p.trousers = cloth();
  p.shoes = cloth();
  p.other = p.shirt;
  return p;
}

void compose_green_screen(const Image8& mask, const Image8* parts, const GreenScreenOptions& opt,
                          Image8& bgr_out) {
  const int w = mask.width, h = mask.height;
  if (bgr_out.width != w || bgr_out.height != h || bgr_out.channels != 3 ||
      bgr_out.data.size() != static_cast<std::size_t>(w) * h * 3)
    bgr_out = Image8(w, h, 3);
  if (w <= 0 || h <= 0) return;
  const bool use_parts = parts && parts->width == w && parts->height == h && parts->channels == 1;
  constexpr Bgr kGreen{40, 170, 50};

  SensorNoise noise(opt.seed, opt.noise_sigma);
  auto clamp8 = [](double v) {
    return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
  };

  // Light falls off linearly across the diagonal (by 70% of `gradient`) and towards the
  // corners (a vignette, the remaining 30%).
  const double g = std::clamp(opt.gradient, 0.0, 1.0);
  const double cx = 0.5 * w, cy = 0.5 * h;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* m = mask.row(y);
    const std::uint8_t* pr = use_parts ? parts->row(y) : nullptr;
    std::uint8_t* o = bgr_out.row(y);
    const double fy = (y + 0.5) / h;
    const double vy = (y + 0.5 - cy) / cy;
    for (int x = 0; x < w; ++x) {
      const double fx = (x + 0.5) / w;
      const double vx = (x + 0.5 - cx) / cx;
      const double light =
          (1.0 - 0.7 * g * 0.5 * (fx + fy)) * (1.0 - 0.3 * g * 0.5 * (vx * vx + vy * vy));
      Bgr c = kGreen;
      if (m[x]) c = part_colour(pr && pr[x] ? pr[x] - 1 : (pr ? kOther : kTorso), opt.palette);
      o[3 * x + 0] = clamp8(c.b * light + noise());
      o[3 * x + 1] = clamp8(c.g * light + noise());
      o[3 * x + 2] = clamp8(c.r * light + noise());
    }
  }
}

}  // namespace posegraph
