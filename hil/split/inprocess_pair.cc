#include <thread>

#include "hil/split/split_run.h"

namespace rapr::split {

SplitResult RunInProcessPair(const SplitOptions& options) {
  bus::InProcessHub hub;
  SplitOptions o = options;
  if (o.buses.empty()) o.buses = {"inproc:leg0", "inproc:leg1", "inproc:leg2"};
  for (const auto& s : o.buses) {
    bus::BusSpec spec;
    try {
      spec = bus::ParseBusSpec(s);
    } catch (const std::exception& e) {
      SplitResult r;
      r.exit_code = kExitBadInput;
      r.message = e.what();
      return r;
    }
    if (spec.kind != bus::BusSpec::Kind::kInProcess) {
      SplitResult r;
      r.exit_code = kExitBadInput;
      r.message =
          "split: '" + s + "': both sides in one process need in-process buses (inproc:NAME)";
      return r;
    }
    hub.Get(spec.bus);  // create before the threads (the hub is not thread-safe)
  }
  o.hub = &hub;
  SplitResult plant;
  std::thread t([&] { plant = RunPlant(o); });
  SplitResult ctl = RunController(o);
  t.join();
  if (plant.exit_code != 0 && ctl.exit_code == 0) return plant;
  ctl.message += "; " + plant.message;
  return ctl;
}

}  // namespace rapr::split
