// The plant + sensor part of the latency benchmark: the per-sample cost of the simulator's physics
// (plant_stepper.hpp), checked against sim::run, and sim::run's whole loop per sample.
#include <algorithm>
#include <chrono>
#include <thread>
#include <vector>

#include "bench_simulation.hpp"
#include "latency_cases.hpp"
#include "plant_stepper.hpp"

namespace skyreach_bench {

bool run_plant(const Recording& sdof, double tpn, bool quick, PlantResult& out) {
  // The stepper runs from its own copy of the paper-10hz settings (plant_stepper.hpp); the record it
  // is compared with comes from sim::run(SimulationConfig::paper_10hz()).
  const skyreach::sim::SimulationConfig cfg = simulation_config(Family::Sdof);
  PlantSensorStepper<1> stepper;
  skyreach::ConfigStatus st = stepper.configure(LoopSettings::paper_10hz(), cfg.samples());
  if (!st) {
    std::fprintf(stderr, "stepper refused: %s: %s\n", st.field, st.message);
    return false;
  }
  skyreach::DynamicController ctl;
  st = ctl.configure(cfg.controller);
  if (!st) return false;
  const Eigen::Index N = stepper.samples(), ke = sdof.engage;
  std::vector<std::uint32_t> sense(static_cast<std::size_t>(N)), act(static_cast<std::size_t>(N - 1));
  
  for (Eigen::Index k = 0; k < N; ++k) {
    const std::uint64_t t0 = ticks_begin();
    stepper.sense(k);
    const std::uint64_t t1 = ticks_end();
    sense[static_cast<std::size_t>(k)] = clamp_ticks(t1 - t0);
    if (k == ke) ctl.engage();
    ctl.step(stepper.gap(), stepper.geophone());
    out.max_diff_gap = std::max(out.max_diff_gap, std::abs(stepper.gap()(0) - sdof.gap(k, 0)));
    out.max_diff_geo = std::max(out.max_diff_geo, std::abs(stepper.geophone()(0) - sdof.geophone(k, 0)));
    out.max_diff_u = std::max(out.max_diff_u, std::abs(ctl.output()(0) - sdof.control(k, 0)));
    if (k + 1 == N) break;
    const double u = ctl.output()(0);
    const std::uint64_t t2 = ticks_begin();
    stepper.actuate(k, &u);
    const std::uint64_t t3 = ticks_end();
    act[static_cast<std::size_t>(k)] = clamp_ticks(t3 - t2);
  }
  out.sense = summarise(sense, tpn);
  out.actuate = summarise(act, tpn);

  // sim::run as a whole: plant, sensors, controller and the recording of every array, per sample.
  out.sim_run_repeats = quick ? 1 : 3;
  std::vector<double> per_sample;
  for (int rep = 0; rep < out.sim_run_repeats; ++rep) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // stay below the SCHED_FIFO throttle
    skyreach::sim::SimulationResult res;
    const auto t0 = std::chrono::steady_clock::now();
    skyreach::sim::run(cfg, res);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    per_sample.push_back(s * 1e9 / static_cast<double>(res.t.size()));
  }
  std::sort(per_sample.begin(), per_sample.end());
  out.sim_run_ns_per_sample = per_sample[per_sample.size() / 2];
  out.sim_run_samples_per_s = 1e9 / out.sim_run_ns_per_sample;
  return true;
}

}  // namespace skyreach_bench
