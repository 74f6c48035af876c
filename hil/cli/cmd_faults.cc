// `rapr faults [DIR]`: the fault-injection matrix. Runs every scenario file of DIR (default
// scenes/faults/) in-process, as `rapr run` does, and prints one row per scenario: the fault, the
// reaction its scenario requires, what was measured (cycles to detection and to the safe state,
// platform travel and peak speed after the fault) and whether every assertion held.
// Exit codes (hil/exit_codes.h): 0 every scenario passed, 1 one failed, 2 bad input (a missing
// folder, a malformed scenario: the message names the file, the key and the line).
//
// `rapr faults --split inproc|dds|vcan [DIR] [--only NAME...]`: every scenario also runs split —
// `rapr plant` (a child process) and `rapr controller` (this process) over Cyclone DDS on loopback
// (dds) or vcan0..2 (vcan), or both as threads over in-process buses (inproc) — and the table
// compares the split run's fault metrics (hil/split/split_faults.h) and logs with the in-process
// run's: "equal" when every fault_* metric and every shared log column (sync_seen aside: the
// in-process run logs 1 on every tick) agree within --split-tolerance (default 0: the lockstep
// split is bitwise equal to the in-process run). Exit 1 when one differs or an in-process run
// fails its assertions.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "hil/cli/command_registry.h"
#include "hil/sim/runner.h"
#include "hil/split/log_compare.h"
#include "hil/split/split_faults.h"
#include "hil/split/split_run.h"

extern char** environ;

