// The daemon assembled from mock parts (MockCamera, MockGpio, MockClock) with its real
// Modbus server and a real libmodbus client over loopback.
#include <gtest/gtest.h>
#include <modbus/modbus.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <thread>

#include <sys/mman.h>
#include <unistd.h>

#include "algo/mocap/motion_gen.h"
#include "algo/offline/build.h"
#include "algo/offline/clip_renderer.h"
#include "algo/track/frame_pipeline.h"
#include "daemon/daemon.h"
#include "daemon/mock/recording_notifier.h"
#include "daemon/setup_monitor.h"
#include "hal/log/log.h"
#include "daemon/modbus/registers.h"
#include "hal/mock/mock_camera.h"
#include "hal/mock/mock_clock.h"
#include "hal/mock/mock_gpio.h"
#include "test_support.h"

using namespace posegraph;
using namespace posegraph::daemon;
using hal::StatusLine;

using posegraph::test::eventually;

namespace {

struct World {
  Graph graph;
  std::vector<Image8> frames;  // green-screen frames of an unseen performance
};

const World& world() {
  static const World w = [] {
    World r;
    BuildOptions bo;
    bo.node_threshold = 0.3;
    bo.edge_threshold = 0.7;
    auto g = build_graph(generate_training_set(2, 4), CameraModel{}, bo);
    EXPECT_TRUE(g.ok()) << g.error();
    r.graph = std::move(g).value();
    GenOptions go;
    go.seed = 42;
    const Motion clip = generate_demo_motion(go);
    ClipRenderer ren(clip.skeleton, r.graph.camera(), bo.scale);
    for (int i = 0; i < clip.frame_count() && r.frames.size() < 60; i += 4)
      r.frames.push_back(ren.render(clip.frame(i), static_cast<unsigned>(i)));
    return r;
  }();
  return w;
}

Image8 empty_green() {
  Image8 mask(640, 480, 1, 0), bgr;
  compose_green_screen(mask, nullptr, {}, bgr);
  return bgr;
}


DaemonConfig base_config(int lag) {
  DaemonConfig c;
  c.source = "test.toml";
  c.graph_path = "(in memory)";
  c.lag = lag;
  c.timeout_ms = 1000;
  c.retry_initial_ms = 20;
  c.retry_max_ms = 40;
  c.modbus_bind = "127.0.0.1";
  c.modbus_port = 0;  // any free port
  c.queue_depth = 8;
  return c;
}

class Client {
 public:
  explicit Client(int port) : ctx_(modbus_new_tcp("127.0.0.1", port)) {
    modbus_set_response_timeout(ctx_, 2, 0);
    ok_ = ctx_ && modbus_connect(ctx_) == 0;
  }
  ~Client() {
    if (ctx_) modbus_close(ctx_), modbus_free(ctx_);
  }
  bool ok() const { return ok_; }
  bool read(int addr, int n, std::uint16_t* out, bool input = true) {
    const int r = input ? modbus_read_input_registers(ctx_, addr, n, out) : modbus_read_registers(ctx_, addr, n, out);
    return r == n;
  }
  std::uint32_t sequence() {
    std::uint16_t r[2] = {0, 0};
    return read(reg::kSequence, 2, r) ? (std::uint32_t{r[0]} << 16) | r[1] : 0xFFFFFFFFu;
  }

 private:
  modbus_t* ctx_;
  bool ok_ = false;
};

}  // namespace

