// `rapr report RUN_DIR`: one self-contained report.html of a run (images embedded as PNG data
// URIs): the scenario, the assertions and the metrics (metrics.json), key frames at the end of each
// phase and of each trajectory segment (replayed from qpos.csv when the run logged it, else placed
// by forward kinematics of the logged joint angles q_true), plots of the log (tracking error, joint
// torques against their limits, handle/wall force, drive state and saturation) and, for
// virtual-wall phases, the wall images. Optionally an MP4 of the run through ffmpeg, and JUnit XML.
#pragma once

#include <string>
#include <vector>

namespace rapr::render {

struct ReportOptions {
  std::string run_dir;
  std::string html_path;   ///< default RUN_DIR/report.html
  std::string source_dir;  ///< repository root (scenario defaults), may be empty
  int width = 640, height = 480;
  bool video = false;  ///< also RUN_DIR/run.mp4 through ffmpeg
  double video_fps = 25;
  std::string ffmpeg = "ffmpeg";  ///< program name or path ($RAPR_FFMPEG overrides)
};

struct ReportResult {
  std::string html_path;
  int images = 0, key_frames = 0, plots = 0;
  bool replayed_qpos = false;  ///< key frames from qpos.csv (else FK of q_true)
  std::string video_path;      ///< empty when no video was made
  double seconds = 0;          ///< wall time of WriteReport
  std::vector<std::string> notes;
};

/// Writes the report. @throws RenderError (no OSMesa, unwritable folder, ffmpeg missing when
/// video is asked — after the HTML is written), sim::LogReadError, sim::ScenarioError.
ReportResult WriteReport(const ReportOptions& options);

/// JUnit XML of a run's assertions (metrics.json in `run_dir`): one test case per assertion, a
/// failure element when it did not hold. @throws RenderError naming the file.
void WriteJUnit(const std::string& run_dir, const std::string& junit_path);

/// What `rapr report` and `rapr run --report/--junit/--video` do: JUnit first (when asked), then
/// the report (when `write_html`); prints what was written to stdout and problems to stderr.
/// @return exit code: 0 written, 2 bad input (malformed log or scenario), 3 environment (no
/// OSMesa, no ffmpeg for --video, unwritable folder). Never throws.
int ReportCommand(const std::string& run_dir, const std::string& html_path,
                  const std::string& source_dir, const std::string& junit_path, bool write_html,
                  bool video, int width = 640, int height = 480);

/// Is `program` runnable (found on PATH or an executable path)?
bool ProgramAvailable(const std::string& program);

}  // namespace rapr::render
