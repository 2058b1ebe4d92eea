#include "drivers/hokuyo/hokuyo_driver.h"

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

namespace incline::drivers::hokuyo {
namespace {

constexpr std::int64_t kMs = 1'000'000;

// A UTM-30LX on the device end of a byte stream, built on the real codec: it parses the
// driver's commands and answers them, and streams MD/ME scans every 25 ms.
struct FakeUtm {
  explicit FakeUtm(ByteStream* stream) : s(stream) {}
  ByteStream* s;
  CommandLineReader reader;
  bool streaming = false;
  bool paused = false;
  ScipCommand md;
  std::int64_t next_scan_ns = 0;
  std::uint32_t ts_ms = 0xFFFF00;  // close to the 24-bit wrap
  StatusCode scan_status = kStatusScan;
  std::string inject_before_scan;  // bytes written before the next scan
  bool corrupt_next_scan = false;
  SensorParams pp;
  std::string model = "UTM-30LX";
  std::vector<std::string> commands;
  int scans_sent = 0;

  static std::uint32_t range_of(int step) {
    if (step == 10) return 5;      // an error code (< DMIN 23)
    if (step == 20) return 65000;  // beyond DMAX
    if (step == 30) return 23;     // DMIN itself is a valid reading
    return 1000 + static_cast<std::uint32_t>(step) * 7;
  }

  void write_all(std::string_view bytes) {
    std::size_t off = 0;
    while (off < bytes.size()) {
      std::size_t n = 0;
      if (s->write_some({bytes.data() + off, bytes.size() - off}, n) != IoResult::kOk) return;
      off += n;
    }
  }

  void answer(std::string_view line, std::int64_t now) {
    commands.emplace_back(line);
    ScipCommand c;
    const StatusCode st = parse_command(line, c, pp.amax);
    char buf[kMaxReplyBytes];
    if (st != kStatusOk || c.type == CommandType::kUnknown) {
      write_all({buf, encode_status_reply(line, st, buf)});
      return;
    }
    switch (c.type) {
      case CommandType::kQT:
        streaming = false;
        write_all({buf, encode_status_reply(line, kStatusOk, buf)});
        break;
      case CommandType::kPP: {
        const std::string dmin = std::to_string(pp.dmin_mm), dmax = std::to_string(pp.dmax_mm),
                          ares = std::to_string(pp.ares), amin = std::to_string(pp.amin),
                          amax = std::to_string(pp.amax), afrt = std::to_string(pp.afrt),
                          scan = std::to_string(pp.scan_rpm);
        const KeyValue f[] = {{"MODL", model}, {"DMIN", dmin}, {"DMAX", dmax}, {"ARES", ares},
                              {"AMIN", amin},  {"AMAX", amax}, {"AFRT", afrt}, {"SCAN", scan}};
        write_all({buf, encode_info_reply(line, kStatusOk, f, buf)});
        break;
      }
      case CommandType::kMD:
      case CommandType::kME:
        md = c;
        streaming = true;
        next_scan_ns = now + 25 * kMs;
        write_all({buf, encode_status_reply(line, kStatusOk, buf)});
        break;
      default:
        write_all({buf, encode_status_reply(line, kStatusOk, buf)});
        break;
    }
  }

