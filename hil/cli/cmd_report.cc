// `rapr report RUN_DIR`: the run's self-contained report.html (images embedded), optional MP4
// (--video, through ffmpeg) and JUnit XML (--junit FILE).
#include <memory>

#include "hil/cli/command_registry.h"
#include "hil/render/report.h"

namespace rapr::cli {
namespace {

CommandRegistrar reg(61, [](CLI::App& app, int* exit_code) {
  auto* sub = app.add_subcommand(
      "report",
      "Write RUN_DIR/report.html: scenario, assertions, metrics, key frames, plots, "
      "virtual-wall images (offscreen, OSMesa)");
  auto dir = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto junit = std::make_shared<std::string>();
  auto video = std::make_shared<bool>(false);
  auto width = std::make_shared<int>(640), height = std::make_shared<int>(480);
  sub->add_option("run_dir", *dir,
                  "A run directory of `rapr run` (log.csv, log.json, metrics.json)")
      ->required();
  sub->add_option("--out", *out, "HTML file (default RUN_DIR/report.html)");
  sub->add_option("--junit", *junit, "Also write the assertions as JUnit XML to this file");
  sub->add_flag("--video", *video, "Also write RUN_DIR/run.mp4 through ffmpeg");
  sub->add_option("--width", *width, "Image width (px)")->check(CLI::Range(64, 4096));
  sub->add_option("--height", *height, "Image height (px)")->check(CLI::Range(64, 4096));
  sub->callback([=]() {
    *exit_code =
        render::ReportCommand(*dir, *out, SourceDir(), *junit, true, *video, *width, *height);
  });
});

}  // namespace
}  // namespace rapr::cli
