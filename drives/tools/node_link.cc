#include "drives/tools/node_link.h"

namespace rapr::drives {

using namespace rapr::canopen;

LocalNodeLink::LocalNodeLink(uint8_t node_id, const Sgd7sConfig& config)
    : node_id_(node_id),
      config_(config),
      bus_(2, 4096),
      node_(std::make_unique<Sgd7sNode>(node_id, config)) {}

void LocalNodeLink::PowerCycle() { node_->PowerOn(); }

bool LocalNodeLink::Step(uint32_t us, uint16_t count, const PlantSample& plant,
                         std::vector<Frame>* rx) {
  Frame f;
  MemoryBus::Port& np = bus_.port(1);
  MemoryBus::Port& tp = bus_.port(0);
  while (np.Receive(&f)) node_->OnFrame(f, np);
  for (uint16_t i = 0; i < count; ++i) {
    if (i > 0)
      while (np.Receive(&f)) node_->OnFrame(f, np);
    node_->Process(us, np);
    node_->SamplePlant(plant.motor_angle_rad, plant.motor_velocity_rad_per_s);
    node_->SendSyncTpdos(np);
    while (tp.Receive(&f)) rx->push_back(f);
    ++steps_;
  }
  while (tp.Receive(&f)) rx->push_back(f);
  return true;
}

}  // namespace rapr::drives
