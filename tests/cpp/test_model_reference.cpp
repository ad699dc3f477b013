// Model-reference controller: validation ("law." prefix, tracking_bandwidth_hz, its geophone
// condition), e = s = 0 at engage, the law itself, faults, saturation, the adaptation flag, the
// reference model's accuracy in double and float, and a closed loop on a simulated SDOF plant under a
// 10 Hz base sine: the platform converges to the reference model (and the ideal skyhook) as the
// analysis on s = 0 predicts, and k-hat converges toward the plant's stiffness.
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>

#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>

#include "check.hpp"
#include "controller_fixtures.hpp"
#include "status_checks.hpp"
#include "phasor.hpp"

using namespace skyreach;
using skyreach::testing::phasor;
using skyreach::testing::tone_amplitude;
using V1 = Eigen::Matrix<double, 1, 1>;
using cd = std::complex<double>;

namespace {

V1 v1(double x) {
  V1 v;
  v(0) = x;
  return v;
}

template <typename Mutate>
void expect_refused(const char* field, Mutate mutate) {
  DynamicModelReferenceConfig c = DynamicModelReferenceConfig::paper(1);
  mutate(c);
  DynamicModelReferenceController ctl;
  const ConfigStatus s = ctl.configure(c);
  if (!CHECK(skyreach_test::refused_on(s, field))) std::printf("  (refusal expected on %s)\n", field);
  CHECK(!ctl.configured());
  CHECK_EQ(ctl.step(v1(0.0), v1(0.0), v1(0.0)), StepStatus::NotConfigured);
  CHECK(ctl.output().isZero());
}

// ---- a plant for the closed loop: m x'' + c (x' - x0') + k (x - x0) = u, raw geophone (eq. 15) ----
struct SdofRig {
  double m = 1.0, k = 0.0, c = 0.0;
  double wg = 2.0 * pi * 5.0, zg = 0.7;          // the raw geophone the controller's correction assumes
  double amplitude = 5e-6, w = 2.0 * pi * 10.0;  // base sine x0 = A sin(w t)
  double y[4] = {0.0, 0.0, 0.0, 0.0};            // x, x', geophone states (a, a')

