// `rapr`: the rapr-bench command line. Subcommands live in cmd_*.cc files and register themselves.
#include <algorithm>
#include <cstdio>
#include <iostream>

#include "hil/cli/command_registry.h"

int main(int argc, char** argv) {
  using namespace rapr::cli;
  CLI::App app{"rapr-bench: hardware-in-the-loop test bench for the RAPR parallel robot"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("rapr-bench ") + RAPR_VERSION_STR);
  int exit_code = kExitOk;
  auto& cmds = Commands();
  std::stable_sort(cmds.begin(), cmds.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [order, setup] : cmds) setup(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  } catch (const Exit& e) {
    if (!e.message.empty()) std::cerr << "rapr: " << e.message << "\n";
    return e.code;
  } catch (const std::exception& e) {
    std::cerr << "rapr: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
  std::fflush(stdout);
  return exit_code;
}
