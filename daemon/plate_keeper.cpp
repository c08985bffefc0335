#include "daemon/plate_keeper.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "hal/log/log.h"

namespace posegraph::daemon {

std::string plate_file(const DaemonConfig& cfg) {
  if (!cfg.plate_path.empty()) return cfg.plate_path;
  const char* sd = std::getenv("STATE_DIRECTORY");  // systemd: StateDirectory=, first entry
  std::string dir = sd && *sd ? std::string(sd) : cfg.state_dir;
  if (dir.empty()) return {};
  if (const auto colon = dir.find(':'); colon != std::string::npos) dir.resize(colon);
  return (std::filesystem::path(dir) / "plate.pgplate").string();
}

PlateKeeper::PlateKeeper(const DaemonConfig& cfg, int width, int height)
    : cfg_(cfg), w_(width), h_(height), path_(plate_file(cfg)),
      builder_(std::make_unique<PlateBuilder>(width, height)) {}

void PlateKeeper::start(Segmenter& seg) {
  if (!cfg_.ignore.empty() || !cfg_.ignore_mask.empty()) {
    Image8 ig(w_, h_, 1, 0);
    if (!cfg_.ignore_mask.empty()) {
      auto m = load_ignore_mask(cfg_.ignore_mask, w_, h_);
      if (m.ok()) {
        ig = std::move(m).value();
        log(LogLevel::Info, "segment", "ignore mask %s loaded", cfg_.ignore_mask.c_str());
      } else {
        log(LogLevel::Error, "segment", "ignore mask refused: %s; keying without it", m.error().c_str());
      }
    }
    for (const auto& r : cfg_.ignore)
      for (int y = r.y; y < std::min(r.y + r.height, h_); ++y)
        for (int x = r.x; x < std::min(r.x + r.width, w_); ++x) ig.row(y)[x] = 255;
    seg.set_ignore(ig);
    if (!cfg_.ignore.empty())
      log(LogLevel::Info, "segment", "%zu ignore region(s) from %s", cfg_.ignore.size(), cfg_.source.c_str());
  }
  std::error_code ec;
  if (path_.empty()) {
    log(LogLevel::Info, "segment", "no state directory: a learned clean plate is not kept");
  } else if (std::filesystem::exists(path_, ec)) {
    auto p = CleanPlate::load(path_, w_, h_);
    if (p.ok()) {
      plate_ = std::move(p).value();
      seg.set_plate(&plate_);
      log(LogLevel::Info, "segment", "clean plate %s loaded (%d frames)", path_.c_str(), plate_.frames());
      return;
    }
    log(LogLevel::Error, "segment", "clean plate refused: %s; keying without one", p.error().c_str());
  } else {
    log(LogLevel::Info, "segment", "no clean plate at %s", path_.c_str());
  }
  if (cfg_.learn_plate) request();
}

void PlateKeeper::request() noexcept {
  wanted_ = true;
  absorbing_ = false;
  finish_pending_ = false;
  builder_ = nullptr;  // restarted on the next frame (outside the noexcept frame path)
  log(LogLevel::Info, "segment", "learning a clean plate from %d frames without a person", cfg_.plate_frames);
}

// True while the kept foreground has stood still (box within 2 px, area within 2 %) and
// unmatched for absorb_still_s; starts and ends the watch.
bool PlateKeeper::watch_still(const Silhouette& sil, bool matched, std::uint64_t now_ns) noexcept {
  if (cfg_.absorb_still_s <= 0 || matched || sil.status != SegmentStatus::Person) {
    still_.active = false;
    return false;
  }
  const Rect& a = sil.box;
  const Rect& b = still_.box;
  const bool same = still_.active && std::abs(a.x - b.x) <= 2 && std::abs(a.y - b.y) <= 2 &&
                    std::abs(a.width - b.width) <= 2 && std::abs(a.height - b.height) <= 2 &&
                    std::abs(sil.area - still_.area) * 50 <= still_.area;
  if (!same) {
    still_ = {true, sil.box, sil.area, now_ns};
    return false;
  }
  return now_ns - still_.since_ns >= static_cast<std::uint64_t>(cfg_.absorb_still_s) * 1'000'000'000ull;
}

void PlateKeeper::on_frame(const FrameView& frame, const Silhouette& sil, bool matched, std::uint64_t now_ns,
                           Segmenter& seg) noexcept {
  if (seg.plate_state() != last_state_) {
    last_state_ = seg.plate_state();
    if (last_state_ == PlateState::Stale)
      log(LogLevel::Warn, "segment", "clean plate %s is stale (lights or camera changed): keying without it; "
          "re-learn it (REACQUIRE held 2 s)", path_.c_str());
  }
  const bool still = watch_still(sil, matched, now_ns);
  if (still && !absorbing()) {
    wanted_ = absorbing_ = true;
    finish_pending_ = false;
    builder_ = nullptr;
    log(LogLevel::Info, "segment",
        "something has stood still at %dx%d+%d+%d for %d s and matches no posture: learning it into the clean plate",
        sil.box.width, sil.box.height, sil.box.x, sil.box.y, cfg_.absorb_still_s);
  }
  if (!wanted_) return;
  try {
    if (!builder_) builder_ = std::make_unique<PlateBuilder>(w_, h_);
    // Frames without a person; while absorbing, also those in which the still object is all
    // there is. Anything else (somebody, a bad frame) starts again.
    if (sil.status != SegmentStatus::NoPerson && !(absorbing_ && still)) {
      if (builder_->frames() > 0) builder_ = std::make_unique<PlateBuilder>(w_, h_);
      return;
    }
    builder_->add(frame);
    if (builder_->frames() < cfg_.plate_frames) return;
    auto p = builder_->finish();
    builder_.reset();
    if (!p.ok()) {
      log(LogLevel::Error, "segment", "clean plate: %s", p.error().c_str());
      return;
    }
    wanted_ = false;
    still_.active = false;  // what stood still is background now
    if (absorbing_)
      log(LogLevel::Info, "segment", "the still object is part of the clean plate now");
    absorbing_ = false;
    seg.set_plate(nullptr);
    plate_ = std::move(p).value();
    seg.set_plate(&plate_);
    if (path_.empty()) {
      log(LogLevel::Info, "segment", "clean plate learned from %d frames (in memory only)", plate_.frames());
      return;
    }
    std::error_code ec;
    std::filesystem::create_directories(std::filesystem::path(path_).parent_path(), ec);
    const Status saved = plate_.save(path_);
    if (saved.ok())
      log(LogLevel::Info, "segment", "clean plate learned from %d frames, saved to %s", plate_.frames(), path_.c_str());
    else
      log(LogLevel::Warn, "segment", "clean plate learned and in use, not saved: %s", saved.error().c_str());
  } catch (...) {
    log(LogLevel::Error, "segment", "clean plate: out of memory; keying without one");
    wanted_ = false;
  }
}

}  // namespace posegraph::daemon