namespace rapr::cli {
namespace {

namespace fs = std::filesystem;

std::string Cycles(const std::map<std::string, double>& M, const char* key) {
  auto it = M.find(key);
  if (it == M.end() || !std::isfinite(it->second)) return "-";
  if (it->second < 0) return "never";
  char b[32];
  std::snprintf(b, sizeof b, "%.0f", it->second);
  return b;
}

std::string Mm(const std::map<std::string, double>& M, const char* key, double scale,
               const char* fmt) {
  auto it = M.find(key);
  if (it == M.end() || !std::isfinite(it->second)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, fmt, it->second * scale);
  return b;
}

// One scenario split (mode inproc | dds | vcan) into `dir`: "" or the error; the merged fault
// metrics and reaction.
std::string RunSplit(const sim::Scenario& sc, const std::string& mode, const std::string& dir,
                     std::map<std::string, double>* M, std::string* reaction) {
  split::SplitOptions o;
  o.scenario_file = sc.file;
  o.source_dir = SourceDir();
  o.out_dir = dir;
  o.quiet = true;
  split::SplitResult ctl;
  if (mode == "inproc") {
    ctl = split::RunInProcessPair(o);
    if (ctl.exit_code != 0) return "split pair: " + ctl.message;
  } else {
    // A partition of our own on DDS (other DDS users of this machine do not see our frames).
    const std::string part = "rapr-faults-" + std::to_string(::getpid()) + "-" + sc.name;
    for (int b = 0; b < 3; ++b)
      o.buses.push_back(mode == "dds" ? "dds:leg" + std::to_string(b) + "?partition=" + part
                                      : "socketcan:vcan" + std::to_string(b));
    std::vector<std::string> args = {"rapr", "plant", sc.file, "--out", dir, "--quiet"};
    for (const auto& b : o.buses) args.insert(args.end(), {"--bus", b});
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t plant = 0;
    // The plant's summary lines stay out of the table (its errors go to stderr).
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    const int sp = ::posix_spawn(&plant, "/proc/self/exe", &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (sp != 0) return "cannot start `rapr plant`";
    ctl = split::RunController(o);
    int status = 0;
    ::waitpid(plant, &status, 0);
    const int prc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (ctl.exit_code != 0 || prc != 0)
      return "split over " + mode + ": controller exit " + std::to_string(ctl.exit_code) + " (" +
             ctl.message + "), plant exit " + std::to_string(prc);
  }
  return split::MergeSplitFaultMetrics(dir, M, reaction);
}

std::string Pair(const std::map<std::string, double>& a, const std::map<std::string, double>& b,
                 const char* key, double scale, const char* fmt) {
  auto one = [&](const std::map<std::string, double>& M) {
    return fmt ? Mm(M, key, scale, fmt) : Cycles(M, key);
  };
  return one(a) + " / " + one(b);
}

CommandRegistrar reg(22, [](CLI::App& app, int* exit_code) {
  auto* sub = app.add_subcommand(
      "faults",
      "Run the fault-injection matrix (every scenario of DIR, default scenes/faults) and print "
      "fault x expected reaction x measured x pass");
  auto dir = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto verbose = std::make_shared<bool>(false);
  sub->add_option("dir", *dir,
                  "Folder of fault scenarios (default: the source tree's scenes/faults)");
  sub->add_option("--out", *out,
                  "Also write each run's log, metrics.json and report.md to OUT/NAME");
  sub->add_flag("--verbose", *verbose, "Print every failed assertion's value and bounds");
  auto split_mode = std::make_shared<std::string>();
  auto split_tol = std::make_shared<double>(0.0);
  auto only = std::make_shared<std::vector<std::string>>();
  sub->add_option("--split", *split_mode,
                  "Also run each scenario split (rapr plant + rapr controller) over inproc "
                  "(threads), dds (two processes, Cyclone DDS on loopback) or vcan (vcan0..2) and "
                  "compare its fault metrics and logs with the in-process run")
      ->check(CLI::IsMember({"inproc", "dds", "vcan"}));
  sub->add_option("--split-tolerance", *split_tol,
                  "--split: the largest |split - in-process| accepted on a fault metric or a log "
                  "column (default 0: bitwise equal)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sub->add_option("--only", *only, "Run only these scenarios (file names without .yaml)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  sub->callback([=]() {
    const fs::path d = dir->empty() ? fs::path(SourceDir()) / "scenes/faults" : fs::path(*dir);
    std::error_code ec;
    if (!fs::is_directory(d, ec))
      throw Exit{kExitBadInput, d.string() + ": not a folder of fault scenarios"};
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(d, ec))
      if (e.path().extension() == ".yaml" &&
          (only->empty() ||
           std::find(only->begin(), only->end(), e.path().stem().string()) != only->end()))
        files.push_back(e.path());
    std::sort(files.begin(), files.end());
    if (files.empty())
      throw Exit{kExitBadInput,
                 d.string() + (only->empty() ? ": no *.yaml scenario in it"
                                             : ": none of the --only scenarios is in it")};
    // Every file is validated before anything runs.
    std::vector<sim::Scenario> scs;
    for (const fs::path& f : files) {
      try {
        scs.push_back(sim::LoadScenario(f.string(), SourceDir()));
      } catch (const sim::ScenarioError& e) {
        throw Exit{kExitBadInput, e.what()};
      }
      if (scs.back().faults.empty())
        throw Exit{kExitBadInput, f.string() + ": key 'faults': a fault scenario lists no fault"};
    }
    if (!split_mode->empty()) {
      if (*split_mode == "dds" && !std::getenv("CYCLONEDDS_URI")) {
        const std::string xml = SourceDir() + "/hil/bus/cyclonedds-loopback.xml";
        if (fs::exists(xml)) ::setenv("CYCLONEDDS_URI", ("file://" + xml).c_str(), 1);
      }
      const bool temp = out->empty();
      const fs::path root =
          temp ? fs::temp_directory_path() / ("rapr-faults-split-" + std::to_string(::getpid()))
               : fs::path(*out);
      std::cout << "| scenario | fault | detect split / in-process | safe split / in-process "
                   "| travel 100 ms split / in-process (mm) | peak speed split / in-process "
                   "(m/s) | what reacted (split) | logs max diff | in-process pass | split = "
                   "in-process |\n"
                << "|---|---|---|---|---|---|---|---|---|---|\n";
      int bad = 0;
      std::ostringstream details;
      for (const sim::Scenario& sc : scs) {
        const fs::path dir = root / sc.name;
        fs::create_directories(dir / "split", ec);
        sim::RunOptions opt;
        opt.progress = false;
        opt.out_dir = (dir / "inprocess").string();
        opt.log_precision = sim::LogPrecision::kExact;
        sim::RunResult r = sim::RunScenario(sc, opt);
        const bool pass = r.error.empty() && r.completed && r.assertions_hold;
        std::map<std::string, double> S;
        std::string reaction;
        std::string err = RunSplit(sc, *split_mode, (dir / "split").string(), &S, &reaction);
        double worst = 0;
        std::string worst_what;
        if (err.empty()) {
          for (const auto& [k, v] : S) {
            auto it = r.metrics.find(k);
            const double diff = it == r.metrics.end() ? INFINITY : std::abs(v - it->second);
            if (diff > worst || (worst_what.empty() && !(diff <= 0))) {
              worst = diff;
              worst_what = k;
            }
          }
          for (const char* f : {"plant.csv", "controller.csv"}) {
            const split::LogComparison c = split::CompareLogs(
                opt.out_dir + "/log.csv", (dir / "split" / f).string(), 0.0, true, {"sync_seen"});
            if (!c.error.empty()) {
              err = c.error;
              break;
            }
            if (c.max_abs_diff > worst || (worst_what.empty() && c.max_abs_diff > 0)) {
              worst = c.max_abs_diff;
              worst_what = std::string(f) + ": " + c.worst;
            }
          }
        }
        const bool equal = err.empty() && worst <= *split_tol;
        bad += !equal || !pass;
        std::string fault;
        for (const sim::FaultSpec& f : sc.faults)
          fault += (fault.empty() ? "" : " + ") + f.kind_name;
        char wb[32];
        std::snprintf(wb, sizeof wb, "%.3g", worst);
        std::cout << "| " << sc.name << " | " << fault << " | "
                  << Pair(S, r.metrics, "fault_detect_cycles", 1, nullptr) << " | "
                  << Pair(S, r.metrics, "fault_safe_cycles", 1, nullptr) << " | "
                  << Pair(S, r.metrics, "fault_travel_100ms_m", 1e3, "%.2f") << " | "
                  << Pair(S, r.metrics, "fault_peak_speed_mps", 1, "%.3f") << " | "
                  << (!err.empty()       ? "-"
                      : reaction.empty() ? "nothing (rode through)"
                                         : reaction)
                  << " | " << (err.empty() ? wb : "-") << " | " << (pass ? "pass" : "**FAIL**")
                  << " | " << (equal ? "equal" : "**DIFFERENT**") << " |\n";
        std::cout.flush();
        if (!err.empty())
          details << sc.name << ": " << err << "\n";
        else if (!equal)
          details << sc.name << ": largest difference " << wb << " (" << worst_what << ")\n";
      }
      std::cout << "\n"
                << scs.size() - bad << " of " << scs.size() << " fault scenarios equal split over "
                << *split_mode << " and in-process (and pass in-process)\n";
      if (!details.str().empty()) std::cout << details.str();
      if (temp) fs::remove_all(root, ec);
      *exit_code = bad ? kExitFailed : kExitOk;
      return;
    }
    std::cout << "| scenario | fault | expected reaction | detect (cycles) | safe state (cycles) "
                 "| travel 100 ms / all (mm) | peak speed (m/s) | what reacted | pass |\n"
              << "|---|---|---|---|---|---|---|---|---|\n";
    int failed = 0;
    std::ostringstream details;
    for (const sim::Scenario& sc : scs) {
      sim::RunOptions opt;
      opt.progress = false;
      opt.write_log = !out->empty();
      if (opt.write_log) opt.out_dir = (fs::path(*out) / sc.name).string();
      sim::RunResult r = sim::RunScenario(sc, opt);
      const bool pass = r.error.empty() && r.completed && r.assertions_hold;
      failed += !pass;
      std::string fault, expect;
      for (const sim::FaultSpec& f : sc.faults) {
        fault += (fault.empty() ? "" : " + ") + f.kind_name;
        if (!f.expect.empty()) expect += (expect.empty() ? "" : "; ") + f.expect;
      }
      const auto& M = r.metrics;
      std::cout << "| " << sc.name << " | " << fault << " | " << expect << " | "
                << Cycles(M, "fault_detect_cycles") << " | " << Cycles(M, "fault_safe_cycles")
                << " | " << Mm(M, "fault_travel_100ms_m", 1e3, "%.2f") << " / "
                << Mm(M, "fault_travel_m", 1e3, "%.1f") << " | "
                << Mm(M, "fault_peak_speed_mps", 1.0, "%.3f") << " | "
                << (r.fault_reaction.empty() ? "nothing (rode through)" : r.fault_reaction) << " | "
                << (pass ? "pass" : "**FAIL**") << " |\n";
      std::cout.flush();
      if (!pass) {
        details << sc.name << " (" << sc.file << "):";
        if (!r.error.empty()) details << " error: " << r.error;
        for (const auto& c : r.checks)
          if (!c.pass)
            details << " " << c.metric << " = " << c.value << " not in [" << c.min << ", " << c.max
                    << "];";
        details << "\n";
      } else if (*verbose) {
        details << sc.name << ":";
        for (const auto& c : r.checks) details << " " << c.metric << " = " << c.value << ";";
        details << "\n";
      }
    }
    std::cout << "\n" << scs.size() - failed << " of " << scs.size() << " fault scenarios pass\n";
    if (!details.str().empty()) std::cout << details.str();
    *exit_code = failed ? kExitFailed : kExitOk;
  });
});

}  // namespace
}  // namespace rapr::cli
