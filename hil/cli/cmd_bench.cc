// `rapr bench [NAME...]`: runs the registered benchmarks (all of them when no name is given).
#include <iostream>

#include "hil/cli/cmd_bench_options.h"
#include "hil/cli/command_registry.h"

namespace rapr::cli {
namespace {

CommandRegistrar reg(100, [](CLI::App& app, int* exit_code) {
  auto* sub =
      app.add_subcommand("bench", "Run benchmarks (all when no name is given) and print figures");
  auto names = std::make_shared<std::vector<std::string>>();
  auto scale = std::make_shared<int>(1);
  auto list = std::make_shared<bool>(false);
  sub->add_option("names", *names, "Benchmarks to run");
  sub->add_option("--scale", *scale, "Multiply repetitions by this factor")
      ->check(CLI::PositiveNumber);
  sub->add_flag("--list", *list, "List the benchmarks");
  BenchOptions& bo = GetBenchOptions();
  sub->add_option("--drives", bo.drives,
                  "bench hil: all, ideal, canopen (as `drives: canopen` runs) or scene (the plant "
                  "formulations only)")
      ->check(CLI::IsMember({"all", "ideal", "canopen", "scene"}))
      ->capture_default_str();
  sub->add_flag("--dds", bo.dds,
                "bench realtime: also the split pair as two processes over Cyclone DDS (loopback)");
  sub->callback([=]() {
    auto& benches = Benches();
    if (*list) {
      for (auto& b : benches) std::cout << b.name << "\t" << b.help << "\n";
      *exit_code = kExitOk;
      return;
    }
    for (auto& n : *names) {
      bool found = false;
      for (auto& b : benches) found |= (b.name == n);
      if (!found)
        throw Exit{kExitBadInput, "bench: no benchmark named '" + n + "' (see rapr bench --list)"};
    }
    int worst = kExitOk;
    for (auto& b : benches) {
      if (!names->empty() && std::find(names->begin(), names->end(), b.name) == names->end())
        continue;
      std::cout << "== bench " << b.name << ": " << b.help << "\n";
      int rc = b.fn(*scale);
      worst = std::max(worst, rc);
    }
    *exit_code = worst;
  });
});

}  // namespace
}  // namespace rapr::cli
