// The simulator's side of the benchmark programs (bench_simulation.hpp): the closed-loop records of
// the cases (record(), bench_cases.hpp), the base motion, the rig configurations, and the rig part of
// the latency benchmark (run_plant(), latency_cases.hpp). sim::run and sim::Rig are compiled in the
// skyreach_sim library; this translation unit is the programs' one user of simulation.hpp.
#include "bench_simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include <skyreach/sim/base_motion.hpp>
#include <skyreach/sim/simulation.hpp>

#include "latency_cases.hpp"

namespace skyreach_bench {

namespace sim = skyreach::sim;

// The simulation whose record drives the family's controllers (see bench_cases.hpp).
skyreach::sim::SimulationConfig simulation_config(Family f) {
  using skyreach::sim::SimulationConfig;
  SimulationConfig c = SimulationConfig::paper_10hz();
  if (f == Family::Sdof) return c;  // paper-10hz unchanged
  const FamilySpec& spec = family_spec(f);
  const Eigen::Index n = spec.n;
  const double two_pi = 2.0 * skyreach::pi;
  if (f == Family::Dof3Diagonal) {
    const double mass[3] = {1.0, 0.8, 1.2}, freq[3] = {12.0, 10.0, 14.0};
    c.plant.M = Eigen::MatrixXd::Zero(n, n);
    c.plant.K = Eigen::MatrixXd::Zero(n, n);
    c.plant.C = Eigen::MatrixXd::Zero(n, n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double k = mass[i] * (two_pi * freq[i]) * (two_pi * freq[i]);
      c.plant.M(i, i) = mass[i];
      c.plant.K(i, i) = k;
      c.plant.C(i, i) = 2.0 * 0.03 * std::sqrt(k * mass[i]);
    }
    c.plant.friction = Eigen::VectorXd::Constant(n, 0.004);
    c.excitation.direction = (Eigen::VectorXd(3) << 1.0, 0.6, -0.4).finished();
  } else {
    const double mass[6] = {1.0, 0.8, 1.2, 1.0, 0.9, 1.1};
    const double stiffness[6] = {6000.0, 5000.0, 7000.0, 5500.0, 6500.0, 6000.0};
    const double damping[6] = {2.0, 1.6, 2.2, 1.8, 2.0, 2.1};
    c.plant.M = Eigen::MatrixXd::Zero(n, n);
    c.plant.K = Eigen::MatrixXd::Zero(n, n);
    c.plant.C = Eigen::MatrixXd::Zero(n, n);
    for (Eigen::Index i = 0; i < n; ++i) {
      c.plant.M(i, i) = mass[i];
      c.plant.K(i, i) = stiffness[i];
      c.plant.C(i, i) = damping[i];
      if (i + 1 < n) {  // nearest-neighbour couplings (diagonally dominant: M, K SPD, C PSD)
        c.plant.M(i, i + 1) = c.plant.M(i + 1, i) = 0.1;
        c.plant.K(i, i + 1) = c.plant.K(i + 1, i) = -700.0;
        c.plant.C(i, i + 1) = c.plant.C(i + 1, i) = -0.2;
      }
    }
    c.plant.friction = (Eigen::VectorXd(6) << 0.02, 0.015, 0.025, 0.02, 0.01, 0.015).finished();
    c.excitation.direction = (Eigen::VectorXd(6) << 1.0, 0.6, -0.4, 0.8, -0.7, 0.5).finished();
  }
  c.plant.B = Eigen::MatrixXd::Identity(n, n);
  c.controller = controller_config<Dynamic, Dynamic, Dynamic>(spec);
  return c;
}

sim::RigConfig paper_rig_config() { return sim::SimulationConfig::paper_10hz().rig(); }

skyreach::ConfigStatus base_samples(const skyreach::sim::SimulationConfig& c, Eigen::Index samples, BaseSamples& out) {
  skyreach::sim::BaseMotion base;
  const Eigen::Index n = c.plant.dofs();
  const skyreach::ConfigStatus s = base.configure(c.excitation, n, c.control_rate_hz(), c.seed);
  if (!s) return s;
  out.n = n;
  out.samples = samples;
  out.x0.assign(static_cast<std::size_t>(n * samples), 0.0);
  out.v0.assign(out.x0.size(), 0.0);
  for (Eigen::Index k = 0; k < samples; ++k) base.next(out.x0.data() + k * n, out.v0.data() + k * n);
  return s;
}

skyreach::ConfigStatus paper_base_samples(Eigen::Index samples, BaseSamples& out) {
  return base_samples(sim::SimulationConfig::paper_10hz(), samples, out);
}

sim::RigConfig open_loop_rig_config() {
  sim::SimulationConfig c = sim::SimulationConfig::paper_10hz();
  c.plant.friction.setZero();
  c.sensors.gap_noise_density = 0.0;
  c.sensors.geophone_noise_density = 0.0;
  c.sensors.quantise = false;
  sim::RigConfig r = c.rig();
  r.target_frequency_hz.resize(0);
  r.target_damping.resize(0);
  r.base_sensor = false;
  return r;
}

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

// The rig part of the latency benchmark: the rig stepped sample by sample around the closed loop's
// own controller (sim::detail::make_loop_controller), as the real-time loop does; checked against
// sim::run's paper-10hz record; the per-call cost of its three calls; and sim::run's whole loop per
// sample. bench/sim_bench.cpp has the full speed figures.
bool run_plant(const Recording& sdof, double tpn, bool quick, PlantResult& out) {
  const sim::SimulationConfig cfg = simulation_config(Family::Sdof);
  const Eigen::Index N = cfg.samples(), ke = sdof.engage;
  BaseSamples base;
  sim::Rig rig;
  std::unique_ptr<sim::detail::LoopController> ctl;
  skyreach::ConfigStatus st = base_samples(cfg, N, base);
  if (st) st = rig.configure(cfg.rig());
  if (st) st = sim::detail::make_loop_controller(cfg, ctl);
  if (!st) {
    std::fprintf(stderr, "the rig loop refused: %s: %s\n", st.field, st.message);
    return false;
  }
  if (sdof.gap.rows() != N) {
    std::fprintf(stderr, "the paper-10hz record has %ld samples, the scenario %ld\n",
                 static_cast<long>(sdof.gap.rows()), static_cast<long>(N));
    return false;
  }
  out.integrator = sim::to_string(rig.integrator());
  std::vector<std::uint32_t> sense(static_cast<std::size_t>(N)), act(sense.size()), adv(sense.size() - 1);
  rig.start(base.x(0), base.v(0));
  for (Eigen::Index k = 0; k < N; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    std::uint64_t t0 = ticks_begin();
    rig.sense(base.x(k), base.v(k));
    std::uint64_t t1 = ticks_end();
    sense[kk] = clamp_ticks(t1 - t0);
    if (k == ke) ctl->engage();
    ctl->step(rig.gap(), rig.geophone(), rig.base_velocity_reading());
    const double u = ctl->output(0);
    out.max_diff_gap = std::max(out.max_diff_gap, std::abs(rig.gap()(0) - sdof.gap(k, 0)));
    out.max_diff_geo = std::max(out.max_diff_geo, std::abs(rig.geophone()(0) - sdof.geophone(k, 0)));
    out.max_diff_u = std::max(out.max_diff_u, std::abs(u - sdof.control(k, 0)));
    t0 = ticks_begin();
    rig.actuate(&u);
    t1 = ticks_end();
    act[kk] = clamp_ticks(t1 - t0);
    if (k + 1 == N) break;
    t0 = ticks_begin();
    rig.advance(base.x(k), base.v(k), base.x(k + 1), base.v(k + 1));
    t1 = ticks_end();
    adv[kk] = clamp_ticks(t1 - t0);
  }
  out.sense = summarise(sense, tpn);
  out.actuate = summarise(act, tpn);
  out.advance = summarise(adv, tpn);

  // sim::run as a whole: rig, base motion, controller and the recording of every array, per sample.
  out.sim_run_repeats = quick ? 1 : 3;
  std::vector<double> per_sample;
  for (int rep = 0; rep < out.sim_run_repeats; ++rep) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // stay below the SCHED_FIFO throttle
    sim::SimulationResult res;
    const auto t0 = std::chrono::steady_clock::now();
    sim::run(cfg, res);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    per_sample.push_back(s * 1e9 / static_cast<double>(res.t.size()));
  }
  std::sort(per_sample.begin(), per_sample.end());
  out.sim_run_ns_per_sample = per_sample[per_sample.size() / 2];
  out.sim_run_samples_per_s = 1e9 / out.sim_run_ns_per_sample;
  return true;
}

}  // namespace skyreach_bench
