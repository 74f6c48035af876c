// A drives::FrameIo (drives/tools/marker_link.h) over one rapr::bus transport endpoint, for
// `rapr node` and `rapr conform --bus` (and tests/conform). Header-only; not for the tick path.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include "drives/tools/marker_link.h"
#include "hil/bus/bus_spec.h"
#include "hil/bus/transport_port.h"

namespace rapr::cli {

class BusEndpoint {
 public:
  /// Opens endpoint `name` on `spec` receiving every data frame (no error frames).
  /// @throws bus::BusError naming the bus and the remedy.
  BusEndpoint(const std::string& spec, const std::string& name, bus::InProcessHub* hub)
      : spec_(bus::ParseBusSpec(spec)) {
    bus::ReceiveConfig rx;
    rx.error_mask = 0;
    transport_ = bus::MakeTransport(spec_, name, rx, hub);
    transport_->Open();
    port_ = std::make_unique<bus::TransportPort>(*transport_, 1024, 512);
  }
  ~BusEndpoint() {
    port_.reset();
    transport_->Close();
  }

  /// Flush that retries a full socket/queue for up to 2 s before giving up.
  bool FlushAll() {
    auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    for (;;) {
      port_->Flush(true);
      if (port_->queued() == 0) return true;
      if (std::chrono::steady_clock::now() > deadline) return false;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }

  drives::FrameIo io() {
    drives::FrameIo io;
    io.out = port_.get();
    io.flush = [this] { return FlushAll(); };
    io.receive = [this](canopen::Frame* f) { return port_->Receive(f); };
    io.wait = [this](int64_t ns) { transport_->WaitReadable(ns); };
    io.description = bus::ToString(spec_);
    return io;
  }
  bus::Transport& transport() { return *transport_; }
  const bus::BusSpec& spec() const { return spec_; }

 private:
  bus::BusSpec spec_;
  std::unique_ptr<bus::Transport> transport_;
  std::unique_ptr<bus::TransportPort> port_;
};

}  // namespace rapr::cli