// Test 1: the angles read over Modbus for each frame equal the offline tracker's output for
// the same frames and lag.
TEST(Daemon, ModbusAnglesEqualOfflineTracking) {
  const World& w = world();
  const int lag = 3;
  // Offline: the same pipeline the CLI's `track` runs.
  PipelineOptions po;
  po.tracker.lag = lag;
  FramePipeline offline(w.graph, po);
  std::vector<TrackOutput> expect;
  TrackOutput o;
  for (const Image8& f : w.frames)
    if (offline.process(f.view_bgr(), o)) expect.push_back(o);
  ASSERT_EQ(expect.size(), w.frames.size() - lag);
  // Some frames publish a blend of several candidates, not one node's angles (TrackerOptions::blend).
  int blended = 0;
  for (const TrackOutput& e : expect) blended += e.blend_count > 1;
  EXPECT_GT(blended, 0);

  hal::MockClock clock;
  hal::MockCamera cam(clock);
  cam.set_loop(false);
  RecordingNotifier notes;
  DaemonConfig cfg = base_config(lag);
  Daemon d(cfg, DaemonParts{w.graph, cam, nullptr, clock, notes});
  ASSERT_TRUE(d.start().ok());
  const auto jm = resolve_joints(w.graph.skeleton(), {});
  ASSERT_TRUE(jm.ok());
  const int nj = static_cast<int>(jm->joints.size());
  Client c(d.modbus_port());
  ASSERT_TRUE(c.ok());
  std::vector<std::uint16_t> regs(static_cast<std::size_t>(reg::kAngles + 3 * nj + 2));
  for (std::size_t i = 0; i < w.frames.size(); ++i) {
    cam.queue_frame(w.frames[i]);
    ASSERT_TRUE(eventually([&] { return c.sequence() == i + 1; })) << "frame " << i;
    ASSERT_TRUE(c.read(0, static_cast<int>(regs.size()), regs.data()));
    // The block is one snapshot: the sequence at its start and end agree.
    EXPECT_EQ(regs[reg::kSequence + 1], regs[regs.size() - 1]);
    if (i < static_cast<std::size_t>(lag)) continue;
    const TrackOutput& e = expect[i - lag];
    EXPECT_EQ((std::uint32_t{regs[reg::kNode]} << 16) | regs[reg::kNode + 1], e.node) << "frame " << i;
    // The angles are the offline pipeline's output pose (the blend of its best candidates).
    std::vector<float> ch(static_cast<std::size_t>(w.graph.skeleton().channel_count));
    blend_channels(w.graph, e, ch);
    for (int k = 0; k < 3 * nj; ++k) {
      const int ci = jm->channels[static_cast<std::size_t>(k)];
      const float want = ci >= 0 ? ch[static_cast<std::size_t>(ci)] : 0.0f;
      EXPECT_EQ(static_cast<std::int16_t>(regs[static_cast<std::size_t>(reg::kAngles + k)]), angle_to_centideg(want))
          << "frame " << i << " angle " << k;
    }
  }
  // FC03 mirrors FC04.
  std::vector<std::uint16_t> hold(regs.size());
  ASSERT_TRUE(c.read(0, static_cast<int>(hold.size()), hold.data(), false));
  EXPECT_EQ(hold, regs);
  d.stop();
  const auto m = notes.messages();
  ASSERT_FALSE(m.empty());
  EXPECT_EQ(m.front().rfind("READY=1", 0), 0u);
}

