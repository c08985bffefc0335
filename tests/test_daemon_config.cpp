// posegraphd's configuration: every error names the file, the line and the key.
#include <gtest/gtest.h>

#include <fstream>

#include "daemon/config.h"
#include "daemon/modbus/server.h"

using namespace posegraph::daemon;

namespace {
std::string err_of(const std::string& text) {
  auto r = parse_config(text, "box.toml");
  EXPECT_FALSE(r.ok()) << text;
  return r.ok() ? "" : r.error();
}
constexpr const char* kMin = "[graph]\npath = \"g.pgraph\"\n";
}  // namespace

TEST(DaemonConfig, DefaultsAndAMinimalFile) {
  auto r = parse_config(kMin, "box.toml");
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->graph_path, "g.pgraph");
  EXPECT_EQ(r->camera_backend, "libcamera");
  EXPECT_EQ(r->modbus_port, 502);
  EXPECT_EQ(r->lag, 6);
  EXPECT_TRUE(r->allow.empty());
}

TEST(DaemonConfig, ShippedConfigsParse) {
  for (const char* f : {"/config/demo.toml"}) {
    auto r = load_config(std::string(POSEGRAPH_SOURCE_DIR) + f);
    ASSERT_TRUE(r.ok()) << r.error();
    EXPECT_EQ(r->modbus_port, 1502);
    EXPECT_EQ(r->modbus_bind, "127.0.0.1");
    EXPECT_EQ(r->camera_backend, "file");
  }
  // The box config is a template (graph path filled in at install); with it filled it parses.
  std::ifstream in(std::string(POSEGRAPH_SOURCE_DIR) + "/config/posegraphd.toml");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  text.replace(text.find("@POSEGRAPH_GRAPH_PATH@"), 22, "/usr/share/posegraph/default.pgraph");
  auto r = parse_config(text, "posegraphd.toml");
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->modbus_port, 502);
  EXPECT_EQ(r->max_clients, 16);
}

TEST(DaemonConfig, UnknownKeyNamesFileLineAndKey) {
  const std::string e = err_of(std::string(kMin) + "[modbus]\nport = 1502\nprot = 3\n");
  EXPECT_NE(e.find("box.toml:5: modbus.prot: unknown key"), std::string::npos) << e;
}

TEST(DaemonConfig, UnknownTable) {
  const std::string e = err_of(std::string(kMin) + "[moddbus]\nport = 1\n");
  EXPECT_NE(e.find("box.toml:3: moddbus: unknown table"), std::string::npos) << e;
}

TEST(DaemonConfig, WrongTypeAndRange) {
  std::string e = err_of(std::string(kMin) + "[modbus]\nport = \"502\"\n");
  EXPECT_NE(e.find("box.toml:4: modbus.port: expected an integer"), std::string::npos) << e;
  e = err_of(std::string(kMin) + "[modbus]\nport = 70000\n");
  EXPECT_NE(e.find("box.toml:4: modbus.port: 70000 is out of range 1..65535"), std::string::npos) << e;
  e = err_of(std::string(kMin) + "[tracking]\nlost_threshold = 1.5\n");
  EXPECT_NE(e.find("box.toml:4: tracking.lost_threshold"), std::string::npos) << e;
  e = err_of(std::string(kMin) + "[tracking]\ncolour_weight = -1\n");
  EXPECT_NE(e.find("box.toml:4: tracking.colour_weight"), std::string::npos) << e;
  e = err_of(std::string(kMin) + "[tracking]\nturn_cost = 9\n");
  EXPECT_NE(e.find("box.toml:4: tracking.turn_cost"), std::string::npos) << e;
  e = err_of(std::string(kMin) + "[tracking]\nblend = 9\n");
  EXPECT_NE(e.find("box.toml:4: tracking.blend: 9 is out of range 1..8"), std::string::npos) << e;
  e = err_of(std::string(kMin) + "[tracking]\ntemporal = 7\n");
  EXPECT_NE(e.find("box.toml:4: tracking.temporal: 7 is out of range 0..6"), std::string::npos) << e;
  e = err_of(std::string(kMin) + "[camera]\nbackend = \"v4l2\"\n");
  EXPECT_NE(e.find("box.toml:4: camera.backend: \"v4l2\" is not one of"), std::string::npos) << e;
}

TEST(DaemonConfig, MissingAndInconsistentKeys) {
  std::string e = err_of("[modbus]\nport = 1502\n");
  EXPECT_NE(e.find("graph.path: missing key"), std::string::npos) << e;
  e = err_of(std::string(kMin) + "[camera]\nbackend = \"file\"\n");
  EXPECT_NE(e.find("camera.file: missing key"), std::string::npos) << e;
  e = err_of(std::string(kMin) + "[gpio]\nbackend = \"gpiod\"\nready_line = 3\nfault_line = 3\n");
  EXPECT_NE(e.find("used twice"), std::string::npos) << e;
}

TEST(DaemonConfig, SyntaxErrorHasLineAndColumn) {
  const std::string e = err_of("[graph\npath = 1\n");
  EXPECT_EQ(e.rfind("box.toml:1:", 0), 0u) << e;
}

TEST(DaemonConfig, MissingFile) {
  auto r = load_config("/nonexistent/posegraphd.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("/nonexistent/posegraphd.toml"), std::string::npos);
}

TEST(DaemonConfig, EvictionGraceTime) {
  auto r = parse_config(std::string(kMin) + "[modbus]\nevict_idle_ms = 250\n", "box.toml");
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->evict_idle_ms, 250);
  EXPECT_EQ(parse_config(kMin, "box.toml")->evict_idle_ms, 5000);
  const std::string e = err_of(std::string(kMin) + "[modbus]\nevict_idle_ms = -1\n");
  EXPECT_NE(e.find("box.toml:4: modbus.evict_idle_ms: -1 is out of range 0..86400000"), std::string::npos) << e;
}

