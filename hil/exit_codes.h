// The exit codes of every `rapr` command (and of the split processes' results): one definition.
#pragma once

namespace rapr {

enum ExitCode : int {
  kExitOk = 0,        ///< ok; a scenario's assertions held
  kExitFailed = 1,    ///< a result that failed (no IK solution, failed assertion, divergence)
  kExitBadInput = 2,  ///< bad input: usage, a malformed file (the message names file, key, line)
  kExitInternal = 3,  ///< an internal or environment error (bus cannot open, disk full)
  kExitPeerLost = 4,  ///< split runs: the peer vanished; the safe stop is in the log
  kExitInterrupted = 130,  ///< SIGINT / SIGTERM; the log is complete up to the last tick
};

}  // namespace rapr