  void step(std::int64_t now) {
    char in[512];
    std::size_t n = 0;
    while (s->read_some(in, n) == IoResult::kOk) {
      std::size_t off = 0;
      std::string_view line;
      while (off < n) {
        std::size_t used = 0;
        const bool got = reader.feed({in + off, n - off}, used, line);
        off += used;
        if (!got) break;
        answer(line, now);
      }
    }
    while (streaming && !paused && now >= next_scan_ns) {
      next_scan_ns += 25 * kMs;
      ts_ms = (ts_ms + 25) & 0xFFFFFF;
      std::vector<std::uint32_t> r;
      std::vector<std::uint32_t> it;
      const int c = md.cluster == 0 ? 1 : md.cluster;
      for (int k = 0; k < md.step_count(); ++k) {
        r.push_back(range_of(md.start_step + k * c));
        it.push_back(static_cast<std::uint32_t>(k));
      }
      char buf[kMaxReplyBytes];
      std::size_t len = 0;
      if (scan_status == kStatusScan) {
        len = encode_scan_reply(md, kStatusScan, ts_ms, r,
                                md.type == CommandType::kME ? std::span<const std::uint32_t>(it)
                                                            : std::span<const std::uint32_t>(),
                                buf);
      } else {
        char echo[kMaxCommandLine];
        const std::size_t e = encode_command(md, echo);
        len = encode_status_reply({echo, e - 1}, scan_status, buf);
      }
      if (corrupt_next_scan && len > 40) {
        buf[40] = static_cast<char>(buf[40] ^ 0x01);  // inside the first data line
        corrupt_next_scan = false;
      }
      write_all(inject_before_scan);
      inject_before_scan.clear();
      write_all({buf, len});
      ++scans_sent;
    }
  }
};

struct Rig {
  explicit Rig(HokuyoOptions o = {}) {
    auto p = make_stream_pair();
    EXPECT_TRUE(p.ok());
    driver_end = std::move(p->first);
    device_end = std::move(p->second);
    fake = std::make_unique<FakeUtm>(device_end.get());
    driver = std::make_unique<HokuyoDriver>(*driver_end, o);
  }
  std::unique_ptr<FdStream> driver_end;
  std::unique_ptr<FdStream> device_end;
  std::unique_ptr<FakeUtm> fake;
  std::unique_ptr<HokuyoDriver> driver;
  std::int64_t t = 0;
  void run(int cycles) {
    for (int i = 0; i < cycles; ++i) {
      driver->poll(t);
      fake->step(t);
      t += 10 * kMs;
    }
  }
};

TEST(HokuyoDriver, HandshakeThenStreamingScansWithUtm30lxGeometry) {
  Rig rig;
  rig.run(1);
  EXPECT_EQ(rig.driver->state(), HokuyoState::kStarting);
  rig.run(10);
  ASSERT_EQ(rig.driver->state(), HokuyoState::kStreaming);
  EXPECT_EQ(rig.fake->commands, (std::vector<std::string>{"QT", "PP", "MD0000108001000"}));
  core::LaserScan scan;
  ASSERT_TRUE(rig.driver->take_scan(scan));
  EXPECT_FALSE(rig.driver->take_scan(scan));  // each scan once
  ASSERT_EQ(scan.count, 1081);
  EXPECT_NEAR(scan.angle_min_rad, -135.0 * std::numbers::pi / 180.0, 1e-6);
  EXPECT_NEAR(scan.angle_increment_rad, 0.25 * std::numbers::pi / 180.0, 1e-7);
  EXPECT_NEAR(scan.angle(540), 0.0, 1e-6);  // front step
  EXPECT_NEAR(scan.angle(1080), 135.0 * std::numbers::pi / 180.0, 1e-5);
  EXPECT_FLOAT_EQ(scan.range_min_m, 0.023f);
  EXPECT_FLOAT_EQ(scan.range_max_m, 30.0f);
  EXPECT_FLOAT_EQ(scan.ranges_m[0], 1.0f);
  EXPECT_FLOAT_EQ(scan.ranges_m[540], (1000 + 540 * 7) * 0.001f);
  EXPECT_TRUE(std::isnan(scan.ranges_m[10]));  // error code
  EXPECT_TRUE(std::isnan(scan.ranges_m[20]));  // beyond DMAX
  EXPECT_FLOAT_EQ(scan.ranges_m[30], 0.023f);
  EXPECT_TRUE(scan.valid(30));
  EXPECT_FALSE(scan.valid(10));
  EXPECT_EQ(scan.stamp_ns, rig.driver->last_scan_ns() - 20 * kMs);
  EXPECT_EQ(rig.driver->counters().bad_checksums, 0u);
  EXPECT_EQ(rig.driver->params(), SensorParams{});
}

TEST(HokuyoDriver, ReadingsBeyondTheConfiguredMaxRangeAreInvalid) {
  HokuyoOptions o;
  o.max_range_m = 4.0;  // ranges above 4000 mm: steps > 428
  Rig rig(o);
  rig.run(10);
  core::LaserScan scan;
  ASSERT_TRUE(rig.driver->take_scan(scan));
  EXPECT_TRUE(scan.valid(428));                 // 3996 mm
  EXPECT_TRUE(std::isnan(scan.ranges_m[429]));  // 4003 mm
  EXPECT_FLOAT_EQ(scan.range_max_m, 4.0f);
}

TEST(HokuyoDriver, StaleAfter100msExactlyThenRestarts) {
  Rig rig;
  rig.run(10);
  ASSERT_TRUE(rig.driver->fresh());
  rig.fake->paused = true;
  const std::int64_t last = rig.driver->last_scan_ns();
  rig.driver->poll(last + 100 * kMs);
  EXPECT_EQ(rig.driver->state(), HokuyoState::kStreaming);
  rig.driver->poll(last + 100 * kMs + 1);
  EXPECT_EQ(rig.driver->state(), HokuyoState::kStale);
  EXPECT_FALSE(rig.driver->fresh());
  EXPECT_EQ(rig.driver->counters().stale_events, 1u);
  EXPECT_EQ(rig.driver->counters().restarts, 1u);
  rig.t = last + 110 * kMs;
  rig.fake->step(rig.t);  // sees QT + MD again
  EXPECT_EQ(rig.fake->commands.size(), 5u);
  EXPECT_EQ(rig.fake->commands[3], "QT");
  rig.run(100);  // paused sensor: restarts every 500 ms (at +101 ms, ~+610 ms; next ~+1120 ms)
  EXPECT_EQ(rig.driver->counters().restarts, 2u);
  rig.fake->paused = false;
  rig.run(10);
  EXPECT_EQ(rig.driver->state(), HokuyoState::kStreaming);
}

TEST(HokuyoDriver, NoFirstScanWithinTheStartupTimeoutIsStale) {
  HokuyoOptions o;
  o.startup_timeout_ns = 300 * kMs;
  Rig rig(o);
  rig.fake->paused = true;
  rig.run(30);  // 0..290 ms
  EXPECT_EQ(rig.driver->state(), HokuyoState::kStarting);
  rig.run(2);
  EXPECT_EQ(rig.driver->state(), HokuyoState::kStale);
}

TEST(HokuyoDriver, GarbageAndBadChecksumsAreCountedAndSkipped) {
  Rig rig;
  rig.run(10);
  const auto scans_before = rig.driver->counters().scans;
  const int sent_before = rig.fake->scans_sent;
  rig.fake->inject_before_scan =
      "\x01\x02garbage line\nmore\xff\xfe\n" + std::string(300, 'x') + "\n";
  rig.run(3);
  rig.fake->corrupt_next_scan = true;
  rig.run(3);
  rig.fake->inject_before_scan = "MD0000108001000\n99b\n";  // a truncated reply
  rig.run(10);
  rig.driver->poll(rig.t);  // read the scan still in flight
  const HokuyoCounters& c = rig.driver->counters();
  EXPECT_EQ(c.garbage_lines, 2u);
  EXPECT_EQ(c.lines_too_long, 1u);
  EXPECT_GE(c.bad_checksums, 1u);
  EXPECT_TRUE(rig.driver->fresh());
  // Lost: the corrupted scan, and the scan right after the truncated reply (read as its body).
  const auto sent = static_cast<std::uint64_t>(rig.fake->scans_sent - sent_before);
  EXPECT_GE(c.scans - scans_before, sent - 2u);
  EXPECT_LT(c.scans - scans_before, sent);
  core::LaserScan scan;
  ASSERT_TRUE(rig.driver->take_scan(scan));
  EXPECT_FLOAT_EQ(scan.ranges_m[100], (1000 + 700) * 0.001f);
}

TEST(HokuyoDriver, SensorErrorStatusIsReportedAndRetried) {
  Rig rig;
  rig.run(10);
  rig.fake->scan_status = {'5', '0'};
  rig.run(3);
  EXPECT_EQ(rig.driver->state(), HokuyoState::kSensorError);
  EXPECT_EQ(rig.driver->counters().last_sensor_status, (StatusCode{'5', '0'}));
  EXPECT_FALSE(rig.driver->fresh());
  rig.run(60);
  EXPECT_GE(rig.driver->counters().restarts, 1u);
  rig.fake->scan_status = kStatusScan;
  rig.run(60);
  EXPECT_EQ(rig.driver->state(), HokuyoState::kStreaming);
}

TEST(HokuyoDriver, PpGeometryReplacesTheDefaults) {
  HokuyoOptions o;
  o.start_step = 44;
  o.end_step = 725;
  o.cluster = 3;
  Rig rig(o);
  rig.fake->pp = SensorParams{20, 5600, 1024, 44, 725, 384, 600};  // a URG-04LX
  rig.run(20);
  ASSERT_TRUE(rig.driver->fresh());
  EXPECT_EQ(rig.driver->params().ares, 1024);
  core::LaserScan scan;
  ASSERT_TRUE(rig.driver->take_scan(scan));
  EXPECT_EQ(scan.count, (725 - 44 + 1 + 2) / 3);
  const double step = 2.0 * std::numbers::pi / 1024;
  EXPECT_NEAR(scan.angle_min_rad, (44 - 384 + 1.0) * step, 1e-6);  // middle of steps 44..46
  EXPECT_NEAR(scan.angle_increment_rad, 3 * step, 1e-7);
  EXPECT_FLOAT_EQ(scan.range_max_m, 5.6f);
}

TEST(HokuyoDriver, StepsBeyondTheSensorAreClampedAfterPp) {
  Rig rig;                                                         // asks for 0..1080
  rig.fake->pp = SensorParams{20, 5600, 1024, 44, 725, 384, 600};  // a URG-04LX: 44..725
  rig.run(10);
  EXPECT_EQ(rig.driver->state(), HokuyoState::kSensorError);  // the first MD: "04"
  EXPECT_EQ(rig.driver->counters().last_sensor_status, (StatusCode{'0', '4'}));
  rig.run(60);
  ASSERT_TRUE(rig.driver->fresh()) << to_string(rig.driver->state());
  EXPECT_EQ(rig.fake->commands.back(), "MD0044072501000");
  core::LaserScan scan;
  ASSERT_TRUE(rig.driver->take_scan(scan));
  EXPECT_EQ(scan.count, 725 - 44 + 1);
}

TEST(HokuyoDriver, MeDeliversIntensities) {
  HokuyoOptions o;
  o.intensities = true;
  Rig rig(o);
  rig.run(10);
  EXPECT_EQ(rig.fake->commands.back(), "ME0000108001000");
  core::LaserScan scan;
  ASSERT_TRUE(rig.driver->take_scan(scan));
  EXPECT_EQ(rig.driver->intensities()[500], 500u);
}

TEST(HokuyoDriver, SensorClockUnwrapsAcross24Bits) {
  Rig rig;
  rig.run(10);
  const std::int64_t a = rig.driver->sensor_time_ms();
  const std::uint64_t n0 = rig.driver->counters().scans;
  rig.run(100);  // the fake's clock started 256 ms below the 24-bit wrap
  EXPECT_EQ(rig.driver->sensor_time_ms() - a,
            25 * static_cast<std::int64_t>(rig.driver->counters().scans - n0));
  EXPECT_GT(rig.driver->sensor_time_ms(), 0xFFFFFF);  // kept counting past 2^24
}

TEST(HokuyoDriver, OnlyTheNewestScanIsKeptAndDropsAreCounted) {
  Rig rig;
  rig.run(30);  // ~10 scans, none taken
  EXPECT_GE(rig.driver->counters().scans_dropped, 5u);
  core::LaserScan scan;
  EXPECT_TRUE(rig.driver->take_scan(scan));
  EXPECT_FALSE(rig.driver->take_scan(scan));
}

TEST(HokuyoDriver, PeerGoneIsDisconnectedAndReopenBacksOff) {
  Rig rig;
  rig.run(10);
  rig.device_end.reset();  // the sensor vanishes; a socketpair end cannot be re-opened
  rig.fake->s = nullptr;
  for (int i = 0; i < 300; ++i) {  // 3 s
    rig.driver->poll(rig.t);
    rig.t += 10 * kMs;
  }
  EXPECT_EQ(rig.driver->state(), HokuyoState::kDisconnected);
  EXPECT_FALSE(rig.driver->fresh());
  EXPECT_EQ(rig.driver->counters().disconnects, 1u);
  // Re-opens at +200, +600, +1400, +3000 ms → 3 within 3 s.
  EXPECT_EQ(rig.driver->counters().reopen_attempts, 3u);
  EXPECT_EQ(rig.driver->counters().reopen_failures, 3u);
}

TEST(HokuyoDriver, TcpSensorReconnectsAfterItDropsTheConnection) {
  const int lfd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(lfd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  ASSERT_EQ(::listen(lfd, 2), 0);
  socklen_t len = sizeof(a);
  ::getsockname(lfd, reinterpret_cast<sockaddr*>(&a), &len);
  auto tcp = open_tcp("127.0.0.1", ntohs(a.sin_port));
  ASSERT_TRUE(tcp.ok()) << tcp.error();
  HokuyoOptions o;
  o.reopen_backoff_min_ns = 50 * kMs;
  HokuyoDriver driver(**tcp, o);
  std::unique_ptr<FdStream> conn;
  std::unique_ptr<FakeUtm> fake;
  std::int64_t t = 0;
  auto cycle = [&] {
    if (!conn) {
      const int c = ::accept(lfd, nullptr, nullptr);
      if (c >= 0) {
        conn = FdStream::adopt(c, "tcp-device");
        fake = std::make_unique<FakeUtm>(conn.get());
      }
    }
    driver.poll(t);
    if (fake) fake->step(t);
    t += 10 * kMs;
    usleep(200);  // real sockets: let the loopback deliver
  };
  for (int i = 0; i < 30; ++i) cycle();
  ASSERT_TRUE(driver.fresh()) << to_string(driver.state());
  fake.reset();
  conn.reset();  // the sensor drops the connection
  for (int i = 0; i < 60; ++i) cycle();
  EXPECT_EQ(driver.counters().disconnects, 1u);
  EXPECT_GE(driver.counters().reopen_attempts, 1u);
  EXPECT_TRUE(driver.fresh()) << to_string(driver.state());
  ::close(lfd);
}

TEST(HokuyoDriver, PtyLoopbackUsesTheSerialPath) {
  auto pty = open_pty();
  if (!pty.ok()) GTEST_SKIP() << pty.error();
  auto serial = open_serial(pty->slave_path);
  ASSERT_TRUE(serial.ok()) << serial.error();
  HokuyoDriver driver(**serial, HokuyoOptions{});
  FakeUtm fake(pty->master.get());
  std::int64_t t = 0;
  for (int i = 0; i < 20; ++i) {
    driver.poll(t);
    fake.step(t);
    t += 10 * kMs;
  }
  EXPECT_TRUE(driver.fresh()) << to_string(driver.state());
  core::LaserScan scan;
  ASSERT_TRUE(driver.take_scan(scan));
  EXPECT_EQ(scan.count, 1081);
}

TEST(HokuyoDriverFuzz, ArbitraryBytesNeverCrashOrPublishABadScan) {
  std::mt19937 rng(99);
  for (int round = 0; round < 40; ++round) {
    Rig rig;
    rig.run(10);
    for (int i = 0; i < 50; ++i) {
      std::string junk(static_cast<std::size_t>(rng() % 600), '\0');
      for (char& c : junk) c = rng() % 3 == 0 ? '\n' : static_cast<char>(0x30 + rng() % 64);
      if (rng() % 2) rig.fake->inject_before_scan = junk;
      if (rng() % 5 == 0) rig.fake->corrupt_next_scan = true;
      rig.run(1);
      core::LaserScan scan;
      if (rig.driver->take_scan(scan)) {
        ASSERT_EQ(scan.count, 1081);
        for (int k = 0; k < scan.count; ++k) {
          const float r = scan.ranges_m[static_cast<std::size_t>(k)];
          ASSERT_TRUE(std::isnan(r) || (r >= scan.range_min_m && r <= scan.range_max_m));
        }
      }
    }
    rig.fake->inject_before_scan.clear();
    rig.run(20);
    EXPECT_TRUE(rig.driver->fresh()) << "round " << round;
  }
}

}  // namespace
}  // namespace incline::drivers::hokuyo
