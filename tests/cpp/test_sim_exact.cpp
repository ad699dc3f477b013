// The exact per-sample integrator (rig.hpp) against the RK4 reference and against closed forms:
// agreement on paper-10hz and each friction law, Karnopp stick (a stuck platform stays stuck,
// exactly), the exact noise covariance through the anti-aliasing filter, the streamed base motion
// against the whole-record generator, decimated and subset records, reproducibility from the seed.
#include <skyreach/sim/simulation.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "check.hpp"

using namespace skyreach;
using namespace skyreach::sim;

namespace {

double rms(const Eigen::VectorXd& v) { return std::sqrt(v.squaredNorm() / static_cast<double>(v.size())); }

// Platform / target rms velocity over the last `fraction` of the record.
double tail_ratio(const SimulationResult& r, double fraction) {
  const Eigen::Index N = r.platform_velocity.rows(), m = static_cast<Eigen::Index>(fraction * static_cast<double>(N));
  return rms(r.platform_velocity.col(0).tail(m)) / rms(r.target_velocity.col(0).tail(m));
}

SimulationResult run_ok(const SimulationConfig& c) {
  SimulationResult r;
  const ConfigStatus s = run(c, r);
  if (!s) std::fprintf(stderr, "refused: %s: %s\n", s.field, s.message);
  CHECK(s.ok());
  return r;
}

// paper-10hz: the exact integrator and RK4 (10 steps a sample) agree on what the paper measures.
// Compared on the same deterministic loop, without sensor noise and with ideal converters: the two
// integrators draw the noise differently by construction (once per sample with the exact
// covariance, or held per RK4 step; test_noise_covariance checks that path), and with 16-bit ADCs
// and a 14-bit DAC a difference of 1e-10 flips one code somewhere and the quantised loop then
// follows another, statistically equal, trajectory (measured: a 0.2 % spread of the ratio between
// RK4 at 10, 40 and 160 steps). What remains is RK4's truncation error (~(w h)^4 for the 3 kHz
// filters) and its sgn() chatter at the stops: measured below 1e-5 on the ratio and 2e-5 on k-hat;
// the bounds (1e-4, 1e-3 and 1e-4 on the passive amplification) are ten times that.
void test_agrees_with_rk4(FrictionModel model, double ratio_tol, double k_tol) {
  SimulationConfig c = SimulationConfig::paper_10hz();
  c.plant.friction_model = model;
  c.sensors.gap_noise_density = c.sensors.geophone_noise_density = 0.0;
  c.sensors.quantise = false;
  c.duration = 20.0;
  SimulationResult exact = run_ok(c);
  c.integrator = Integrator::Rk4;
  SimulationResult rk4 = run_ok(c);
  if (exact.t.size() == 0 || rk4.t.size() == 0) return;
  const double re = tail_ratio(exact, 0.25), rr = tail_ratio(rk4, 0.25);
  std::printf(
      "  %-8s ratio exact %.5f rk4 %.5f (%.3f %%); k-hat %.2f vs %.2f (%.3f %%); events %llu, sub-stepped %llu\n",
      to_string(model), re, rr, 100.0 * (re / rr - 1.0), exact.params(exact.params.rows() - 1, 0),
      rk4.params(rk4.params.rows() - 1, 0),
      100.0 * (exact.params(exact.params.rows() - 1, 0) / rk4.params(rk4.params.rows() - 1, 0) - 1.0),
      static_cast<unsigned long long>(exact.friction_events),
      static_cast<unsigned long long>(exact.substepped_samples));
  CHECK_REL(re, rr, ratio_tol);
  CHECK_REL(exact.params(exact.params.rows() - 1, 0), rk4.params(rk4.params.rows() - 1, 0), k_tol);
  // Passive (before the engage at 5 s): the platform's amplification of the base.
  const Eigen::Index a = 25000, b = 50000;
  const double pe =
      rms(exact.platform_velocity.col(0).segment(a, b - a)) / rms(exact.base_velocity.col(0).segment(a, b - a));
  const double pr =
      rms(rk4.platform_velocity.col(0).segment(a, b - a)) / rms(rk4.base_velocity.col(0).segment(a, b - a));
  CHECK_REL(pe, pr, 1e-4);
}

// Karnopp: a platform whose friction holds it against the base's inertial force moves with the
// base, exactly: zero relative velocity on every sample, a constant gap. RK4's sgn() chatters there.
void test_stuck_stays_stuck() {
  SimulationConfig c = SimulationConfig::paper_10hz();
  c.plant.friction = Eigen::VectorXd::Constant(1, 0.5);  // N; the base's pull is m A w^2 = 4e-3 N
  c.excitation.amplitude = 1e-6;
  c.excitation.ambient_rms = 0.0;
  c.engage_at = -1.0;
  c.duration = 1.0;
  SimulationResult r = run_ok(c);
  if (r.t.size() == 0) return;
  const Eigen::VectorXd vrel = r.platform_velocity.col(0) - r.base_velocity.col(0);
  const double gap_span = r.relative_displacement.col(0).maxCoeff() - r.relative_displacement.col(0).minCoeff();
  std::printf("  stuck: max |x' - x0'| %.3g m/s, gap span %.3g m (exact)\n", vrel.cwiseAbs().maxCoeff(), gap_span);
  CHECK(vrel.cwiseAbs().maxCoeff() <= 1e-15);
  CHECK(gap_span <= 1e-18);
  c.integrator = Integrator::Rk4;
  SimulationResult k = run_ok(c);
  if (k.t.size() == 0) return;
  const double chatter = (k.platform_velocity.col(0) - k.base_velocity.col(0)).cwiseAbs().maxCoeff();
  std::printf("  stuck: max |x' - x0'| %.3g m/s (rk4, sgn chatters by ~F h / m = 5e-6)\n", chatter);
  CHECK(chatter > 1e-7);
}

// Stick-slip: with a base pull above the static level the platform alternates between sticking and
// sliding; the exact integrator's motion agrees with RK4 at a fine step (100 per sample).
void test_stick_slip() {
  SimulationConfig c = SimulationConfig::paper_10hz();
  c.plant.friction = Eigen::VectorXd::Constant(1, 0.1);
  c.excitation.amplitude = 3e-5;  // pull m A w^2 = 0.12 N > 0.1 N
  c.excitation.ambient_rms = 0.0;
  c.sensors.gap_noise_density = c.sensors.geophone_noise_density = 0.0;
  c.engage_at = -1.0;
  c.duration = 2.0;
  SimulationResult e = run_ok(c);
  c.integrator = Integrator::Rk4;
  c.substeps = 100;
  SimulationResult k = run_ok(c);
  if (e.t.size() == 0 || k.t.size() == 0) return;
  const Eigen::VectorXd ve = e.platform_velocity.col(0) - e.base_velocity.col(0);
  const Eigen::VectorXd vk = k.platform_velocity.col(0) - k.base_velocity.col(0);
  const long stuck = static_cast<long>((ve.array().abs() <= 1e-15).count());
  std::printf("  stick-slip: %ld of %ld samples stuck; rms relative velocity exact %.5g rk4 %.5g; events %llu\n", stuck,
              static_cast<long>(ve.size()), rms(ve), rms(vk), static_cast<unsigned long long>(e.friction_events));
  CHECK(stuck > ve.size() / 20);              // it does stick ...
  CHECK(stuck < ve.size() - ve.size() / 20);  // ... and slide
  CHECK_REL(rms(ve), rms(vk), 0.01);
  CHECK_REL(rms(e.relative_displacement.col(0)), rms(k.relative_displacement.col(0)), 0.01);
}

// White noise of one-sided density rho through the anti-aliasing low-pass w^2 / (s^2 + 2 z w s + w^2)
// has variance rho^2 w / (8 z): the gap sensor's sampled reading, the plant at rest.
void test_noise_covariance() {
  for (Integrator integ : {Integrator::Exact, Integrator::Rk4}) {
    SimulationConfig c = SimulationConfig::paper_10hz();
    c.integrator = integ;
    c.excitation.kind = ExcitationKind::None;
    c.excitation.ambient_rms = 0.0;
    c.plant.friction.setZero();
    c.sensors.quantise = false;
    c.sensors.gap_noise_density = 1e-8;
    c.sensors.geophone_noise_density = 0.0;
    c.engage_at = -1.0;
    c.duration = integ == Integrator::Exact ? 20.0 : 4.0;
    SimulationResult r = run_ok(c);
    if (r.t.size() == 0) continue;
    const double w = 2.0 * pi * c.sensors.anti_aliasing_hz, z = c.sensors.anti_aliasing_damping;
    const double want = c.sensors.gap_noise_density * c.sensors.gap_noise_density * w / (8.0 * z);
    const double got = r.measured_relative_displacement.col(0).squaredNorm() / static_cast<double>(r.t.size());
    std::printf("  noise variance (%s): %.5g, closed form %.5g (%.2f %%)\n", to_string(integ), got, want,
                100.0 * (got / want - 1.0));
    // Samples 1e-4 s apart through a 3 kHz filter are nearly independent: the estimate's relative
    // standard error is ~sqrt(2 / N) (0.3 % exact, 0.7 % RK4); RK4's held noise loses ~0.3 %.
    CHECK_REL(got, want, 0.03);
  }
}

// The base motion generated as the loop runs equals the whole-record generator, bit for bit, and
// the sine's rotation stays on the exact sine (1e-12 of the amplitude over 1e5 samples).
void test_streamed_base_motion() {
  for (ExcitationKind kind : {ExcitationKind::Sine, ExcitationKind::Random, ExcitationKind::Recorded}) {
    ExcitationConfig e;
    e.kind = kind;
    const Eigen::Index n = 2, N = 5000;
    Eigen::MatrixXd rec = Eigen::MatrixXd::Zero(N, n);
    for (Eigen::Index k = 0; k < N; ++k) rec(k, 0) = rec(k, 1) = 1e-6 * std::sin(0.01 * static_cast<double>(k));
    const Eigen::MatrixXd* recp = kind == ExcitationKind::Recorded ? &rec : nullptr;
    Eigen::MatrixXd X, V;
    CHECK(generate_base_motion(e, n, 1e4, N, 7, recp, nullptr, X, V).ok());
    BaseMotion b;
    CHECK(b.configure(e, n, 1e4, 7, recp, nullptr).ok());
    double x[2], v[2];
    double worst = 0.0;
    for (Eigen::Index k = 0; k < N; ++k) {
      b.next(x, v);
      for (Eigen::Index i = 0; i < n; ++i)
        worst = std::max({worst, std::abs(x[i] - X(k, i)), std::abs(v[i] - V(k, i))});
    }
    CHECK_EQ(worst, 0.0);
    if (kind == ExcitationKind::Sine) {
      ExcitationConfig pure = e;
      pure.ambient_rms = 0.0;
      BaseMotion p;
      CHECK(p.configure(pure, 1, 1e4, 7).ok());
      double err = 0.0;
      for (Eigen::Index k = 0; k < 100000; ++k) {
        p.next(x, v);
        const double arg = 2.0 * pi * pure.frequency_hz * static_cast<double>(k) * 1e-4 + pure.phase;
        err = std::max(err, std::abs(x[0] - pure.amplitude * std::sin(arg)));
      }
      CHECK(err <= 1e-12 * pure.amplitude);
    }
  }
}

// record_every = m keeps rows k = 0, m, 2m, ... of the full record, equal; a subset only its channels.
void test_records() {
  SimulationConfig c = SimulationConfig::paper_10hz();
  c.duration = 1.0;
  c.engage_at = 0.3;
  SimulationResult full = run_ok(c);
  c.record_every = 7;
  SimulationResult dec = run_ok(c);
  if (full.t.size() == 0 || dec.t.size() == 0) return;
  CHECK_EQ(dec.t.size(), (full.t.size() + 6) / 7);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < dec.t.size(); ++i) {
    worst = std::max(worst, std::abs(dec.t(i) - full.t(7 * i)));
    worst = std::max(worst, (dec.platform_velocity.row(i) - full.platform_velocity.row(7 * i)).cwiseAbs().maxCoeff());
    worst = std::max(worst, (dec.params.row(i) - full.params.row(7 * i)).cwiseAbs().maxCoeff());
    worst = std::max(worst, (dec.measured_relative_displacement.row(i) - full.measured_relative_displacement.row(7 * i))
                                .cwiseAbs()
                                .maxCoeff());
    CHECK(dec.status(i) == full.status(7 * i));
  }
  CHECK_EQ(worst, 0.0);
  c.record_every = 1;
  c.record = {"platform_velocity", "params"};
  SimulationResult sub = run_ok(c);
  CHECK_EQ(sub.platform_velocity.rows(), full.t.size());
  CHECK_EQ(sub.params.rows(), full.t.size());
  CHECK_EQ(sub.t.size(), 0);
  CHECK_EQ(sub.sigma.rows(), 0);
  CHECK_EQ((sub.platform_velocity - full.platform_velocity).cwiseAbs().maxCoeff(), 0.0);
  c.record = {"no_such_channel"};
  SimulationResult bad;
  const ConfigStatus s = run(c, bad);
  CHECK(!s.ok());
  CHECK(std::string(s.field) == "simulation.record");
  c.record.clear();
  c.record_every = 0;
  CHECK(std::string(run(c, bad).field) == "simulation.record_every");
}

