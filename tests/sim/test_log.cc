// The one log schema: LogWriter -> ReadLog round trips (plain and zstd, exact and compact),
// decimation, the qpos log, a crash-truncated log, a full disk, and the reader's errors.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "hil/sim/log_reader.h"
#include "hil/sim/log_writer.h"

namespace {

namespace fs = std::filesystem;
using namespace rapr::sim;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinRel;

const std::array<std::string, 9> kJoints = {"q11", "q12", "q13", "q21", "q22",
                                            "q23", "q31", "q32", "q33"};

std::string Tmp(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("rapr-sim-log-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return (d / name).string();
}

TickRow Row(uint64_t tick) {
  TickRow r;
  r.tick = tick;
  r.time_s = (tick - 1) * 5e-4;
  r.phase = static_cast<uint32_t>(tick / 100);
  r.mode = 1;
  r.controller_flags = 5;
  r.drive_fault_mask = tick % 2;
  r.saturation_scale = 1.0 / 3.0;
  for (int k = 0; k < 9; ++k) {
    r.q_meas_rad[k] = 0.1 * k + 1e-7 * tick + M_PI / 1e5;
    r.qdot_est_rad_per_s[k] = std::sin(0.001 * tick + k);
    r.q_true_rad[k] = r.q_meas_rad[k] + 1.234567890123e-7;
    r.tau_cmd_Nm[k] = std::cos(0.01 * tick * k) / 7.0;
    r.tau_applied_Nm[k] = -r.tau_cmd_Nm[k];
  }
  r.pose_est = rapr::robot::Pose::FromQuaternion(rapr::robot::Vector3d(0.01, -0.02, 0.52),
                                                 Eigen::Vector4d(0.9, 0.1, -0.2, 0.3));
  r.pose_true = r.pose_est;
  r.pose_target.p_WP_W.z() = 0.5 + 1e-5 * tick;
  r.ft_force_N = rapr::robot::Vector3d(1.0 / 3, 2, -7.123456789);
  r.op_force_N.x() = std::nan("");
  r.closure_violation_m = 1.2345678e-7;
  r.master_state = 2;
  r.all_fresh = true;
  r.drive_state_fault_mask = 0x1FF;
  r.sync_seen = true;
  return r;
}

void Write(const std::string& path, LogWriterOptions o, int rows) {
  LogWriter w;
  std::string e;
  REQUIRE(w.Open(path, kJoints, o, &e));
  for (int t = 1; t <= rows; ++t) w.Write(Row(t));
  REQUIRE(w.Close());
}

}  // namespace

TEST_CASE("log: exact logs read back bitwise, plain and zstd, every column named with its unit",
          "[log]") {
  for (const char* name : {"exact.csv", "exact.csv.zst"}) {
    const std::string p = Tmp(name);
    LogWriterOptions o;
    o.precision = LogPrecision::kExact;
    Write(p, o, 500);
    const LogTable t = ReadLog(p);
    INFO(name);
    REQUIRE(t.rows() == 500);
    CHECK(t.names == LogColumnNames(kJoints, LogSides::kAll));
    CHECK(t.has("tau_applied_q33_Nm"));
    CHECK(t.has("qdot_est_q21_rad_per_s"));
    CHECK(t.has("p_true_qw"));
    for (int i = 0; i < 500; ++i) {
      const TickRow r = Row(i + 1);
      CHECK(t.col("tick")[i] == static_cast<double>(r.tick));
      CHECK(t.col("time_s")[i] == r.time_s);
      CHECK(t.col("q_meas_q23_rad")[i] == r.q_meas_rad[5]);
      CHECK(t.col("tau_cmd_q32_Nm")[i] == r.tau_cmd_Nm[7]);
      CHECK(t.col("p_est_qx")[i] == r.pose_est.quaternion_wxyz()[1]);
      CHECK(t.col("ft_fz_N")[i] == r.ft_force_N.z());
      CHECK(std::isnan(t.col("op_fx_N")[i]));
      CHECK(t.col("drive_state_fault_mask")[i] == 511);
    }
    CHECK_THROWS_WITH(t.col("p_est_qx_m"), Contains(p) && Contains("no column 'p_est_qx_m'"));
  }
}

TEST_CASE("log: compact logs keep the per-column digits, zstd is smaller, sides select columns",
          "[log]") {
  LogWriterOptions o;  // compact
  Write(Tmp("compact.csv"), o, 400);
  Write(Tmp("compact.csv.zst"), o, 400);
  const LogTable a = ReadLog(Tmp("compact.csv")), b = ReadLog(Tmp("compact.csv.zst"));
  REQUIRE(a.rows() == 400);
  // Same text inside (NaN == NaN here: op_fx_N is a NaN column).
  REQUIRE(a.columns.size() == b.columns.size());
  for (size_t j = 0; j < a.columns.size(); ++j)
    for (size_t i = 0; i < a.rows(); ++i)
      REQUIRE((a.columns[j][i] == b.columns[j][i] ||
               (std::isnan(a.columns[j][i]) && std::isnan(b.columns[j][i]))));
  CHECK(fs::file_size(Tmp("compact.csv.zst")) * 3 < fs::file_size(Tmp("compact.csv")));
  const TickRow r = Row(17);
  CHECK_THAT(a.col("tau_cmd_q22_Nm")[16], WithinRel(r.tau_cmd_Nm[4], 1e-6));  // 7 digits
  CHECK(a.col("tau_cmd_q22_Nm")[16] != r.tau_cmd_Nm[4]);
  CHECK_THAT(a.col("q_meas_q22_rad")[16], WithinRel(r.q_meas_rad[4], 1e-8));  // 9 digits
  // Split logs: each side its columns, identity in both.
  const auto pl = LogColumnNames(kJoints, LogSides::kPlant);
  const auto ct = LogColumnNames(kJoints, LogSides::kController);
  auto has = [](const std::vector<std::string>& v, const char* n) {
    return std::find(v.begin(), v.end(), n) != v.end();
  };
  CHECK(has(pl, "tick"));
  CHECK(has(ct, "tick"));
  CHECK(has(pl, "q_true_q11_rad"));
  CHECK_FALSE(has(ct, "q_true_q11_rad"));
  CHECK(has(ct, "q_meas_q11_rad"));
  CHECK_FALSE(has(pl, "q_meas_q11_rad"));
  CHECK(pl.size() + ct.size() == LogColumnNames(kJoints, LogSides::kAll).size() + 3);
}

TEST_CASE("log: decimation writes ticks 1, 1 + n, ..., the qpos log round-trips", "[log]") {
  LogWriterOptions o;
  o.every_n_ticks = 7;
  Write(Tmp("every7.csv"), o, 100);
  const LogTable t = ReadLog(Tmp("every7.csv"));
  REQUIRE(t.rows() == 15);  // 1, 8, ..., 99
  for (size_t i = 0; i < t.rows(); ++i) CHECK(t.col("tick")[i] == 1 + 7.0 * i);
  QposWriter q;
  std::string e;
  REQUIRE(q.Open(Tmp("qpos.csv.zst"), 4, 3, &e));
  const double qpos[4] = {0.1, -2.0 / 3, 1e-300, M_PI};
  for (uint64_t k = 1; k <= 10; ++k) q.Write(k, k * 5e-4, qpos);
  REQUIRE(q.Close());
  const LogTable qt = ReadLog(Tmp("qpos.csv.zst"));
  REQUIRE(qt.rows() == 4);  // 1, 4, 7, 10
  CHECK(qt.names ==
        std::vector<std::string>{"tick", "time_s", "qpos_0", "qpos_1", "qpos_2", "qpos_3"});
  CHECK(qt.col("qpos_1")[2] == -2.0 / 3);
  CHECK(qt.col("qpos_2")[0] == 1e-300);
  CHECK(qt.col("tick")[3] == 10);
  LogWriter w;
  CHECK_FALSE(w.Open(Tmp("bad.csv"), kJoints,
                     LogWriterOptions{LogSides::kAll, LogPrecision::kExact, 0, 200}, &e));
  CHECK_THAT(e, Contains("must be >= 1"));
}

TEST_CASE("log: a log cut short (a crash, kill -9) reads up to its last whole row or block",
          "[log]") {
  for (const char* name : {"cut.csv", "cut.csv.zst"}) {
    INFO(name);
    const std::string p = Tmp(name);
    LogWriterOptions o;
    o.flush_rows = 100;
    Write(p, o, 1000);
    const auto size = fs::file_size(p);
    // Keep 60 % of the bytes, as if the process died while the next flush was being written.
    fs::resize_file(p, size * 6 / 10);
    const LogTable t = ReadLog(p);
    CHECK(t.rows() >= 400);
    CHECK(t.rows() < 1000);
    for (size_t i = 0; i < t.rows(); ++i) REQUIRE(t.col("tick")[i] == i + 1.0);
  }
}

TEST_CASE("log: a full disk is reported with the rows written so far, never a crash", "[log]") {
  CsvSink s;
  std::string e;
  REQUIRE(s.Open("/dev/full", {"a", "b"}, 64, 2, &e) == false);  // the header's flush fails
  CHECK_THAT(e, Contains("/dev/full") && Contains("write failed"));
  LogWriter w;
  LogWriterOptions o;
  o.flush_rows = 10;
  CHECK_FALSE(w.Open("/dev/full", kJoints, o, &e));
  CHECK_THAT(e, Contains("No space left"));
}

TEST_CASE("log reader: errors name the file, the line and the column", "[log]") {
  auto put = [](const std::string& name, const std::string& text) {
    std::ofstream(Tmp(name)) << text;
    return Tmp(name);
  };
  CHECK_THROWS_WITH(ReadLog(Tmp("nonexistent.csv")),
                    Contains("nonexistent.csv") && Contains("cannot read"));
  CHECK_THROWS_WITH(ReadLog(put("empty.csv", "")), Contains("empty.csv:1: empty file"));
  CHECK_THROWS_WITH(ReadLog(put("word.csv", "tick,tau_Nm\n1,0.5\n2,abc\n")),
                    Contains("word.csv:3: column 'tau_Nm': 'abc' is not a number"));
  CHECK_THROWS_WITH(ReadLog(put("short.csv", "tick,a,b\n1,2,3\n2,3\n")),
                    Contains("short.csv:3: 2 cells, the header has 3"));
  CHECK_THROWS_WITH(ReadLog(put("long.csv", "tick,a\n1,2,3\n")),
                    Contains("long.csv:2: more cells than the header's 2"));
  CHECK_THROWS_WITH(ReadLog(put("twice.csv", "tick,a,a\n")), Contains("column 'a' twice"));
  CHECK_THROWS_WITH(ReadLog(put("blank.csv", "tick,,a\n")), Contains("empty column name"));
  CHECK_THROWS_WITH(ReadLog(put("bad.csv.zst", "this is not zstd\n")),
                    Contains("bad.csv.zst: corrupt zstd stream"));
  const LogTable nan = ReadLog(put("nan.csv", "tick,a\n1,nan\n2,-inf\n"));
  CHECK(std::isnan(nan.col("a")[0]));
  CHECK(std::isinf(nan.col("a")[1]));
}
