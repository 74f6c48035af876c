#include "hil/cli/command_registry.h"

#include <cstdlib>
#include <filesystem>

namespace rapr::cli {

std::vector<std::pair<int, CommandSetup>>& Commands() {
  static std::vector<std::pair<int, CommandSetup>> commands;
  return commands;
}

CommandRegistrar::CommandRegistrar(int order, CommandSetup setup) {
  Commands().emplace_back(order, std::move(setup));
}

std::vector<BenchEntry>& Benches() {
  static std::vector<BenchEntry> benches;
  return benches;
}

BenchRegistrar::BenchRegistrar(std::string name, std::string help, BenchFn fn) {
  Benches().push_back({std::move(name), std::move(help), std::move(fn)});
}

std::string SourceDir() {
  if (const char* env = std::getenv("RAPR_SOURCE_DIR")) return env;
  return RAPR_SOURCE_DIR_STR;
}

std::string DefaultRobotPath() {
  if (const char* env = std::getenv("RAPR_ROBOT")) return env;
  std::filesystem::path p = std::filesystem::path(SourceDir()) / "scenes/robot/rapr9.yaml";
  if (std::filesystem::exists(p)) return p.string();
  return "scenes/robot/rapr9.yaml";
}

}  // namespace rapr::cli
