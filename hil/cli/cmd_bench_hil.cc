// `rapr bench hil`: the scene's bare mj_step cost against the full HIL tick (encoders, controller,
// drives, mj_step), measured in the same run in interleaved batches, once with the ideal drives and
// once with the nine emulated CANopen drives and the master; the ratio, the real-time factor and
// MuJoCo heap allocations per tick (the C++ side is proven allocation-free in test_plugin).
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <vector>

#include "drives/canopen_drive_system.h"
#include "hil/cli/command_registry.h"
#include "plugin/mujoco/rapr_plugin.h"
#include "plugin/tick/drive_config.h"

namespace rapr::cli {
namespace {

long g_mallocs = 0;
void* CountingMalloc(size_t n) {
  ++g_mallocs;
  return std::aligned_alloc(64, (n + 63) / 64 * 64);
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int BenchHil(int scale) {
  std::string scene = SourceDir() + "/scenes/rapr9.xml";
  char err[1000];
  mjModel* m = mj_loadXML(scene.c_str(), nullptr, err, sizeof err);
  if (!m) {
    std::cerr << scene << ": " << err << "\n";
    return kExitInternal;
  }
  mjData* d_base = mj_makeData(m);
  mjData* d_hil = mj_makeData(m);
  std::string e;
  auto cfg = plugin::PluginConfig::FromModel(m, SourceDir() + "/scenes", nullptr, &e);
  rapr_plugin* p = cfg ? plugin::CreateInstalled(m, d_hil, *cfg, nullptr, &e) : nullptr;
  if (!p) {
    std::cerr << e << "\n";
    return kExitInternal;
  }
  auto cb = mjcb_control;
  plugin::HilPlugin& P = *plugin::Instance(p);
  const double period_us = cfg->period_us;
  std::cout << std::fixed << std::setprecision(2);
  std::cout << "  scene " << scene << ", dt = " << m->opt.timestep * 1e3 << " ms, " << m->nv
            << " dofs, interleaved batches of bare mj_step and HIL tick\n";

  // One phase: the HIL tick with the plugin's current drives against the bare mj_step, interleaved.
  auto phase = [&](const char* drives_name) {
    // Warm up the HIL run, then give the bare run the same (gravity-holding) torques, held
    // constant.
    for (int k = 0; k < 500; ++k) mj_step(m, d_hil);
    mjcb_control = nullptr;
    mj_copyData(d_base, m, d_hil);
    for (int k = 0; k < m->nu; ++k) d_base->ctrl[k] = d_hil->ctrl[k];
    for (int k = 0; k < 500; ++k) mj_step(m, d_base);
    mjcb_control = cb;

    const int batch = 2000, batches = 9 * scale;
    std::vector<double> bare_us, hil_us;
    long hil_allocs = 0;
    for (int b = 0; b < batches; ++b) {
      mjcb_control = nullptr;
      auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < batch; ++k) mj_step(m, d_base);
      auto t1 = std::chrono::steady_clock::now();
      bare_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / batch);
      mjcb_control = cb;
      g_mallocs = 0;
      mju_user_malloc = CountingMalloc;
      mju_user_free = std::free;
      t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < batch; ++k) mj_step(m, d_hil);
      t1 = std::chrono::steady_clock::now();
      mju_user_malloc = nullptr;
      mju_user_free = nullptr;
      hil_allocs += g_mallocs;
      hil_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / batch);
      // Keep the bare run near the robot's pose: restart it from the HIL state every batch.
      mj_copyData(d_base, m, d_hil);
    }
    double bare = Median(bare_us), hil = Median(hil_us);
    std::cout << "  -- drives: " << drives_name << " (" << batches << " x " << batch
              << " steps each)\n";
    std::cout << "  bare mj_step (baseline)      " << std::setw(8) << bare << " us\n";
    std::cout << "  HIL tick (plugin + mj_step)  " << std::setw(8) << hil << " us\n";
    std::cout << "  ratio HIL / bare             " << std::setw(8) << hil / bare
              << "   (target <= 1.15)\n";
    std::cout << "  plugin share of the tick     " << std::setw(8) << (hil - bare) << " us\n";
    std::cout << "  real-time factor             " << std::setw(8)
              << period_us / (hil * cfg->substeps) << "   (2 kHz period " << period_us << " us)\n";
    std::cout << "  MuJoCo heap allocations/tick " << std::setw(8)
              << static_cast<double>(hil_allocs) / (batches * batch) << "\n";
  };
  phase("ideal");
  // Nine emulated SGD7S drives and the CANopen master on the in-memory CAN FD bus, booted before
  // timing: first without the drives' acceptance filters (every port queues every frame) ...
  {
    drives::CanopenDriveSystemConfig c =
        tick::CanopenConfigFor(P.robot(), static_cast<int>(period_us));
    c.acceptance_filters = false;
    auto ds = std::make_unique<drives::CanopenDriveSystem>(c);
    if (!ds->booted()) {
      std::cerr << "bench hil: the CANopen master did not bring the nine drives to Operation "
                   "enabled\n";
      return kExitInternal;
    }
    P.SetDriveSystem(std::move(ds));
    mj_resetData(m, d_hil);
    P.Reset(m, d_hil);
    phase("canopen without acceptance filters (every port queues every frame)");
  }
  // ... then as `drives: canopen` runs: each drive's port behind its acceptance filter
  // (Sgd7sNode::AcceptFrame: other nodes' PDOs are not queued; behaviour tested identical in
  // drives_tests).
  {
    auto ds = std::make_unique<drives::CanopenDriveSystem>(
        tick::CanopenConfigFor(P.robot(), static_cast<int>(period_us)));
    if (!ds->booted()) {
      std::cerr << "bench hil: the CANopen master did not boot the filtered drives\n";
      return kExitInternal;
    }
    P.SetDriveSystem(std::move(ds));
    mj_resetData(m, d_hil);
    P.Reset(m, d_hil);
    phase("canopen (nine SGD7S drives + master, as drives: canopen runs)");
  }
  rapr_plugin_destroy(p);
  mj_deleteData(d_base);
  mj_deleteData(d_hil);
  mj_deleteModel(m);
  return kExitOk;
}

BenchRegistrar reg("hil",
                   "bare mj_step vs the full HIL tick (ideal drives, then CANopen drives + "
                   "master), ratio and real-time factor",
                   BenchHil);

}  // namespace
}  // namespace rapr::cli
