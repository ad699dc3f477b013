// record(): the closed-loop simulator records of bench_cases.hpp (one translation unit, shared by
// the latency and instruction-count programs, so simulation.hpp is compiled once).
#include "bench_simulation.hpp"

namespace skyreach_bench {

bool record(Family f, Recording& out, double duration_s) {
  skyreach::sim::SimulationConfig cfg = simulation_config(f);
  cfg.duration = duration_s;
  skyreach::sim::SimulationResult r;
  const auto t0 = std::chrono::steady_clock::now();
  const skyreach::ConfigStatus s = skyreach::sim::run(cfg, r);
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!s) {
    std::fprintf(stderr, "simulation of %s refused: %s: %s\n", family_spec(f).name, s.field, s.message);
    return false;
  }
  out.family = f;
  out.gap = std::move(r.measured_relative_displacement);
  out.geophone = std::move(r.measured_velocity);
  out.control = std::move(r.control);
  out.engage = r.engage_index;
  out.sample_rate_hz = cfg.control_rate_hz();
  out.engaged = out.saturated = out.faults = 0;
  for (Eigen::Index k = 0; k < r.status.size(); ++k) {
    const auto st = static_cast<skyreach::StepStatus>(r.status(k));
    out.engaged += r.engaged(k) ? 1 : 0;
    out.saturated += st == skyreach::StepStatus::Saturated ? 1 : 0;
    out.faults += skyreach::is_fault(st) ? 1 : 0;
  }
  return true;
}

}  // namespace skyreach_bench