  static SdofRig paper() {  // m = 1 kg, 12 Hz, zeta 0.03, no friction
    SdofRig r;
    r.k = r.m * std::pow(2.0 * pi * 12.0, 2);
    r.c = 2.0 * 0.03 * std::sqrt(r.k * r.m);
    return r;
  }
  double x0(double t) const { return amplitude * std::sin(w * t); }
  double v0(double t) const { return amplitude * w * std::cos(w * t); }
  // Geophone s^2/(s^2 + 2 zg wg s + wg^2) x': with a'' + 2 zg wg a' + wg^2 a = x', it reads a''.
  double geophone(const double* s) const { return s[1] - wg * wg * s[2] - 2.0 * zg * wg * s[3]; }
  void derivative(double t, const double* s, double u, double* ds) const {
    ds[0] = s[1];
    ds[1] = (u - c * (s[1] - v0(t)) - k * (s[0] - x0(t))) / m;
    ds[2] = s[3];
    ds[3] = s[1] - wg * wg * s[2] - 2.0 * zg * wg * s[3];
  }
  // One RK4 step of h with u held (zero-order hold).
  void step(double t, double h, double u) {
    double k1[4], k2[4], k3[4], k4[4], tmp[4];
    derivative(t, y, u, k1);
    for (int i = 0; i < 4; ++i) tmp[i] = y[i] + 0.5 * h * k1[i];
    derivative(t + 0.5 * h, tmp, u, k2);
    for (int i = 0; i < 4; ++i) tmp[i] = y[i] + 0.5 * h * k2[i];
    derivative(t + 0.5 * h, tmp, u, k3);
    for (int i = 0; i < 4; ++i) tmp[i] = y[i] + h * k3[i];
    derivative(t + h, tmp, u, k4);
    for (int i = 0; i < 4; ++i) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
};

struct LoopRecord {
  Eigen::MatrixXd rows;  // samples x {platform x', reference v_m, base x0'}
  Eigen::Vector4d final_estimates;
  int faults = 0;
};

// Closes the loop at fs for `duration` s, engaging at `engage_at`. ideal_velocity: the "geophone"
// input is the true x' (use with geophone_correction off), else the simulated raw geophone.
template <typename Ctl>
LoopRecord run_loop(const SdofModelReferenceConfig& cfg, bool ideal_velocity, double duration, double engage_at) {
  using S = typename Ctl::DofVec::Scalar;
  Ctl ctl;
  LoopRecord rec;
  if (!CHECK(ctl.configure(cfg).ok())) return rec;
  SdofRig rig = SdofRig::paper();
  const double fs = cfg.law.sample_rate_hz, T = 1.0 / fs;
  const Eigen::Index N = static_cast<Eigen::Index>(duration * fs);
  rec.rows.resize(N, 3);
  Eigen::Matrix<S, 1, 1> d, g, b;
  for (Eigen::Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) * T;
    if (k == static_cast<Eigen::Index>(engage_at * fs)) ctl.engage();
    d(0) = static_cast<S>(rig.y[0] - rig.x0(t));
    g(0) = static_cast<S>(ideal_velocity ? rig.y[1] : rig.geophone(rig.y));
    b(0) = static_cast<S>(rig.v0(t));
    if (is_fault(ctl.step(d, g, b))) ++rec.faults;
    rec.rows(k, 0) = rig.y[1];
    rec.rows(k, 1) = static_cast<double>(ctl.reference_velocity()(0));
    rec.rows(k, 2) = rig.v0(t);
    rig.step(t, T, static_cast<double>(ctl.output()(0)));
  }
  rec.final_estimates = ctl.estimates().template cast<double>();
  return rec;
}

// Phasors at the base frequency over the last `window` seconds.
struct Phasors {
  cd platform, reference, base;
};
Phasors last_phasors(const LoopRecord& r, double f_hz, double fs, double window) {
  const Eigen::Index N = r.rows.rows(), first = N - static_cast<Eigen::Index>(window * fs);
  return {phasor(r.rows, 0, f_hz, fs, first, N), phasor(r.rows, 1, f_hz, fs, first, N),
          phasor(r.rows, 2, f_hz, fs, first, N)};
}

}  // namespace