// Test 3 (and 6): a camera stall raises FAULT (status word and GPIO) exactly when the mock
// clock passes the timeout; when frames return, tracking resumes on its own. The GPIO sequence
// at start-up, during tracking, when the person leaves and comes back, and at shutdown.
TEST(Daemon, StallFaultRecoveryAndGpioSequence) {
  const World& w = world();
  hal::MockClock clock;
  hal::MockCamera cam(clock);
  hal::MockGpio gpio(clock);
  RecordingNotifier notes;
  DaemonConfig cfg = base_config(2);
  cfg.lost_frames = 4;
  for (const Image8& f : w.frames) cam.queue_frame(f);  // looping
  Daemon d(cfg, DaemonParts{w.graph, cam, &gpio, clock, notes});
  ASSERT_TRUE(d.start().ok());
  auto status = [&] { return d.snapshots().read().status; };

  // Start-up: lines inactive, then READY and TRACKING once frames are tracked.
  ASSERT_TRUE(eventually([&] { return (status() & kStatusTracking) && gpio.level(StatusLine::Ready); }))
      << "status " << status() << " conf " << d.snapshots().read().confidence << " ready " << gpio.level(StatusLine::Ready);
  EXPECT_TRUE(gpio.level(StatusLine::Tracking));
  EXPECT_FALSE(gpio.level(StatusLine::Fault));
  // HEARTBEAT toggles every 500 ms of (mock) time while frames are processed.
  const bool hb0 = gpio.level(StatusLine::Heartbeat);
  clock.advance(std::chrono::milliseconds(510));
  ASSERT_TRUE(eventually([&] { return gpio.level(StatusLine::Heartbeat) != hb0; }));
  clock.advance(std::chrono::milliseconds(510));
  ASSERT_TRUE(eventually([&] { return gpio.level(StatusLine::Heartbeat) == hb0; }));

  // Stall: no FAULT before the timeout, FAULT just after it. First make sure frames were
  // captured at the current (mock) time: more than a queue's worth processed since the advance.
  const std::uint64_t seen = d.frames_processed();
  ASSERT_TRUE(eventually([&] { return d.frames_processed() > seen + cfg.queue_depth + 2; }));
  cam.stall(std::chrono::milliseconds(5000));
  std::this_thread::sleep_for(std::chrono::milliseconds(150));  // let the queue drain
  clock.advance(std::chrono::milliseconds(cfg.timeout_ms - 50));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_FALSE(status() & kStatusFault) << "FAULT before the timeout";
  clock.advance(std::chrono::milliseconds(100));
  ASSERT_TRUE(eventually([&] { return (status() & kStatusFault) && gpio.level(StatusLine::Fault); }));
  const PoseSnapshot s = d.snapshots().read();
  EXPECT_EQ(s.error, ErrorCode::CameraTimeout);
  EXPECT_FALSE(s.status & kStatusReady);
  EXPECT_FALSE(gpio.level(StatusLine::Ready));

  // Frames return: fault clears and tracking resumes by itself.
  clock.advance(std::chrono::milliseconds(5000));
  ASSERT_TRUE(eventually([&] { return !(status() & kStatusFault) && (status() & kStatusTracking); }));
  EXPECT_FALSE(gpio.level(StatusLine::Fault));
  EXPECT_TRUE(gpio.level(StatusLine::Ready));
  EXPECT_EQ(d.snapshots().read().error, ErrorCode::None);

  // The person leaves: TRACKING drops (no person), READY stays.
  cam.clear_frames();
  const Image8 green = empty_green();
  cam.queue_frame(green);
  ASSERT_TRUE(eventually([&] { return (status() & kStatusNoPerson) && !gpio.level(StatusLine::Tracking); }));
  EXPECT_TRUE(gpio.level(StatusLine::Ready));
  // ... and comes back: re-search, then tracking again.
  cam.clear_frames();
  for (const Image8& f : w.frames) cam.queue_frame(f);
  ASSERT_TRUE(eventually([&] { return (status() & kStatusTracking) && gpio.level(StatusLine::Tracking); }));

  // Shutdown: the safe state.
  d.stop();
  EXPECT_FALSE(gpio.level(StatusLine::Ready));
  EXPECT_FALSE(gpio.level(StatusLine::Tracking));
  EXPECT_FALSE(gpio.level(StatusLine::Heartbeat));
  EXPECT_TRUE(gpio.level(StatusLine::Fault));

  // The recorded sequence begins with READY rising before TRACKING, and FAULT rose at the
  // stall only after the timeout had passed on the clock.
  const auto tr = gpio.transitions();
  int ready_up = -1, tracking_up = -1;
  for (std::size_t i = 0; i < tr.size(); ++i) {
    if (ready_up < 0 && tr[i].line == StatusLine::Ready && tr[i].value) ready_up = static_cast<int>(i);
    if (tracking_up < 0 && tr[i].line == StatusLine::Tracking && tr[i].value) tracking_up = static_cast<int>(i);
  }
  ASSERT_GE(ready_up, 0);
  ASSERT_GE(tracking_up, 0);
  EXPECT_LE(ready_up, tracking_up);
}

