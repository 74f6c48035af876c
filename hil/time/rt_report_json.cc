#include "hil/time/rt_report_json.h"

namespace rapr::time {
namespace {

nlohmann::json PercentilesUs(const SampleSet& s) {
  auto us = [](int64_t ns) { return static_cast<double>(ns) * 1e-3; };
  return {{"p50", us(s.Percentile(0.5))}, {"p99", us(s.Percentile(0.99))}, {"max", us(s.Max())}};
}

}  // namespace

nlohmann::json RtReportJson(const RtReport& R, const char* latency_key) {
  nlohmann::json j = {{"sched_fifo", R.sched_fifo},
                      {"mlockall", R.mlocked},
                      {"cpu_latency_qos", R.cpu_latency_qos},
                      {"notes", R.notes},
                      {"cycles", R.cycles},
                      {"deadline_misses", R.deadline_misses},
                      {"wake_late_us", PercentilesUs(R.wake_late_ns)}};
  if (R.period_ns.size() > 0) j["period_us"] = PercentilesUs(R.period_ns);
  j[latency_key] = PercentilesUs(R.sync_to_feedback_ns);
  return j;
}

}  // namespace rapr::time