int main() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  // ---- every invalid configuration is refused with its field named ("law." for shared ones) ----
  expect_refused("law.kd", [](DynamicModelReferenceConfig& c) { c.law.kd(0, 0) = -3000.0; });
  expect_refused("law.P", [](DynamicModelReferenceConfig& c) { c.law.P(2, 2) = -1.0; });
  expect_refused("law.P", [](DynamicModelReferenceConfig& c) { c.law.P = Eigen::MatrixXd::Identity(3, 3); });
  expect_refused("law.target_damping", [](DynamicModelReferenceConfig& c) { c.law.target_damping(0) = 0.0; });
  expect_refused("law.sample_rate_hz", [](DynamicModelReferenceConfig& c) { c.law.sample_rate_hz = -1.0; });
  expect_refused("law.B", [](DynamicModelReferenceConfig& c) { c.law.B(0, 0) = 0.0; });
  expect_refused("law.output_max", [](DynamicModelReferenceConfig& c) { c.law.output_max(0) = -20.0; });
  expect_refused("law.initial_estimates", [&](DynamicModelReferenceConfig& c) { c.law.initial_estimates(1) = nan; });
  expect_refused("law.relative_velocity_pole_hz",
                 [](DynamicModelReferenceConfig& c) { c.law.sample_rate_hz = 5000.0; });  // 1.5 kHz > fs/4
  expect_refused("tracking_bandwidth_hz", [](DynamicModelReferenceConfig& c) { c.tracking_bandwidth_hz(0) = -10.0; });
  expect_refused("tracking_bandwidth_hz", [](DynamicModelReferenceConfig& c) { c.tracking_bandwidth_hz(0) = 0.0; });
  expect_refused("tracking_bandwidth_hz", [&](DynamicModelReferenceConfig& c) { c.tracking_bandwidth_hz(0) = nan; });
  expect_refused("tracking_bandwidth_hz",
                 [](DynamicModelReferenceConfig& c) { c.tracking_bandwidth_hz = Eigen::VectorXd::Constant(2, 10.0); });
  expect_refused("tracking_bandwidth_hz", [](DynamicModelReferenceConfig& c) { c.tracking_bandwidth_hz(0) = 600.0; });
  {
    // Above fs/20: the message says the limit and the rate that would allow it.
    DynamicModelReferenceConfig c = DynamicModelReferenceConfig::paper(1);
    c.tracking_bandwidth_hz(0) = 600.0;
    DynamicModelReferenceController ctl;
    const ConfigStatus s = ctl.configure(c);
    CHECK(s.code == ConfigCode::SampleRateTooLow);
    CHECK(std::string(s.message).find("12000") != std::string::npos);
  }
  // This law's geophone condition is Lambda > omega_g / (2 zeta_g), not eq. (17).
  {
    DynamicModelReferenceConfig c = DynamicModelReferenceConfig::paper(1);
    c.law.geophone_correction = false;  // raw 5 Hz, zeta 0.7: needs > 3.571 Hz (eq. 17 would refuse it)
    DynamicModelReferenceController ctl;
    CHECK(ctl.configure(c).ok());
    CHECK(ctl.tracking_stability_of(0).stable());
    CHECK_NEAR(ctl.tracking_stability_of(0).ratio, 2.0, 1e-12);  // 10 Hz / 5 Hz
    CHECK_NEAR(ctl.tracking_stability_of(0).bound, 1.0 / 1.4, 1e-12);
    DynamicController reaching;
    CHECK(reaching.configure(c.law).code == ConfigCode::GeophoneUnstable);
    c.tracking_bandwidth_hz(0) = 3.5;
    const ConfigStatus s = ctl.configure(c);
    CHECK(skyreach_test::refused_on(s, "tracking_bandwidth_hz"));
    CHECK(s.code == ConfigCode::GeophoneUnstable);
    CHECK(std::string(s.message).find("3.571") != std::string::npos);
    CHECK(std::string(s.message).find("law.allow_unstable_geophone") != std::string::npos);
    c.law.allow_unstable_geophone = true;
    CHECK(ctl.configure(c).ok());
    CHECK(!ctl.tracking_stability_of(0).stable());
    // The corrected 0.5 Hz geophone needs > 0.357 Hz.
    c = DynamicModelReferenceConfig::paper(1);
    c.tracking_bandwidth_hz(0) = 0.35;
    CHECK(skyreach_test::refused_on(ctl.configure(c), "tracking_bandwidth_hz"));
    c.tracking_bandwidth_hz(0) = 0.36;
    CHECK(ctl.configure(c).ok());
  }
  // adaptation = false: P's shape is still checked, its definiteness is not.
  {
    DynamicModelReferenceConfig c = DynamicModelReferenceConfig::paper(1);
    c.law.adaptation = false;
    c.law.P(1, 1) = -1.0;
    DynamicModelReferenceController ctl;
    CHECK(ctl.configure(c).ok());
    DynamicController reaching;
    CHECK(reaching.configure(c.law).ok());
    c.law.P = Eigen::MatrixXd::Identity(2, 2);
    CHECK(skyreach_test::refused_on(ctl.configure(c), "law.P"));
    CHECK(skyreach_test::refused_on(reaching.configure(c.law), "P"));
  }
  // A fixed-size controller refuses a configuration of another size.
  {
    SdofModelReferenceController ctl;
    SdofModelReferenceConfig c = SdofModelReferenceConfig::paper();
    c.law.structure.friction = false;
    CHECK(skyreach_test::refused_on(ctl.configure(c), "law.structure"));
  }

  // ---- e = s = 0 exactly at engage; output zero while disengaged ----
  const skyreach_test::InputStream in(30000, 1, 1e4);
  // A base velocity consistent with the stream's relative motion (x0 = -d for a still platform).
  const auto base = [&](int k) { return 5e-6 * 2.0 * pi * 10.0 * std::cos(2.0 * pi * 10.0 * k * 1e-4); };
  SdofModelReferenceController ctl;
  CHECK(ctl.configure(SdofModelReferenceConfig::paper()).ok());
  for (int k = 0; k < 10000; ++k) {
    CHECK_EQ(ctl.step(v1(in.d(k, 0)), v1(in.g(k, 0)), v1(base(k))), StepStatus::Disengaged);
    if (ctl.output()(0) != 0.0) CHECK_EQ(ctl.output()(0), 0.0);
  }
  CHECK(std::abs(ctl.sigma()(0)) > 0.0);
  CHECK(std::abs(ctl.tracking_error()(0)) > 0.0);
  ctl.engage();
  CHECK_EQ(ctl.step(v1(in.d(10000, 0)), v1(in.g(10000, 0)), v1(base(10000))), StepStatus::Ok);
  CHECK_EQ(ctl.tracking_error()(0), 0.0);
  CHECK_EQ(ctl.tracking_error_rate()(0), 0.0);
  CHECK_EQ(ctl.sigma()(0), 0.0);
  CHECK_EQ(ctl.reference_displacement()(0), in.d(10000, 0));
  CHECK_EQ(ctl.reference_velocity()(0), ctl.corrected_velocity()(0));
  CHECK_EQ(ctl.output()(0), 0.0);  // s = 0 and a-hat(0) = 0

  // ---- the laws: x_r'' = v_m' - Lambda e', u = B+ (Y a-hat - kd s), a-hat <- a-hat - T P Y^T s ----
  for (int k = 10001; k < 10100; ++k) ctl.step(v1(in.d(k, 0)), v1(in.g(k, 0)), v1(base(k)));
  {
    const auto a_before = ctl.estimates();
    CHECK_EQ(ctl.step(v1(in.d(10100, 0)), v1(in.g(10100, 0)), v1(base(10100))), StepStatus::Ok);
    const auto& s = ctl.regressor_signals();
    const double lambda = 2.0 * pi * 10.0;
    const SkyhookTarget t = SkyhookTarget::from_hz(1.2, 0.7);
    const double dm = ctl.reference_displacement()(0), vm = ctl.reference_velocity()(0);
    const double e = in.d(10100, 0) - dm, e_rate = ctl.corrected_velocity()(0) - vm;
    CHECK_EQ(ctl.tracking_error()(0), e);
    CHECK_REL(ctl.sigma()(0), e_rate + lambda * e, 1e-12);
    CHECK_REL(ctl.reference_acceleration()(0), -t.cbar() * vm - t.kbar() * dm, 1e-12);
    CHECK_REL(s.mass_signal(0), -t.cbar() * vm - t.kbar() * dm - lambda * e_rate, 1e-12);
    CHECK_EQ(s.displacement(0), in.d(10100, 0));
    const double sig = ctl.sigma()(0);
    const double Ya = a_before(0) * s.displacement(0) + a_before(1) * s.relative_velocity(0) +
                      a_before(2) * s.mass_signal(0) + a_before(3) * s.friction_signal(0);
    CHECK_REL(ctl.output()(0), Ya - 3000.0 * sig, 1e-12);
    const double T = 1e-4, P[] = {1e14, 1e10, 3e8, 1e3};
    const double Y[] = {s.displacement(0), s.relative_velocity(0), s.mass_signal(0), s.friction_signal(0)};
    for (int j = 0; j < 4; ++j)
      CHECK_NEAR(ctl.estimates()(j), a_before(j) - T * P[j] * Y[j] * sig, 1e-12 * (1.0 + std::abs(a_before(j))));
  }

  // ---- NaN/Inf in any input: fault, safe output, states held, re-seated on recovery ----
  {
    const auto a_before = ctl.estimates();
    const double dm = ctl.reference_displacement()(0), vm = ctl.reference_velocity()(0);
    for (double bad : {nan, inf, -inf}) {
      CHECK_EQ(ctl.step(v1(bad), v1(in.g(10101, 0)), v1(base(10101))), StepStatus::InputFault);
      CHECK_EQ(ctl.output()(0), 0.0);
      CHECK_EQ(ctl.step(v1(in.d(10101, 0)), v1(bad), v1(base(10101))), StepStatus::InputFault);
      CHECK_EQ(ctl.step(v1(in.d(10101, 0)), v1(in.g(10101, 0)), v1(bad)), StepStatus::InputFault);
      CHECK(ctl.output().allFinite());
    }
    CHECK((ctl.estimates() - a_before).cwiseAbs().maxCoeff() == 0.0);
    CHECK_EQ(ctl.reference_displacement()(0), dm);
    CHECK_EQ(ctl.reference_velocity()(0), vm);
    CHECK_EQ(ctl.step(v1(in.d(10101, 0)), v1(in.g(10101, 0)), v1(base(10101))), StepStatus::Ok);
    CHECK_EQ(ctl.sigma()(0), 0.0);
    CHECK_EQ(ctl.tracking_error()(0), 0.0);
    // Disengaged after engagement: zero output, a-hat held, the model keeps running.
    ctl.disengage();
    const auto a_held = ctl.estimates();
    CHECK_EQ(ctl.step(v1(in.d(10102, 0)), v1(in.g(10102, 0)), v1(base(10102))), StepStatus::Disengaged);
    CHECK_EQ(ctl.output()(0), 0.0);
    CHECK((ctl.estimates() - a_held).cwiseAbs().maxCoeff() == 0.0);
    ctl.reset();
    CHECK(!ctl.engaged());
    CHECK(ctl.estimates().isZero());
    CHECK_EQ(ctl.reference_displacement()(0), 0.0);
  }
  // HoldLast keeps the last good output; no re-seat when reseat_after_fault is off.
  {
    SdofModelReferenceConfig c = SdofModelReferenceConfig::paper();
    c.law.fault_output = FaultOutput::HoldLast;
    c.law.reseat_after_fault = false;
    SdofModelReferenceController h;
    CHECK(h.configure(c).ok());
    h.engage();
    for (int k = 0; k < 2000; ++k) h.step(v1(in.d(k, 0)), v1(in.g(k, 0)), v1(base(k)));
    const double last = h.output()(0);
    CHECK(last != 0.0);
    CHECK_EQ(h.step(v1(in.d(2000, 0)), v1(in.g(2000, 0)), v1(nan)), StepStatus::InputFault);
    CHECK_EQ(h.output()(0), last);
    CHECK_EQ(h.step(v1(in.d(2000, 0)), v1(in.g(2000, 0)), v1(base(2000))), StepStatus::Ok);
    CHECK(h.sigma()(0) != 0.0);
  }
  // A law that overflows reports a numeric fault, never a non-finite output.
  {
    SdofModelReferenceController h;
    CHECK(h.configure(SdofModelReferenceConfig::paper()).ok());
    h.engage();
    h.step(v1(0.0), v1(0.0), v1(0.0));
    const double huge = overflow_threshold<double>();  // the largest a-hat set_estimates() takes
    CHECK(h.set_estimates(Eigen::Vector4d(huge, huge, 0.0, 0.0)).ok());
    CHECK_EQ(h.step(v1(1.0), v1(1.0), v1(0.0)), StepStatus::NumericFault);
    CHECK(h.output().allFinite());
  }
  // Saturation: clamped, reported, adaptation frozen (unless told otherwise).
  {
    SdofModelReferenceConfig c = SdofModelReferenceConfig::paper();
    c.law.output_min(0) = -0.5;
    c.law.output_max(0) = 0.5;
    SdofModelReferenceController s;
    CHECK(s.configure(c).ok());
    s.engage();
    s.step(v1(0.0), v1(0.0), v1(0.0));
    const auto a_before = s.estimates();
    CHECK_EQ(s.step(v1(0.0), v1(0.01), v1(0.0)), StepStatus::Saturated);  // -kd s ~ -30 V
    CHECK_EQ(s.output()(0), -0.5);
    CHECK((s.estimates() - a_before).cwiseAbs().maxCoeff() == 0.0);
    c.law.freeze_adaptation_when_saturated = false;
    CHECK(s.configure(c).ok());
    s.engage();
    s.step(v1(0.0), v1(0.0), v1(0.0));
    const auto a_unfrozen = s.estimates();
    CHECK_EQ(s.step(v1(1e-6), v1(0.01), v1(0.0)), StepStatus::Saturated);
    CHECK((s.estimates() - a_unfrozen).cwiseAbs().maxCoeff() > 0.0);
  }
  // adaptation = false holds a-hat at a-hat(0) for both controllers, while the output uses it.
  {
    SdofModelReferenceConfig c = SdofModelReferenceConfig::paper();
    c.law.adaptation = false;
    c.law.initial_estimates << 6000.0, 5.0, 1.2, 0.0;
    SdofModelReferenceController mr;
    SdofController reaching;
    CHECK(mr.configure(c).ok());
    CHECK(reaching.configure(c.law).ok());
    mr.engage();
    reaching.engage();
    for (int k = 0; k < 20000; ++k) {
      mr.step(v1(in.d(k, 0)), v1(in.g(k, 0)), v1(base(k)));
      reaching.step(v1(in.d(k, 0)), v1(in.g(k, 0)));
    }
    CHECK(mr.estimates() == c.law.initial_estimates);
    CHECK(reaching.estimates() == c.law.initial_estimates);
    CHECK(std::abs(mr.output()(0)) > 0.0);
  }
  // n DOF with more actuators than DOF: B B+ = I, sizes, p.
  {
    auto law = skyreach_test::make_config<Dynamic, Dynamic, Dynamic>(3, 5, Structure::Symmetric, true);
    DynamicModelReferenceConfig c;
    c.law = law;
    c.tracking_bandwidth_hz = Eigen::VectorXd::Constant(3, 10.0);
    DynamicModelReferenceController m;
    CHECK(m.configure(c).ok());
    CHECK_NEAR((law.B * m.B_pinv() - Eigen::MatrixXd::Identity(3, 3)).cwiseAbs().maxCoeff(), 0.0, 1e-12);
    CHECK_EQ(m.parameters(), Eigen::Index{6 * 3 + 3});
    CHECK_EQ(m.actuators(), Eigen::Index{5});
    Eigen::VectorXd d = Eigen::VectorXd::Zero(3), g = d, b = d;
    m.engage();
    CHECK_EQ(m.step(d, g, b), StepStatus::Ok);
    CHECK(m.sigma().isZero());
  }

  // ---- the reference model: v_m = K/(s^2 + C s + K) v0m, d_m = -(s + C)/(s^2 + C s + K) v0m ----
  {
    const SkyhookTarget t = SkyhookTarget::from_hz(1.2, 0.7);
    const double fs = 1e4;
    for (double f : {0.3, 1.2, 10.0, 100.0}) {
      SkyhookReferenceModel<double, 1> md;
      SkyhookReferenceModel<float, 1> mf;
      md.configure_channel(0, t, fs);
      mf.configure_channel(0, t, fs);
      // Tustin is exact at the warped frequency (2 fs) tan(pi f / fs): compare with it, and report the
      // distance to the continuous response, |d ln H / d ln w| (w T)^2 / 12 (3e-6 per unit slope at 10 Hz).
      const auto response = [&](double w, cd& Hd, cd& Hv) {
        const cd jw(0.0, w);
        Hv = t.kbar() / ((jw + t.cbar()) * jw + t.kbar());
        Hd = -(jw + t.cbar()) / ((jw + t.cbar()) * jw + t.kbar());
      };
      cd Hd, Hv, Hd_c, Hv_c;
      response(2.0 * fs * std::tan(pi * f / fs), Hd, Hv);
      response(2.0 * pi * f, Hd_c, Hv_c);
      // From rest: the 1.2 Hz, zeta 0.7 transient decays as exp(-5.3 t), below 1e-9 after 4 s.
      const Eigen::Index settle = static_cast<Eigen::Index>(4.0 * fs);
      const Eigen::Index N = settle + static_cast<Eigen::Index>(10.0 / f * fs);
      Eigen::MatrixXd rec(N, 4);
      for (Eigen::Index k = 0; k < N; ++k) {
        const double v0 = std::cos(2.0 * pi * f * static_cast<double>(k) / fs);
        md.step(v1(v0));
        mf.step(Eigen::Matrix<float, 1, 1>::Constant(static_cast<float>(v0)));
        rec(k, 0) = md.displacement()(0);
        rec(k, 1) = md.velocity()(0);
        rec(k, 2) = mf.displacement()(0);
        rec(k, 3) = mf.velocity()(0);
      }
      const auto at = [&](int col) { return phasor(rec, col, f, fs, settle, N); };
      const double ed = std::abs(at(0) / Hd - 1.0), ev = std::abs(at(1) / Hv - 1.0);
      const double efd = std::abs(at(2) / Hd - 1.0), efv = std::abs(at(3) / Hv - 1.0);
      std::printf("reference model at %5.1f Hz: vs Tustin |err| d_m %.1e v_m %.1e (double), %.1e %.1e (float); "
                  "vs continuous %.1e %.1e\n",
                  f, ed, ev, efd, efv, std::abs(at(0) / Hd_c - 1.0), std::abs(at(1) / Hv_c - 1.0));
      CHECK(ed < 1e-7);
      CHECK(ev < 1e-7);
      CHECK(efd < 1e-5);
      CHECK(efv < 1e-5);
    }
  }

  // ---- closed loop: SDOF m = 1 kg, 12 Hz, zeta 0.03, 10 Hz base sine of 5 um ----
  {
    const double fs = 1e4, f = 10.0;
    const SdofRig rig = SdofRig::paper();
    const SkyhookTarget t = SkyhookTarget::from_hz(1.2, 0.7);
    const cd s(0.0, 2.0 * pi * f);
    const cd H = t.transmissibility(f);  // ideal skyhook x/x0
    const double lambda = 2.0 * pi * SdofModelReferenceConfig::paper_tracking_bandwidth_hz;
    const double wg = 2.0 * pi * 0.5, zg = 0.7;
    const cd G = s * s / ((s + 2.0 * zg * wg) * s + wg * wg);  // corrected geophone per unit x'
    const cd predicted = H * (s + lambda) / (G * s + lambda);  // x/x0 on s = 0

    // One sine cannot separate k from m (eq. 14 fails): at 10 Hz the mass signal x_r'' ~ x'' is
    // Re(R) d + (Im(R) / w) d' with R = -w^2 X / (X - X0), so what the loop identifies is k + Re(R) m (and
    // a mix of c, m and the friction term's fundamental). k-hat alone lands where m-hat's transient
    // leaves it, k-hat - k = -Re(R) (m-hat - m), Re(R) ~ -K-bar.
    const auto identified_k = [&](const Phasors& p, const Eigen::Vector4d& a) {
      const double ReR = std::real(s * s * p.platform / (p.platform - p.base));  // s^2 = -w^2
      return std::pair<double, double>{a(0) + ReR * a(2), rig.k + ReR * rig.m};
    };

    // (a) An ideal velocity sensor (no geophone, correction off): the platform follows the model.
    SdofModelReferenceConfig ideal = SdofModelReferenceConfig::paper();
    ideal.law.geophone_correction = false;
    const LoopRecord a = run_loop<SdofModelReferenceController>(ideal, true, 40.0, 2.0);
    const Phasors pa = last_phasors(a, f, fs, 2.0);
    const auto ida = identified_k(pa, a.final_estimates);
    std::printf("ideal sensor: |V - V_m|/|V_m| = %.2e, |V/(H V0) - 1| = %.2e, a-hat = [%.1f %.3f %.3f %.4f] "
                "(k = %.1f: %+.2f%%), k + Re(R) m: %.1f vs %.1f (%+.3f%%)\n",
                std::abs(pa.platform / pa.reference - 1.0), std::abs(pa.platform / (H * pa.base) - 1.0),
                a.final_estimates(0), a.final_estimates(1), a.final_estimates(2), a.final_estimates(3), rig.k,
                100.0 * (a.final_estimates(0) / rig.k - 1.0), ida.first, ida.second,
                100.0 * (ida.first / ida.second - 1.0));
    CHECK_EQ(a.faults, 0);
    CHECK(std::abs(pa.platform / pa.reference - 1.0) < 0.01);
    CHECK(std::abs(pa.platform / (H * pa.base) - 1.0) < 0.01);
    CHECK(std::abs(ida.first / ida.second - 1.0) < 0.005);
    CHECK(a.final_estimates(2) < 0.0);  // the paper's negative m-hat, from the same trade-off

    // (b) The paper's raw 5 Hz geophone and its correction: the residual is the one s = 0 predicts.
    const SdofModelReferenceConfig paper = SdofModelReferenceConfig::paper();
    const LoopRecord b = run_loop<SdofModelReferenceController>(paper, false, 40.0, 2.0);
    const Phasors pb = last_phasors(b, f, fs, 2.0);
    const double kb = b.final_estimates(0);
    const auto idb = identified_k(pb, b.final_estimates);
    std::printf("geophone: |V|/|V_m| - 1 = %.4f (predicted %.4f), |V - V_m|/|V_m| = %.4f (predicted %.4f), "
                "|V/(predicted x0') - 1| = %.2e, |V|/|H V0| - 1 = %.4f, a-hat = [%.1f %.3f %.3f %.4f] "
                "(k = %.1f: %+.2f%%), k + Re(R) m: %+.3f%%\n",
                std::abs(pb.platform) / std::abs(pb.reference) - 1.0, std::abs(predicted / H) - 1.0,
                std::abs(pb.platform / pb.reference - 1.0), std::abs(predicted / H - 1.0),
                std::abs(pb.platform / (predicted * pb.base) - 1.0), std::abs(pb.platform / (H * pb.base)) - 1.0, kb,
                b.final_estimates(1), b.final_estimates(2), b.final_estimates(3), rig.k, 100.0 * (kb / rig.k - 1.0),
                100.0 * (idb.first / idb.second - 1.0));
    CHECK_EQ(b.faults, 0);
    CHECK(std::abs(pb.platform / (predicted * pb.base) - 1.0) < 0.01);             // as the analysis on s = 0 says
    CHECK(std::abs(std::abs(pb.platform) / std::abs(pb.reference) - 1.0) < 0.05);  // amplitude within 5%
    CHECK(std::abs(std::abs(pb.platform) / std::abs(H * pb.base) - 1.0) < 0.05);
    CHECK(std::abs(pb.reference / (H * pb.base) - 1.0) < 1e-3);  // the reference is the ideal skyhook
    CHECK(std::abs(idb.first / idb.second - 1.0) < 0.005);
    CHECK(std::abs(kb / rig.k - 1.0) < 0.03);

    // (c) float tracks double in the same loop.
    const LoopRecord c = run_loop<SdofModelReferenceControllerF>(paper, false, 40.0, 2.0);
    const Phasors pc = last_phasors(c, f, fs, 2.0);
    const double dv = std::abs(pc.platform / pb.platform - 1.0);
    const double dk = std::abs(c.final_estimates(0) / kb - 1.0);
    std::printf("float vs double: platform phasor %.2e, k-hat %.2e\n", dv, dk);
    CHECK(dv < 1e-3);
    CHECK(dk < 1e-2);
  }
  return check_summary("model_reference");
}
