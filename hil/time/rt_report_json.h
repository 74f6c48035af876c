// The real-time figures of a run (time::RtReport) as the JSON block that `rapr run --realtime`,
// `rapr plant` and the split processes write into metrics.json under "realtime".
#pragma once

#include <nlohmann/json.hpp>

#include "hil/time/realtime.h"

namespace rapr::time {

/// {"sched_fifo", "mlockall", "cpu_latency_qos", "notes", "cycles", "deadline_misses",
///  "wake_late_us": {p50, p99, max},
///  "period_us": {...} (only when period samples were taken), LATENCY_KEY: {...}} — every time in
/// microseconds. `latency_key` names what `R.sync_to_feedback_ns` measured for the caller (e.g.
/// "tick_us" for the in-process tick, "sync_to_tpdo_us" for an external master's SYNC -> TPDO).
nlohmann::json RtReportJson(const RtReport& R, const char* latency_key);

}  // namespace rapr::time
