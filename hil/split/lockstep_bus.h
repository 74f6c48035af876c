// The buses of a split run (`rapr plant` / `rapr controller`): one endpoint per --bus spec, the
// nodes of each bus (default: nine drives spread evenly, 1-3 / 4-6 / 7-9 on three buses), frame
// routing for the master (node frames to their bus, broadcasts -- SYNC, NMT all, the master's
// heartbeat -- to every bus) and the lockstep cycle markers.
//
// Lockstep protocol (both transports, both directions): each side ends the frames of its half-cycle
// on every bus with one cycle marker, a classic 8-byte frame
//   COB-ID 0x7F0 (controller -> plant) or 0x7F1 (plant -> controller), reserved COB-IDs of the
//   CiA 301 predefined set that no CANopen node uses;
//   data[0..3] cycle number (LE u32), data[4] MarkerFlag bits, data[5..7] 0.
// The peer consumes frames of bus 0, then bus 1, ... each up to its marker, so frame delivery order
// is the same on every transport and in every run. Cycle 0 markers are the start-up handshake.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hil/bus/bus_spec.h"
#include "hil/bus/fault_transport.h"
#include "hil/bus/transport_port.h"

namespace rapr::split {

inline constexpr uint16_t kMarkerFromController = 0x7F0;
inline constexpr uint16_t kMarkerFromPlant = 0x7F1;

enum MarkerFlag : uint8_t {
  kMarkerBooting = 0x01,   ///< controller: boot cycle (plant: physics frozen)
  kMarkerStep = 0x02,      ///< controller: a HIL tick (plant: step the physics once)
  kMarkerEnd = 0x04,       ///< the run is over (clean end)
  kMarkerAbort = 0x08,     ///< the sender stops after a fault (peer lost, divergence)
  kMarkerBootDone = 0x10,  ///< controller: last boot cycle (plant: sample the real initial state)
};

enum class Role { kController, kPlant };

/// Result of waiting for the peer's markers of one cycle.
enum class WaitResult { kOk, kTimeout, kSequence };

class LockstepBus {
 public:
  /// Opens one endpoint per spec. `hub` is needed for inproc specs (both sides in one process).
  /// Nodes 1..9 are split evenly over the buses (1, 3 or 9 buses). `faults` (may be null): the
  /// frames this side sends on bus b cross bus::FaultTransport with this injector and bus index b
  /// (the cycle markers are exempt); received frames are not filtered (the peer filtered them when
  /// it sent them).
  /// @throws bus::BusError naming the spec (bad spec, cannot open, bus count does not divide 9).
  LockstepBus(const std::vector<std::string>& specs, Role role, bus::InProcessHub* hub,
              bus::FaultInjector* faults = nullptr);
  ~LockstepBus();

  int num_buses() const noexcept { return static_cast<int>(ports_.size()); }
  /// Bus index of node 1..9 (-1 when none).
  int BusOf(uint8_t node_id) const noexcept;
  bus::TransportPort& port(int b) noexcept { return *ports_[static_cast<size_t>(b)]; }
  const std::string& spec(int b) const noexcept { return specs_[static_cast<size_t>(b)]; }
  /// Master side: a FrameSink that routes each frame to the bus of its node, broadcasts to all.
  canopen::FrameSink& router() noexcept;

  /// DDS: waits for discovery (every bus matched); others: no-op. Not on the cycle path.
  bool WaitForPeers(int timeout_ms);
  /// Start-up handshake: the controller repeats its cycle-0 marker until the plant answered on
  /// every bus; the plant answers the first marker of each bus. False on timeout.
  bool Handshake(int timeout_ms);

  /// Queues this side's marker for `cycle` on every bus and flushes. Returns false when a transport
  /// did not take every frame.
  bool SendMarkers(uint32_t cycle, uint8_t flags, int64_t time_ns) noexcept;

  /// Receives, bus by bus, every frame up to the peer's marker for `cycle`, handing each frame to
  /// `on_frame(bus, frame)`. `timeout_ns`: wall-clock limit for the whole cycle (<= 0: poll once).
  /// *flags gets the marker flags (OR over buses). Allocation-free.
  template <class F>
  WaitResult WaitCycle(uint32_t cycle, int64_t timeout_ns, uint8_t* flags, F&& on_frame) noexcept {
    *flags = 0;
    const int64_t deadline = NowNs() + timeout_ns;
    for (int b = 0; b < num_buses(); ++b) {
      for (;;) {
        canopen::Frame f;
        if (ports_[static_cast<size_t>(b)]->Receive(&f)) {
          uint32_t c;
          uint8_t fl;
          if (IsPeerMarker(f, &c, &fl)) {
            if (c < cycle) continue;  // handshake duplicate, or a late cycle (real time)
            if (c != cycle) return WaitResult::kSequence;
            *flags |= fl;
            break;
          }
          on_frame(b, f);
          continue;
        }
        const int64_t left = deadline - NowNs();
        if (left <= 0) return WaitResult::kTimeout;
        ports_[static_cast<size_t>(b)]->transport().WaitReadable(left < 2'000'000 ? left
                                                                                  : 2'000'000);
      }
    }
    return WaitResult::kOk;
  }

  /// Drains every bus without waiting (after a peer loss), handing frames to on_frame.
  template <class F>
  int Drain(F&& on_frame) noexcept {
    int n = 0;
    for (int b = 0; b < num_buses(); ++b) {
      canopen::Frame f;
      while (ports_[static_cast<size_t>(b)]->Receive(&f)) {
        uint32_t c;
        uint8_t fl;
        ++n;
        if (!IsPeerMarker(f, &c, &fl)) on_frame(b, f);
      }
    }
    return n;
  }

  static int64_t NowNs() noexcept;
  bool IsPeerMarker(const canopen::Frame& f, uint32_t* cycle, uint8_t* flags) const noexcept;
  /// Frames the routers/ports could not hand over (all buses).
  uint64_t dropped() const noexcept;

 private:
  class Router;
  Role role_;
  std::vector<std::string> specs_;
  std::vector<std::unique_ptr<bus::Transport>> transports_;
  std::vector<std::unique_ptr<bus::FaultTransport>> faulty_;
  std::vector<std::unique_ptr<bus::TransportPort>> ports_;
  std::unique_ptr<Router> router_;
  int nodes_per_bus_ = 3;
};

}  // namespace rapr::split
