// `rapr run SCENARIO.yaml [--out DIR]`: one scenario headless, in lockstep, as fast as possible.
// Exit codes (hil/exit_codes.h): 0 the assertions held, 1 some failed (or the run faulted), 2 bad
// input, 3 the log could not be written, 130 interrupted.
#include <csignal>
#include <iomanip>
#include <iostream>

#include "hil/cli/command_registry.h"
#include "hil/render/report.h"
#include "hil/sim/runner.h"

namespace rapr::cli {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop.store(true); }

CommandRegistrar reg(20, [](CLI::App& app, int* exit_code) {
  auto* sub =
      app.add_subcommand("run", "Run a HIL scenario headless (lockstep) and check its assertions");
  auto file = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  auto list = std::make_shared<bool>(false);
  auto realtime = std::make_shared<bool>(false);
  auto report = std::make_shared<bool>(false), video = std::make_shared<bool>(false);
  auto junit = std::make_shared<std::string>();
  auto plant_robot = std::make_shared<std::string>();
  auto log_every = std::make_shared<int>(1), qpos_every = std::make_shared<int>(0);
  auto log_format = std::make_shared<std::string>("csv");
  auto log_exact = std::make_shared<bool>(false);
  sub->add_option("scenario", *file, "Scenario file (scenes/scenarios/*.yaml)");
  sub->add_option("--out", *out, "Output folder (default runs/<scenario name>)");
  sub->add_flag("--quiet", *quiet, "No progress output");
  sub->add_flag("--list-metrics", *list, "List the metric names assertions can use");
  sub->add_flag("--realtime", *realtime,
                "Pace the ticks to absolute 2 kHz wall-clock deadlines (SCHED_FIFO, mlockall when "
                "permitted) and report jitter, deadline misses and tick latency");
  sub->add_flag("--report", *report, "Also write DIR/report.html (rapr report)");
  sub->add_flag("--video", *video, "Also write DIR/run.mp4 through ffmpeg (implies --report)");
  sub->add_option("--junit", *junit, "Also write the assertions as JUnit XML to FILE");
  sub->add_option("--plant-robot", *plant_robot,
                  "The plant's robot file (an as-built robot): the MuJoCo plant is generated from "
                  "it; the controller keeps the scenario's");
  sub->add_option("--log-every", *log_every,
                  "Write every N-th tick to the log (the metrics see every tick)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--log-format", *log_format,
                  "csv, or csv.zst (zstd-compressed CSV: pandas reads it as is)")
      ->check(CLI::IsMember({"csv", "csv.zst"}))
      ->capture_default_str();
  sub->add_flag(
      "--log-exact", *log_exact,
      "Exact (round-trip) numbers in the log instead of 4-9 significant digits per column");
  sub->add_option("--log-qpos-every", *qpos_every,
                  "Also log MuJoCo's full qpos every N ticks (qpos.csv, for replay in a renderer)")
      ->check(CLI::NonNegativeNumber);
  sub->callback([=]() {
    if (*list) {
      for (const auto& m : sim::KnownMetrics()) std::cout << m << "\n";
      *exit_code = kExitOk;
      return;
    }
    if (file->empty())
      throw Exit{kExitBadInput, "run: a scenario file is required (see rapr run --help)"};
    sim::Scenario sc;
    try {
      sc = sim::LoadScenario(*file, SourceDir());
      if (!plant_robot->empty()) sim::SetPlantRobotFile(&sc, *plant_robot, SourceDir());
    } catch (const sim::ScenarioError& e) {
      throw Exit{kExitBadInput, e.what()};
    }
    sim::RunOptions opt;
    opt.log_every_n_ticks = *log_every;
    opt.log_zstd = *log_format == "csv.zst";
    opt.log_precision = *log_exact ? sim::LogPrecision::kExact : sim::LogPrecision::kCompact;
    opt.log_qpos_every_n_ticks = *qpos_every;
    opt.out_dir = out->empty() ? "runs/" + sc.name : *out;
    opt.progress = !*quiet;
    opt.stop = &g_stop;
    opt.realtime = *realtime;
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    sim::RunResult r = sim::RunScenario(sc, opt);
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    if (!r.log_error.empty() && r.ticks == 0) throw Exit{kExitInternal, r.log_error};
    if (!r.error.empty() && r.ticks == 0) throw Exit{kExitBadInput, r.error};
    std::cout << "scenario " << sc.name << ": " << r.ticks << " ticks, " << std::fixed
              << std::setprecision(3) << r.sim_time_s << " s simulated in " << r.wall_time_s
              << " s (real-time factor " << std::setprecision(1)
              << (r.wall_time_s > 0 ? r.sim_time_s / r.wall_time_s : 0) << ")\n";
    std::cout << std::defaultfloat << std::setprecision(5);
    for (const auto& [k, v] : r.metrics)
      std::cout << "  " << std::left << std::setw(34) << k << v << "\n";
    for (const auto& c : r.checks)
      std::cout << "  assert " << std::left << std::setw(34) << c.metric << c.value << " in ["
                << c.min << ", " << c.max << "]  " << (c.pass ? "ok" : "FAILED") << "\n";
    if (*realtime) std::cout << r.realtime.Format();
    if (!r.log_path.empty())
      std::cout << "log: " << r.log_path << "\nmetrics: " << r.metrics_path << "\n";
    if (r.interrupted) {
      std::cerr << "rapr: interrupted at t = " << r.sim_time_s
                << " s; the log is complete up to tick " << r.ticks << ": " << r.log_path << "\n";
      *exit_code = kExitInterrupted;
      return;
    }
    if (!r.log_error.empty()) {
      std::cerr << "rapr: " << r.log_error << "\n";
      *exit_code = kExitInternal;
      return;
    }
    if (!r.error.empty()) {
      std::cerr << "rapr: " << r.error << "\n";
      *exit_code = kExitFailed;
      return;
    }
    std::cout << (r.assertions_hold ? "assertions hold" : "ASSERTIONS FAILED") << "\n";
    *exit_code = r.assertions_hold ? kExitOk : kExitFailed;
    if (*report || *video || !junit->empty()) {  // hil/render; its failure is an environment error
      int rc =
          render::ReportCommand(opt.out_dir, "", SourceDir(), *junit, *report || *video, *video);
      if (rc != 0 && *exit_code == kExitOk) *exit_code = rc;
    }
  });
});

}  // namespace
}  // namespace rapr::cli