// The same seed gives the same run, bit for bit; another seed another noise realisation.
void test_reproducible() {
  SimulationConfig c = SimulationConfig::paper_10hz();
  c.duration = 1.0;
  c.engage_at = 0.2;
  SimulationResult a = run_ok(c), b = run_ok(c);
  c.seed = 2;
  SimulationResult d = run_ok(c);
  if (a.t.size() == 0 || b.t.size() == 0 || d.t.size() == 0) return;
  CHECK_EQ((a.platform_velocity - b.platform_velocity).cwiseAbs().maxCoeff(), 0.0);
  CHECK_EQ((a.params - b.params).cwiseAbs().maxCoeff(), 0.0);
  CHECK_EQ((a.measured_velocity - b.measured_velocity).cwiseAbs().maxCoeff(), 0.0);
  CHECK((a.measured_relative_displacement - d.measured_relative_displacement).cwiseAbs().maxCoeff() > 0.0);
}

// The channel table and its index constants name the same channels.
void test_channel_table() {
  const char* names[] = {"t",
                         "base_displacement",
                         "base_velocity",
                         "platform_displacement",
                         "platform_velocity",
                         "measured_velocity",
                         "corrected_velocity",
                         "relative_displacement",
                         "measured_relative_displacement",
                         "sigma",
                         "control",
                         "applied_control",
                         "params",
                         "target_displacement",
                         "target_velocity",
                         "measured_base_velocity",
                         "regressor_displacement",
                         "regressor_relative_velocity",
                         "regressor_mass_signal",
                         "regressor_friction_signal",
                         "reference_displacement",
                         "reference_velocity",
                         "engaged",
                         "status",
                         "fault"};
  CHECK_EQ(static_cast<int>(sizeof names / sizeof names[0]), channel_count);
  CHECK_EQ(find_channel("params"), static_cast<int>(channel::params));
  CHECK_EQ(find_channel("status"), static_cast<int>(channel::status));
  CHECK_EQ(find_channel("reference_velocity"), static_cast<int>(channel::reference_velocity));
  CHECK_EQ(find_channel("fault"), static_cast<int>(channel::fault));
  for (int i = 0; i < channel_count; ++i) CHECK_EQ(find_channel(names[i]), i);
}

