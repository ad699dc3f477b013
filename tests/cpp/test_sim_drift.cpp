// plant.stiffness_drift (rig.hpp): K(t) = K (1 + d t / T). The plant's natural frequency follows
// the drift (free decays after kicks, against the closed form of the drifting K), the exact
// integrator's piecewise-constant K agrees with the RK4 reference's per-stage K, in the open and
// the closed loop, the re-discretisations are as many as documented, and bad values are refused
// with the field named.
#include <skyreach/sim/simulation.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "check.hpp"

using namespace skyreach;
using namespace skyreach::sim;

namespace {

constexpr double kDuration = 6.0;  // s
double kDrift = -0.19;             // K ends at 0.81 K: 12 Hz -> 10.8 Hz

SimulationConfig quiet_paper() {
  SimulationConfig c = SimulationConfig::paper_10hz();
  c.plant.friction.setZero();
  c.sensors.gap_noise_density = c.sensors.geophone_noise_density = 0.0;
  c.sensors.quantise = false;
  c.duration = kDuration;
  c.plant.stiffness_drift = kDrift;
  return c;
}

// The open rig on a base at rest, kicked by a 1 V sample every second: the true gap per sample.
std::vector<double> kicked_gap(Integrator integrator, Rig& rig) {
  SimulationConfig c = quiet_paper();
  c.integrator = integrator;
  const ConfigStatus s = rig.configure(c.rig());
  if (!CHECK(s.ok())) {
    std::fprintf(stderr, "refused: %s: %s\n", s.field, s.message);
    return {};
  }
  const double zero = 0.0, fs = c.controller.sample_rate_hz;
  const long N = static_cast<long>(kDuration * fs);
  std::vector<double> gap(static_cast<std::size_t>(N));
  rig.start(&zero, &zero);
  for (long k = 0; k < N; ++k) {
    rig.sense(&zero, &zero);
    gap[static_cast<std::size_t>(k)] = rig.relative_displacement(0);
    const double u = k % 10000 == 0 ? 1.0 : 0.0;
    rig.actuate(&u);
    rig.advance(&zero, &zero, &zero, &zero);
  }
  return gap;
}

// Damped natural frequency (Hz) of the drifting plant at t: sqrt(k(t)/m - (c/2m)^2) / (2 pi).
double drifting_frequency(double t) {
  const SimulationConfig c = quiet_paper();
  const double m = c.plant.M(0, 0), k = c.plant.K(0, 0) * (1.0 + kDrift * t / kDuration), d = c.plant.C(0, 0);
  return std::sqrt(k / m - 0.25 * d * d / (m * m)) / (2.0 * pi);
}

// Half-periods between the free decay's zero crossings (linear interpolation) in [t0, t1): the
// frequency 1 / (2 dt) against the closed form at their midpoint. Returns the largest relative error.
double frequency_error(const std::vector<double>& gap, double t0, double t1, double fs, int* crossings) {
  std::vector<double> zc;
  for (std::size_t k = static_cast<std::size_t>(t0 * fs); k + 1 < static_cast<std::size_t>(t1 * fs); ++k)
    if ((gap[k] < 0.0) != (gap[k + 1] < 0.0))
      zc.push_back((static_cast<double>(k) + gap[k] / (gap[k] - gap[k + 1])) / fs);
  double worst = 0.0;
  for (std::size_t i = 1; i < zc.size(); ++i) {
    const double f = 0.5 / (zc[i] - zc[i - 1]), want = drifting_frequency(0.5 * (zc[i] + zc[i - 1]));
    worst = std::max(worst, std::abs(f / want - 1.0));
  }
  *crossings = static_cast<int>(zc.size());
  return worst;
}

// The natural frequency follows K(t) on both integrators (-19 %: from 12 Hz to 10.8 Hz at the end;
// a constant K would stay at 12 Hz, 11 % off the closed form at the end). Each 1-s decay's
// half-periods, 0.1 s after its kick. With -0.1 % the exact integrator's intervals are 0.6 s long,
// 7 periods, as in a day-long run (-10 % over 24 h: 86 s, 1000 periods): there its K is within
// stiffness_drift_step / 2 of the line, and so its frequency within a quarter of it.
void test_natural_frequency_follows(double drift) {
  kDrift = drift;
  Rig exact_rig, rk4_rig;
  const std::vector<double> exact = kicked_gap(Integrator::Exact, exact_rig);
  const std::vector<double> rk4 = kicked_gap(Integrator::Rk4, rk4_rig);
  if (exact.empty() || rk4.empty()) return;
  const double fs = 10000.0;
  double worst_exact = 0.0, worst_rk4 = 0.0;
  for (int s = 0; s < static_cast<int>(kDuration); ++s) {
    int ne = 0, nr = 0;
    worst_exact = std::max(worst_exact, frequency_error(exact, s + 0.1, s + 1.0, fs, &ne));
    worst_rk4 = std::max(worst_rk4, frequency_error(rk4, s + 0.1, s + 1.0, fs, &nr));
    CHECK(ne >= 19);  // ~21 half-periods a second at 10.8-12 Hz
    CHECK(nr >= 19);
  }
  int n = 0;
  const double end_error = frequency_error(exact, kDuration - 0.9, kDuration, fs, &n);
  std::printf("  drift %g: natural frequency %.4f Hz at t = 0, %.4f Hz at the end (closed form); worst relative "
              "error of the half-periods exact %.2e, rk4 %.2e (end second: %.2e)\n",
              drift, drifting_frequency(0.0), drifting_frequency(kDuration), worst_exact, worst_rk4, end_error);
  // Measured: 1.3e-7 on both at -19 % (the exact intervals, 31 samples, are a fifteenth of a
  // half-period); at -0.1 % rk4 6e-8 and exact 2.3e-5, its piecewise K. Bounds: rk4 and short
  // intervals 10x the measured, long ones the closed-form bound.
  const bool long_intervals = std::abs(drift) < 0.01;
  CHECK(worst_exact < (long_intervals ? 0.25 * Rig::stiffness_drift_step + 1e-6 : 2e-6));
  CHECK(worst_rk4 < 2e-6);
  if (!long_intervals) CHECK(drifting_frequency(kDuration) < 0.91 * drifting_frequency(0.0));

  // Open loop, exact against RK4 sample by sample: the piecewise K costs nothing visible.
  double diff = 0.0, peak = 0.0;
  for (std::size_t k = 0; k < exact.size(); ++k) {
    diff = std::max(diff, std::abs(exact[k] - rk4[k]));
    peak = std::max(peak, std::abs(rk4[k]));
  }
  std::printf("  open loop: max |gap exact - gap rk4| = %.3g of a %.3g m peak (%.2e)\n", diff, peak, diff / peak);
  // Measured 8e-8 at -19 %; at -0.1 % the piecewise K's phase: 2.3e-5 of the frequency over a
  // decay's ~10 periods, 1.5e-4.
  CHECK(diff < (long_intervals ? 2e-3 : 3e-6) * peak);

  // The documented intervals: L = floor(T fs 1e-4 / |d|) samples, one re-discretisation entering each.
  const double L = std::floor(kDuration * fs * Rig::stiffness_drift_step / std::abs(kDrift));
  const double intervals = std::ceil(kDuration * fs / L);
  std::printf("  exact: %llu re-discretisations (intervals of %.0f samples); K at the end x %.6f\n",
              static_cast<unsigned long long>(exact_rig.stiffness_updates()), L, exact_rig.stiffness_scale());
  CHECK_EQ(static_cast<double>(exact_rig.stiffness_updates()), intervals - 1.0);
  CHECK_NEAR(exact_rig.stiffness_scale(), 1.0 + kDrift, 0.5 * Rig::stiffness_drift_step + 1e-12);
}

// With no drift nothing is re-discretised and K keeps its value.
void test_no_drift_is_constant() {
  kDrift = -0.19;
  SimulationConfig c = quiet_paper();
  c.plant.stiffness_drift = 0.0;
  c.duration = 0.0;  // not needed without a drift
  Rig rig;
  CHECK(rig.configure(c.rig()).ok());
  const double zero = 0.0;
  rig.start(&zero, &zero);
  for (int k = 0; k < 1000; ++k) {
    rig.sense(&zero, &zero);
    rig.actuate(&zero);
    rig.advance(&zero, &zero, &zero, &zero);
  }
  CHECK_EQ(rig.stiffness_updates(), std::uint64_t{0});
  CHECK_EQ(rig.stiffness_scale(), 1.0);
}

double rms(const Eigen::VectorXd& v) { return std::sqrt(v.squaredNorm() / static_cast<double>(v.size())); }

// Closed loop (paper-10hz, Coulomb friction: the stuck modes and their ladders re-discretised too,
// no noise, ideal converters: the deterministic loop test_sim_exact compares), -5 % over 20 s (500
// re-discretisations of the friction ladders, 0.8 s):
// the exact integrator agrees with RK4 as closely as it does without a drift.
void test_closed_loop_agrees_with_rk4() {
  SimulationConfig c = SimulationConfig::paper_10hz();
  c.sensors.gap_noise_density = c.sensors.geophone_noise_density = 0.0;
  c.sensors.quantise = false;
  c.duration = 20.0;
  c.plant.stiffness_drift = -0.05;
  SimulationResult e, k;
  CHECK(run(c, e).ok());
  c.integrator = Integrator::Rk4;
  CHECK(run(c, k).ok());
  if (e.t.size() == 0 || k.t.size() == 0) return;
  const Eigen::Index m = e.t.size() / 4, last = e.t.size() - 1;
  const double re = rms(e.platform_velocity.col(0).tail(m)) / rms(e.target_velocity.col(0).tail(m));
  const double rr = rms(k.platform_velocity.col(0).tail(m)) / rms(k.target_velocity.col(0).tail(m));
  std::printf("  closed loop, -5 %% over 20 s: ratio exact %.6f rk4 %.6f; k-hat %.3f / %.3f (true %.1f -> %.1f)\n", re,
              rr, e.params(last, 0), k.params(last, 0), c.plant.K(0, 0), 0.95 * c.plant.K(0, 0));
  // Measured: 8e-6 and 1.5e-5 (test_sim_exact's case without the drift: 1e-5, 2e-5); its bounds.
  CHECK_REL(re, rr, 1e-4);
  CHECK_REL(e.params(last, 0), k.params(last, 0), 1e-3);
  // The drift is seen: the same loop without it ends elsewhere.
  c.integrator = Integrator::Exact;
  c.plant.stiffness_drift = 0.0;
  SimulationResult flat;
  CHECK(run(c, flat).ok());
  if (flat.t.size() == 0) return;
  const double rf = rms(flat.platform_velocity.col(0).tail(m)) / rms(flat.target_velocity.col(0).tail(m));
  std::printf("  without the drift: ratio %.6f, k-hat %.3f\n", rf, flat.params(last, 0));
  CHECK(std::abs(flat.params(last, 0) - e.params(last, 0)) > 100.0 * std::abs(e.params(last, 0) - k.params(last, 0)));
}

void test_refused() {
  kDrift = -0.19;
  SimulationConfig c = quiet_paper();
  SimulationResult r;
  for (double bad : {-1.0, -2.0, 100.5, 1e300, std::nan(""), HUGE_VAL}) {
    c.plant.stiffness_drift = bad;
    const ConfigStatus s = run(c, r);
    CHECK(!s.ok());
    CHECK_EQ(std::string(s.field), std::string("plant.stiffness_drift"));
  }
  // A state-space plant has no K.
  c.plant.stiffness_drift = -0.1;
  c.plant.ss_A = (Eigen::MatrixXd(2, 2) << 0.0, 1.0, -5685.0, -4.5).finished();
  c.plant.ss_B = (Eigen::MatrixXd(2, 3) << 0.0, 0.0, 0.0, 1.0, 5685.0, 4.5).finished();
  c.plant.ss_C = (Eigen::MatrixXd(2, 2) << 1.0, 0.0, 0.0, 1.0).finished();
  c.plant.friction.setZero();
  ConfigStatus s = c.plant.validate();
  CHECK_EQ(std::string(s.field), std::string("plant.stiffness_drift"));
  // A bare rig with a drift needs the run's length.
  c = quiet_paper();
  RigConfig rc = c.rig();
  rc.duration = 0.0;
  Rig rig;
  s = rig.configure(rc);
  CHECK(!s.ok());
  CHECK_EQ(std::string(s.field), std::string("duration"));
}

}  // namespace

int main() {
  test_refused();
  test_no_drift_is_constant();
  test_natural_frequency_follows(-0.19);
  test_natural_frequency_follows(-0.001);
  test_closed_loop_agrees_with_rk4();
  return check_summary("test_sim_drift");
}
