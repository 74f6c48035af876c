// Subcommands of the `rapr` executable register themselves here, one file (cmd_*.cc) per family, so
// that the families (model, drives, transports, scenarios, ...) can grow without touching main.cc.
#pragma once

#include <CLI/CLI.hpp>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "hil/exit_codes.h"

namespace rapr::cli {

/// Exit codes of `rapr`: hil/exit_codes.h.
using ::rapr::ExitCode;
using ::rapr::kExitBadInput;
using ::rapr::kExitFailed;
using ::rapr::kExitInternal;
using ::rapr::kExitInterrupted;
using ::rapr::kExitOk;
using ::rapr::kExitPeerLost;

/// A CLI check that a number is finite (CLI::Range and CLI::PositiveNumber let "nan" through).
inline const CLI::Validator kFiniteNumber(
    [](std::string& s) {
      double v = 0;
      return CLI::detail::lexical_cast(s, v) && std::isfinite(v) ? std::string()
                                                                 : "not a finite number: " + s;
    },
    "FINITE");

/// Thrown by a subcommand's callback to end `rapr` with `code` after printing `message` to stderr.
struct Exit {
  int code;
  std::string message;
};

/// Adds one subcommand to `app`; its callback must set `*exit_code`.
using CommandSetup = std::function<void(CLI::App& app, int* exit_code)>;

/// Registers a subcommand family; call from a static object in a cmd_*.cc file.
struct CommandRegistrar {
  CommandRegistrar(int order, CommandSetup setup);
};
std::vector<std::pair<int, CommandSetup>>& Commands();

/// A benchmark: runs, prints its figures to stdout, returns an exit code.
using BenchFn = std::function<int(int repetitions_scale)>;
struct BenchRegistrar {
  BenchRegistrar(std::string name, std::string help, BenchFn fn);
};
struct BenchEntry {
  std::string name, help;
  BenchFn fn;
};
std::vector<BenchEntry>& Benches();

/// The robot file used when --robot is not given: $RAPR_ROBOT, else the source tree's
/// scenes/robot/rapr9.yaml (compiled in), else ./scenes/robot/rapr9.yaml.
std::string DefaultRobotPath();
/// The source tree's root (compiled in), for scenes and scenarios.
std::string SourceDir();

}  // namespace rapr::cli