// A plant given as a state-space model runs like the same plant given by M, C, K (paper-10hz
// without friction). A state-space plant starts at q = 0, the M, C, K one moving with the base:
// the same start for a base that starts at rest, x0 = A (1 - cos w t), x0' = A w sin w t.
void test_state_space_plant() {
  SimulationConfig c = SimulationConfig::paper_10hz();
  c.plant.friction.setZero();
  c.excitation.kind = ExcitationKind::Recorded;
  c.excitation.ambient_rms = 0.0;
  const Eigen::Index N = 120000;
  Eigen::MatrixXd x0(N, 1), v0(N, 1);
  const double w = 2.0 * pi * 10.0, A = 5e-6;
  for (Eigen::Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) * 1e-4;
    x0(k, 0) = A * (1.0 - std::cos(w * t));
    v0(k, 0) = A * w * std::sin(w * t);
  }
  auto run_with = [&](const SimulationConfig& cfg) {
    SimulationResult r;
    const ConfigStatus s = run(cfg, r, &x0, &v0);
    if (!s) std::fprintf(stderr, "refused: %s: %s\n", s.field, s.message);
    CHECK(s.ok());
    return r;
  };
  SimulationResult mck = run_with(c);
  const double m = c.plant.M(0, 0), k = c.plant.K(0, 0), d = c.plant.C(0, 0);
  PlantConfig ss;
  ss.B = c.plant.B;
  ss.ss_A.resize(2, 2);
  ss.ss_A << 0.0, 1.0, -k / m, -d / m;
  ss.ss_B.resize(2, 3);  // inputs [u; x0; x0']
  ss.ss_B << 0.0, 0.0, 0.0, 1.0 / m, k / m, d / m;
  ss.ss_C.resize(2, 2);  // outputs [gap; velocity]
  ss.ss_C << 1.0, 0.0, 0.0, 1.0;
  ss.ss_D.resize(2, 3);
  ss.ss_D << 0.0, -1.0, 0.0, 0.0, 0.0, 0.0;
  c.plant = ss;
  SimulationResult r = run_with(c);
  if (mck.t.size() == 0 || r.t.size() == 0) return;
  const double rm = tail_ratio(mck, 0.3), rs = tail_ratio(r, 0.3);
  std::printf("  state-space plant: ratio %.6f vs M, C, K %.6f; k-hat %.3f vs %.3f\n", rs, rm,
              r.params(r.params.rows() - 1, 0), mck.params(mck.params.rows() - 1, 0));
  // The same model in two formulations: they differ by rounding only.
  CHECK_REL(rs, rm, 1e-9);
  CHECK_REL(r.params(r.params.rows() - 1, 0), mck.params(mck.params.rows() - 1, 0), 1e-9);
  CHECK(std::isnan(r.true_params(0)));
  // Refused with the matrix named.
  c.plant.ss_B.resize(2, 2);
  SimulationResult bad;
  CHECK(std::string(run(c, bad, &x0, &v0).field) == "plant.ss_B");
}

