// `rapr sweep SPEC.yaml [options]`: Monte Carlo robustness sweeps on Dask distributed. A thin exec
// of the Python driver scripts/rapr-sweep (hil/sweep/); every argument is passed through, and the
// driver runs this executable (RAPR_BIN) for each sample. Exit codes are the driver's: 0 done, 2 a
// bad sweep file or option, 3 the environment (no python3, no Dask).
#include <unistd.h>

#include <cstdlib>

#include <filesystem>
#include <string>
#include <vector>

#include "hil/cli/command_registry.h"

namespace rapr::cli {
namespace {

CommandRegistrar reg(90, [](CLI::App& app, int* exit_code) {
  auto* sub = app.add_subcommand(
      "sweep",
      "Monte Carlo robustness sweep of a scenario on Dask (scripts/rapr-sweep; --help lists its "
      "options)");
  sub->prefix_command();
  sub->set_help_flag();  // --help goes to the driver
  sub->callback([sub, exit_code]() {
    namespace fs = std::filesystem;
    const std::string script = (fs::path(SourceDir()) / "scripts/rapr-sweep").string();
    if (!fs::exists(script)) throw Exit{kExitInternal, "sweep: driver not found: " + script};
    std::error_code ec;
    const std::string self = fs::read_symlink("/proc/self/exe", ec).string();
    if (!ec) setenv("RAPR_BIN", self.c_str(), 0);
    setenv("RAPR_SOURCE_DIR", SourceDir().c_str(), 0);
    std::vector<std::string> args = {"python3", script};
    for (const std::string& a : sub->remaining()) args.push_back(a);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    // Debian's python3 (python3-distributed etc.), not one first on PATH (pyenv, venv).
    const char* py = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    argv[0] = const_cast<char*>(py);
    execvp(py, argv.data());
    *exit_code = kExitInternal;
    throw Exit{kExitInternal, "sweep: cannot run python3 (install python3, scripts/setup.sh)"};
  });
});

// `rapr bench sweep`: the driver's --bench on 24 samples of the 2 g sweep (samples per second on the
// local cluster vs the same samples one after another, in the same run; the Dask overhead per
// task).
BenchRegistrar reg_bench("sweep",
                         "rapr sweep: Dask LocalCluster vs serial samples/s (24 samples of "
                         "scenes/sweeps/accel_2g_inertia.yaml)",
                         [](int /*repetitions_scale*/) {
                           namespace fs = std::filesystem;
                           const fs::path root = SourceDir();
                           std::error_code ec;
                           const std::string self = fs::read_symlink("/proc/self/exe", ec).string();
                           const std::string py =
                               fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
                           const std::string cmd =
                               py + " '" + (root / "scripts/rapr-sweep").string() + "' '" +
                               (root / "scenes/sweeps/accel_2g_inertia.yaml").string() +
                               "' --bench 24 --rapr '" + self + "'";
                           int rc = std::system(cmd.c_str());
                           return rc == 0 ? kExitOk : kExitFailed;
                         });

}  // namespace
}  // namespace rapr::cli
