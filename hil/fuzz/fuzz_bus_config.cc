// libFuzzer target: the bus configuration loader (hil/bus: LoadBusConfig). Any input either loads
// or throws BusConfigError naming the file; a loaded config has positive bit rates and node ids in
// 1..127.
#include <string>

#include "hil/bus/bus_config.h"
#include "hil/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = rapr::fuzz::InputFile(data, size, "_buses.yaml");
  try {
    rapr::bus::BusConfig c = rapr::bus::LoadBusConfig(path);
    for (const auto& b : c.buses) {
      if (!(b.topology.rates.nominal_bps > 0)) std::abort();
      for (int n : b.topology.nodes)
        if (n < 1 || n > 127) std::abort();
    }
    (void)c.EvenlySplitInOrder();
  } catch (const rapr::bus::BusConfigError& e) {
    rapr::fuzz::CheckNames(e.what(), path);
  }
  return 0;
}