// One source of truth: posegraphd.toml's [modbus] defaults and ranges are the server's.
TEST(DaemonConfig, ModbusDefaultsAndRangesAreTheServers) {
  auto r = parse_config(kMin, "box.toml");
  ASSERT_TRUE(r.ok()) << r.error();
  const ModbusServerConfig m;
  EXPECT_EQ(r->modbus_bind, m.bind);
  EXPECT_EQ(r->modbus_port, m.port);
  EXPECT_EQ(r->unit_id, m.unit_id);
  EXPECT_EQ(r->max_clients, m.max_clients);
  EXPECT_EQ(r->idle_timeout_ms, m.idle_timeout_ms);
  EXPECT_EQ(r->evict_idle_ms, m.evict_idle_ms);

  // Just past each end of a range: the configuration and the server refuse it alike.
  SnapshotStore store;
  ControlRequests control;
  auto server_error = [&](auto edit) {
    ModbusServerConfig c;
    c.bind = "127.0.0.1";
    c.port = 0;
    edit(c);
    ModbusServer s(c, store, control);
    const posegraph::Status st = s.start();
    return st.ok() ? std::string() : st.error();
  };
  struct Case {
    const char* key;
    int bad;
    std::string range;
    void (*set)(ModbusServerConfig&, int);
  };
  const Case cases[] = {
      {"max_clients", 257, "1..256", [](ModbusServerConfig& c, int v) { c.max_clients = v; }},
      {"max_clients", 0, "1..256", [](ModbusServerConfig& c, int v) { c.max_clients = v; }},
      {"idle_timeout_ms", 99, "100..86400000", [](ModbusServerConfig& c, int v) { c.idle_timeout_ms = v; }},
      {"unit_id", 256, "0..255", [](ModbusServerConfig& c, int v) { c.unit_id = v; }},
      {"port", 65536, "1..65535", [](ModbusServerConfig& c, int v) { c.port = v; }},
  };
  for (const Case& k : cases) {
    const std::string ce = err_of(std::string(kMin) + "[modbus]\n" + k.key + " = " + std::to_string(k.bad) + "\n");
    EXPECT_NE(ce.find("is out of range " + k.range), std::string::npos) << ce;
    const std::string se = server_error([&](ModbusServerConfig& c) { k.set(c, k.bad); });
    EXPECT_NE(se.find(k.range), std::string::npos) << k.key << ": " << se;
  }
  EXPECT_EQ(server_error([](ModbusServerConfig& c) { c.max_clients = 256; }), "");
  EXPECT_EQ(server_error([](ModbusServerConfig& c) { c.idle_timeout_ms = 100; }), "");
}

TEST(DaemonConfig, SegmentSection) {
  auto r = parse_config(std::string(kMin) + "[segment]\nplate = \"p.pgplate\"\nplate_frames = 12\n"
                        "ignore = [[0, 300, 80, 180], [600, 0, 40, 40]]\n", "/etc/box.toml");
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->plate_path, "/etc/p.pgplate");  // relative to the config file
  EXPECT_EQ(r->plate_frames, 12);
  ASSERT_EQ(r->ignore.size(), 2u);
  EXPECT_EQ(r->ignore[1].x, 600);
  EXPECT_EQ(r->ignore[0].height, 180);
  auto bad = parse_config(std::string(kMin) + "[segment]\nignore = [[0, 0, 0, 10]]\n", "box.toml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("box.toml:4: segment.ignore"), std::string::npos) << bad.error();
  auto outside = parse_config(std::string(kMin) + "[segment]\nignore = [[600, 0, 100, 10]]\n", "box.toml");
  ASSERT_FALSE(outside.ok());
  EXPECT_NE(outside.error().find("outside the 640x480 frame"), std::string::npos) << outside.error();
  auto mask = parse_config(std::string(kMin) + "[segment]\nignore_mask = \"ignore.pgm\"\n", "/etc/box.toml");
  ASSERT_TRUE(mask.ok()) << mask.error();
  EXPECT_EQ(mask->ignore_mask, "/etc/ignore.pgm");  // relative to the config file
  EXPECT_EQ(mask->absorb_still_s, 30);  // the default
  auto absorb = parse_config(std::string(kMin) + "[segment]\nabsorb_still_s = 0\n", "box.toml");
  ASSERT_TRUE(absorb.ok()) << absorb.error();
  EXPECT_EQ(absorb->absorb_still_s, 0);
  auto negative = parse_config(std::string(kMin) + "[segment]\nabsorb_still_s = -1\n", "box.toml");
  ASSERT_FALSE(negative.ok());
  EXPECT_NE(negative.error().find("box.toml:4: segment.absorb_still_s"), std::string::npos) << negative.error();
  EXPECT_FALSE(mask->mix_person);  // the default
  auto mix = parse_config(std::string(kMin) + "[segment]\nmix_person = true\n", "box.toml");
  ASSERT_TRUE(mix.ok()) << mix.error();
  EXPECT_TRUE(mix->mix_person);
  auto mix_bad = parse_config(std::string(kMin) + "[segment]\nmix_person = 1\n", "box.toml");
  ASSERT_FALSE(mix_bad.ok());
  EXPECT_NE(mix_bad.error().find("box.toml:4: segment.mix_person"), std::string::npos) << mix_bad.error();
}
