// libFuzzer target: the `rapr model` JSON input, through the command's own code
// (hil/cli/cmd_model.cc compiled into this target): parse, then RunModel. Any input either gives a
// result or one of the errors the command maps to exit 2 (malformed JSON, a number out of range,
// JsonInputError); any other exception is an internal error (exit 3) and a finding.
#include "hil/cli/cmd_model.cc"  // NOLINT: the command's anonymous-namespace RunModel

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const rapr::robot::RobotDescription desc =
      rapr::robot::LoadRobotDescription(std::string(RAPR_SOURCE_DIR) + "/scenes/robot/rapr9.yaml");
  const std::string text(reinterpret_cast<const char*>(data), size);
  rapr::cli::json in;
  try {
    in = rapr::cli::json::parse(text);
  } catch (const rapr::cli::json::parse_error&) {
    return 0;
  } catch (const rapr::cli::json::out_of_range&) {
    return 0;
  }
  try {
    rapr::cli::json out = rapr::cli::RunModel(desc, in);
    if (!out.contains("ok")) std::abort();
  } catch (const rapr::cli::JsonInputError&) {
  }
  return 0;
}