// A flexible mode the sensors see: with an enormous modal mass it is invisible (the run equals
// the rigid plant's), with a light one the geophone sees its resonance.
void test_flexible_mode() {
  SimulationConfig c = SimulationConfig::paper_10hz();
  c.duration = 6.0;
  SimulationResult rigid = run_ok(c);
  c.plant.mode_frequency_hz = Eigen::VectorXd::Constant(1, 180.0);
  c.plant.mode_damping = Eigen::VectorXd::Constant(1, 0.005);
  c.plant.mode_mass = Eigen::VectorXd::Constant(1, 1e12);
  c.plant.mode_dof = {0};
  SimulationResult heavy = run_ok(c);
  if (rigid.t.size() == 0 || heavy.t.size() == 0) return;
  CHECK((heavy.platform_velocity - rigid.platform_velocity).cwiseAbs().maxCoeff() <=
        1e-9 * rigid.platform_velocity.cwiseAbs().maxCoeff());
  c.plant.mode_dof = {1};
  SimulationResult bad;
  CHECK(std::string(run(c, bad).field) == "plant.mode_dof");
  c.plant.mode_dof = {0};
  c.plant.mode_mass = Eigen::VectorXd::Constant(1, 0.0);
  CHECK(std::string(run(c, bad).field) == "plant.mode_mass");
}
}  // namespace

int main() {
  test_state_space_plant();
  test_flexible_mode();
  test_channel_table();
  test_streamed_base_motion();
  test_records();
  test_reproducible();
  test_noise_covariance();
  test_stuck_stays_stuck();
  test_stick_slip();
  test_agrees_with_rk4(FrictionModel::Coulomb, 1e-4, 1e-3);
  test_agrees_with_rk4(FrictionModel::Stribeck, 1e-4, 1e-3);
  test_agrees_with_rk4(FrictionModel::LuGre, 1e-4, 1e-3);
  return check_summary("test_sim_exact");
}