// A disconnected camera is restarted with back-off; NoCamera at start is a fault, not an exit.
TEST(Daemon, CameraDisconnectAndMissingCameraAreRetried) {
  const World& w = world();
  hal::MockClock clock;
  hal::MockCamera cam(clock);
  RecordingNotifier notes;
  DaemonConfig cfg = base_config(0);
  // Long enough that the fault is seen (the back-off is in clock time, which the test moves).
  cfg.retry_initial_ms = 300;
  cfg.retry_max_ms = 600;
  for (const Image8& f : w.frames) cam.queue_frame(f);
  cam.fail_starts(3);
  Daemon d(cfg, DaemonParts{w.graph, cam, nullptr, clock, notes});
  ASSERT_TRUE(d.start().ok());
  ASSERT_TRUE(eventually([&] { return d.snapshots().read().error == ErrorCode::NoCamera; }));
  EXPECT_TRUE(d.snapshots().read().status & kStatusFault);
  // The back-off is in clock time: the test moves the clock while it waits.
  auto tick = [&] { clock.advance(std::chrono::milliseconds(10)); };
  ASSERT_TRUE(eventually([&] { return tick(), d.snapshots().read().status & kStatusReady; }));
  EXPECT_EQ(cam.starts(), 1);
  cam.disconnect();
  ASSERT_TRUE(eventually([&] { return tick(), cam.starts() == 2 && (d.snapshots().read().status & kStatusReady); }));
  d.stop();
}

// Garbage and wrong-size frames never crash the vision loop.
TEST(Daemon, GarbageAndWrongSizeFrames) {
  const World& w = world();
  hal::MockClock clock;
  hal::MockCamera cam(clock);
  RecordingNotifier notes;
  Daemon d(base_config(1), DaemonParts{w.graph, cam, nullptr, clock, notes});
  cam.queue_frame(w.frames[0]);
  ASSERT_TRUE(d.start().ok());
  for (int i = 0; i < 20; ++i) cam.garbage(), cam.wrong_size();
  ASSERT_TRUE(eventually([&] { return cam.bad_frames() >= 20 && d.frames_processed() > 40; }));
  EXPECT_TRUE(d.snapshots().read().status & kStatusOnline);
  d.stop();
}

namespace {
// The daemon's log, written to a temporary file while in scope.
class LogFile {
 public:
  LogFile() : fd_(::memfd_create("posegraph-test-log", MFD_CLOEXEC)) { set_log_fd(fd_); }
  ~LogFile() {
    set_log_fd(2);
    ::close(fd_);
  }
  std::string text() const {
    std::string s;
    char buf[4096];
    for (off_t at = 0;;) {
      const ssize_t n = ::pread(fd_, buf, sizeof buf, at);
      if (n <= 0) break;
      s.append(buf, static_cast<std::size_t>(n));
      at += n;
    }
    return s;
  }

 private:
  int fd_;
};

bool any_note_has(const RecordingNotifier& n, const std::string& what) {
  for (const auto& m : n.messages())
    if (m.find(what) != std::string::npos) return true;
  return false;
}
}  // namespace

// A daemon on a mock camera that plays each frame once, fed one frame at a time so none is
// dropped; its log kept.
struct SetupRig {
  explicit SetupRig(const Graph& g, DaemonConfig c = config())
      : cfg(std::move(c)), d(cfg, DaemonParts{g, cam, nullptr, clock, notes}) {
    cam.set_loop(false);
  }
  static DaemonConfig config() {
    DaemonConfig c = base_config(2);
    c.timeout_ms = 10000;  // the STATUS note (5 s of mock time) is not a camera timeout
    return c;
  }
  // `step` of mock time passes after each frame.
  void play(const std::vector<const Image8*>& frames, std::chrono::milliseconds step = {}) {
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const std::uint64_t before = d.frames_processed();
      cam.queue_frame(*frames[i]);
      ASSERT_TRUE(eventually([&] { return d.frames_processed() == before + 1; })) << "frame " << i;
      clock.advance(step);
    }
  }
  LogFile logs;
  hal::MockClock clock;
  hal::MockCamera cam{clock};
  RecordingNotifier notes;
  DaemonConfig cfg;
  Daemon d;
};

