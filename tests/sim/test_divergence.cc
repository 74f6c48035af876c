// A diverging plant ends the run with a clear error, whatever MuJoCo does with the bad state:
// MuJoCo 2.2 resets a state with a non-finite qpos/qvel/qacc to qpos0 (and warns), so a check of
// the state alone would see a finite robot at home and carry on.
#include <unistd.h>
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "hil/sim/log_reader.h"
#include "hil/sim/runner.h"
#include "hil/sim/scenario.h"

namespace {

namespace fs = std::filesystem;
using namespace rapr::sim;

TEST_CASE("a diverging plant stops the run with an error naming the time, the log kept", "[sim]") {
  const fs::path dir =
      fs::temp_directory_path() / ("rapr-sim-diverge-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string file = (dir / "diverge.yaml").string();
  // An absurd knock on the handle (1e25 N): the plant's accelerations overflow.
  std::ofstream(file) << "name: diverge\nphases:\n  - name: hold\n    mode: task\n"
                         "    duration_s: 0.2\nfaults:\n"
                         "  - {at_s: 0.05, kind: impulse, force_N: [1e25, 0, 0]}\n";
  const Scenario sc = LoadScenario(file, RAPR_SOURCE_DIR);
  RunOptions o;
  o.out_dir = (dir / "run").string();
  o.progress = false;
  const RunResult r = RunScenario(sc, o);
  INFO("error: " << r.error);
  CHECK_FALSE(r.completed);
  CHECK(r.error.find("diverged") != std::string::npos);
  // Stopped near the knock (0.05 s = tick 100), not at the end of the phase.
  CHECK(r.ticks >= 100);
  CHECK(r.ticks < 400);
  // The rows before the divergence are in the log.
  const LogTable t = ReadLog(o.out_dir);
  CHECK(t.rows() >= 90);
  fs::remove_all(dir);
}

}  // namespace
