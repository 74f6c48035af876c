// `rapr faults [DIR]`: the fault-injection matrix. Runs every scenario file of DIR (default
// scenes/faults/) in-process, as `rapr run` does, and prints one row per scenario: the fault, the
// reaction its scenario requires, what was measured (cycles to detection and to the safe state,
// platform travel and peak speed after the fault) and whether every assertion held.
// Exit codes (hil/exit_codes.h): 0 every scenario passed, 1 one failed, 2 bad input (a missing
// folder, a malformed scenario: the message names the file, the key and the line).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "hil/cli/command_registry.h"
#include "hil/sim/runner.h"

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
  sub->callback([=]() {
    const fs::path d = dir->empty() ? fs::path(SourceDir()) / "scenes/faults" : fs::path(*dir);
    std::error_code ec;
    if (!fs::is_directory(d, ec))
      throw Exit{kExitBadInput, d.string() + ": not a folder of fault scenarios"};
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(d, ec))
      if (e.path().extension() == ".yaml") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    if (files.empty()) throw Exit{kExitBadInput, d.string() + ": no *.yaml scenario in it"};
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
