#include "hil/split/lockstep_bus.h"

#include <time.h>

#include "drives/joint_io.h"
#include "drives/master/master.h"
#ifdef RAPR_BUS_HAVE_DDS
#include "hil/bus/dds_transport.h"
#endif

namespace rapr::split {

using canopen::Frame;

namespace {

Frame MarkerFrame(uint16_t id, uint32_t cycle, uint8_t flags) {
  Frame f;
  f.can_id = id;
  f.len = 8;
  for (int i = 0; i < 4; ++i) f.data[i] = static_cast<uint8_t>(cycle >> (8 * i));
  f.data[4] = flags;
  return f;
}

}  // namespace

// Master side: node frames to their bus, broadcasts to every bus.
class LockstepBus::Router final : public canopen::FrameSink {
 public:
  explicit Router(LockstepBus& b) : b_(b) {}
  bool Send(const Frame& f) noexcept override {
    const uint16_t id = f.cob_id();
    int bus = -1;
    if (id == 0x000) {  // NMT: data[1] = node (0 = all)
      if (f.len >= 2 && f.data[1] != 0) bus = b_.BusOf(f.data[1]);
    } else if (id != 0x080 && id != 0x100) {  // SYNC, TIME: broadcast
      bus = b_.BusOf(static_cast<uint8_t>(id & 0x7F));
    }
    bool ok = true;
    if (bus >= 0) return b_.port(bus).Send(f);
    for (int i = 0; i < b_.num_buses(); ++i) ok &= b_.port(i).Send(f);
    return ok;
  }

 private:
  LockstepBus& b_;
};

LockstepBus::LockstepBus(const std::vector<std::string>& specs, Role role, bus::InProcessHub* hub,
                         bus::FaultInjector* faults)
    : role_(role), specs_(specs) {
  if (specs.empty())
    throw bus::BusError(
        "split: no --bus given (e.g. --bus dds:leg0 --bus dds:leg1 --bus dds:leg2)");
  if (drives::kNumJoints % static_cast<int>(specs.size()) != 0)
    throw bus::BusError("split: " + std::to_string(specs.size()) +
                        " buses: the nine drives must split evenly (use 1, 3 or 9 --bus options)");
  nodes_per_bus_ = drives::kNumJoints / static_cast<int>(specs.size());
  for (size_t b = 0; b < specs.size(); ++b) {
    bus::BusSpec s = bus::ParseBusSpec(specs[b]);
    bus::ReceiveConfig rx;
    if (role == Role::kController) {
      rx.filters = bus::MasterFilters();
      rx.filters.push_back({kMarkerFromPlant, 0x7FF});
    } else {
      for (int k = 0; k < nodes_per_bus_; ++k) {
        auto f = bus::DriveNodeFilters(static_cast<uint8_t>(1 + b * nodes_per_bus_ + k));
        rx.filters.insert(rx.filters.end(), f.begin(), f.end());
      }
      // The master's heartbeat: the drives consume it (0x1016, as on the in-process bus).
      rx.filters.push_back({0x700u + drives::MasterConfig{}.master_node_id, 0x7FF});
      rx.filters.push_back({kMarkerFromController, 0x7FF});
    }
    transports_.push_back(
        bus::MakeTransport(s, role == Role::kController ? "controller" : "plant", rx, hub));
    transports_.back()->Open();
    bus::Transport* t = transports_.back().get();
    if (faults) {
      faulty_.push_back(std::make_unique<bus::FaultTransport>(
          *t, *faults, static_cast<int>(b), 512, bus::FaultTransport::Direction::kSend));
      faulty_.back()->SetExempt(kMarkerFromController, kMarkerFromPlant);
      t = faulty_.back().get();
    }
    ports_.push_back(std::make_unique<bus::TransportPort>(*t, 512, 512));
  }
  router_ = std::make_unique<Router>(*this);
}

canopen::FrameSink& LockstepBus::router() noexcept { return *router_; }

LockstepBus::~LockstepBus() {
  ports_.clear();
  faulty_.clear();
  for (auto& t : transports_) t->Close();
}

int LockstepBus::BusOf(uint8_t node_id) const noexcept {
  if (node_id < 1 || node_id > drives::kNumJoints) return -1;
  return (node_id - 1) / nodes_per_bus_;
}

int64_t LockstepBus::NowNs() noexcept {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

bool LockstepBus::IsPeerMarker(const Frame& f, uint32_t* cycle, uint8_t* flags) const noexcept {
  const uint16_t want = role_ == Role::kController ? kMarkerFromPlant : kMarkerFromController;
  if (f.cob_id() != want || f.len != 8 || (f.can_id & 0xE0000000u)) return false;
  *cycle = static_cast<uint32_t>(f.data[0]) | static_cast<uint32_t>(f.data[1]) << 8 |
           static_cast<uint32_t>(f.data[2]) << 16 | static_cast<uint32_t>(f.data[3]) << 24;
  *flags = f.data[4];
  return true;
}

bool LockstepBus::SendMarkers(uint32_t cycle, uint8_t flags, int64_t time_ns) noexcept {
  const uint16_t id = role_ == Role::kController ? kMarkerFromController : kMarkerFromPlant;
  const Frame m = MarkerFrame(id, cycle, flags);
  bool ok = true;
  for (auto& p : ports_) {
    p->SetTime(time_ns);
    ok &= p->Send(m);
    const size_t q = p->queued();
    ok &= p->Flush() == q;
  }
  return ok;
}

bool LockstepBus::WaitForPeers(int timeout_ms) {
#ifdef RAPR_BUS_HAVE_DDS
  for (auto& t : transports_)
    if (auto* d = dynamic_cast<bus::DdsTransport*>(t.get()))
      if (!d->WaitForPeers(1, timeout_ms)) return false;
#endif
  (void)timeout_ms;
  return true;
}

bool LockstepBus::Handshake(int timeout_ms) {
  const int64_t deadline = NowNs() + int64_t{timeout_ms} * 1'000'000;
  std::vector<bool> answered(ports_.size(), false);
  size_t left = ports_.size();
  int64_t next_hello = 0;
  while (left > 0) {
    const int64_t now = NowNs();
    if (now > deadline) return false;
    if (role_ == Role::kController && now >= next_hello) {
      for (size_t b = 0; b < ports_.size(); ++b)
        if (!answered[b]) {
          ports_[b]->Send(MarkerFrame(kMarkerFromController, 0, 0));
          ports_[b]->Flush();
        }
      next_hello = now + 50'000'000;  // every 50 ms (SocketCAN has no discovery)
    }
    bool any = false;
    for (size_t b = 0; b < ports_.size(); ++b) {
      Frame f;
      while (ports_[b]->Receive(&f)) {
        uint32_t c;
        uint8_t fl;
        if (!IsPeerMarker(f, &c, &fl) || c != 0) continue;
        any = true;
        if (role_ == Role::kPlant) {
          ports_[b]->Send(MarkerFrame(kMarkerFromPlant, 0, 0));
          ports_[b]->Flush();
        }
        if (!answered[b]) {
          answered[b] = true;
          --left;
        }
      }
    }
    if (!any && left > 0) ports_[0]->transport().WaitReadable(5'000'000);
  }
  return true;
}

uint64_t LockstepBus::dropped() const noexcept {
  uint64_t n = 0;
  for (auto& p : ports_) n += p->dropped() + p->transport().stats().tx_failed;
  return n;
}

}  // namespace rapr::split