// check-setup's checks inside posegraphd: the empty scene, then the person holding the T-stance,
// each once, in the log and in STATUS; a camera that sees no screen is called unusable.
TEST(Daemon, SetupIsCheckedOnTheFirstFramesInLogAndStatus) {
  const World& w = world();
  {
    SetupRig r(w.graph);
    ASSERT_TRUE(r.d.start().ok());
    const Image8 green = empty_green();
    std::vector<const Image8*> frames(SetupMonitor::kSceneFrames + 2, &green);
    // The person walks in and holds the T-stance (the demo's first frame) for a moment, as an
    // integrator is asked to, then performs.
    for (int i = 0; i < 4 + SetupMonitor::kPersonFrames; ++i) frames.push_back(&w.frames.front());
    for (const Image8& f : w.frames) frames.push_back(&f);
    r.play(frames);
    r.clock.advance(std::chrono::seconds(6));  // a STATUS note is due
    ASSERT_TRUE(eventually([&] { return any_note_has(r.notes, ", setup "); }));
    r.d.stop();
    const std::string log = r.logs.text();
    EXPECT_NE(log.find("[setup] info: empty scene: screen: Y"), std::string::npos) << log;
    EXPECT_NE(log.find("[setup] info: person in the T-stance: apparent height"), std::string::npos) << log;
    EXPECT_EQ(log.find("UNUSABLE"), std::string::npos) << log;
    // The rendered body is the standard one, through the graph's own camera: its size agrees.
    EXPECT_EQ(log.find("apparent size"), std::string::npos) << log;
    EXPECT_TRUE(any_note_has(r.notes, ", setup ok") || any_note_has(r.notes, " warning")) << r.notes.messages().back();
  }
  {
    SetupRig r(w.graph);
    ASSERT_TRUE(r.d.start().ok());
    const Image8 black(640, 480, 3, 0);
    r.play(std::vector<const Image8*>(SetupMonitor::kSceneFrames, &black));
    r.clock.advance(std::chrono::seconds(6));
    ASSERT_TRUE(eventually([&] { return any_note_has(r.notes, ", setup UNUSABLE"); }));
    r.d.stop();
    const std::string log = r.logs.text();
    EXPECT_NE(log.find("[setup] error: UNUSABLE: empty scene: no keying screen found"), std::string::npos) << log;
  }
}

// Furniture moved in after the plate was made: the segmenter keeps it (a person-sized red
// box), no posture matches it; after absorb_still_s of standing still it is learned into the
// plate, and a person who then comes in beside it is tracked.
TEST(Daemon, AStillObjectNoPostureMatchesIsLearnedIntoThePlate) {
  const World& w = world();
  DaemonConfig cfg = SetupRig::config();
  cfg.plate_frames = 5;
  cfg.absorb_still_s = 3;
  SetupRig r(w.graph, cfg);
  ASSERT_TRUE(r.d.start().ok());
  auto status = [&] { return r.d.snapshots().read().status; };
  const Image8 green = empty_green();
  r.play(std::vector<const Image8*>(5, &green), std::chrono::milliseconds(100));
  ASSERT_TRUE(eventually([&] { return (status() & kStatusPlate) != 0; }));
  auto with_prop = [](Image8 f) {
    for (int y = 150; y < 460; ++y)
      for (int x = 10; x < 70; ++x) {
        std::uint8_t* p = f.row(y) + 3 * x;
        p[0] = 40, p[1] = 40, p[2] = 170;
      }
    return f;
  };
  const Image8 prop = with_prop(green);
  // Still for 2 s: nothing yet; it is offered as the person and matches nothing.
  r.play(std::vector<const Image8*>(3, &prop), std::chrono::seconds(1));
  EXPECT_EQ(r.logs.text().find("stood still"), std::string::npos);
  EXPECT_FALSE(status() & kStatusNoPerson);
  EXPECT_FALSE(status() & kStatusTracking);
  // Past 3 s: learned into a new plate from the next 5 frames.
  r.play(std::vector<const Image8*>(8, &prop), std::chrono::milliseconds(500));
  ASSERT_TRUE(eventually([&] { return (status() & kStatusNoPerson) != 0; })) << r.logs.text();
  const std::string log = r.logs.text();
  EXPECT_NE(log.find("something has stood still at 60x310+10+150 for 3 s"), std::string::npos) << log;
  EXPECT_NE(log.find("the still object is part of the clean plate now"), std::string::npos) << log;
  // A person comes in beside it: tracked, the object is background.
  std::vector<Image8> person;
  for (const Image8& f : w.frames) person.push_back(with_prop(f));
  std::vector<const Image8*> frames;
  for (const Image8& f : person) frames.push_back(&f);
  r.play(frames, std::chrono::milliseconds(33));
  EXPECT_TRUE(status() & kStatusTracking) << status();
  r.d.stop();
}
