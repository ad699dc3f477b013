// Controller behaviour: validation at configuration, sigma = 0 at engage, faults, saturation,
// disengaged output, the pseudo-inverse of B, and the control and adaptation laws themselves.
// skyreach-test: sanitize (also run under ASan + UBSan: san_test_controller, tests/cpp/CMakeLists.txt)
#include <cmath>
#include <limits>
#include <string>

#include <skyreach/controller.hpp>

#include "check.hpp"
#include "controller_fixtures.hpp"

using namespace skyreach;
using V1 = Eigen::Matrix<double, 1, 1>;

namespace {

V1 v1(double x) {
  V1 v;
  v(0) = x;
  return v;
}

template <typename Mutate>
void expect_refused(const char* what, ConfigCode code, const char* field, Mutate mutate) {
  DynamicConfig c = DynamicConfig::paper(1);
  mutate(c);
  DynamicController ctl;
  const ConfigStatus s = ctl.configure(c);
  const bool ok = CHECK(s.code == code) && CHECK_EQ(std::string(s.field), std::string(field)) &&
                  CHECK(std::string(s.message).size() > 20);
  if (!ok) std::printf("  case '%s' gave [%s] %s: %s\n", what, to_string(s.code), s.field, s.message);
  CHECK(!ctl.configured());
  CHECK(ctl.step(v1(0.0), v1(0.0)) == StepStatus::NotConfigured);
  CHECK(ctl.output().isZero());
}

}  // namespace

int main() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  // ---- every invalid configuration is refused with its field named ----
  expect_refused("negative frequency", ConfigCode::NotPositive, "target_frequency_hz",
                 [](DynamicConfig& c) { c.target_frequency_hz(0) = -1.2; });
  expect_refused("zero damping", ConfigCode::NotPositive, "target_damping",
                 [](DynamicConfig& c) { c.target_damping(0) = 0.0; });
  expect_refused("NaN geophone", ConfigCode::NotFinite, "geophone_frequency_hz",
                 [&](DynamicConfig& c) { c.geophone_frequency_hz(0) = nan; });
  expect_refused("negative geophone damping", ConfigCode::NotPositive, "geophone_damping",
                 [](DynamicConfig& c) { c.geophone_damping(0) = -0.7; });
  expect_refused("zero corrected damping", ConfigCode::NotPositive, "corrected_damping",
                 [](DynamicConfig& c) { c.corrected_damping(0) = 0.0; });
  expect_refused("P not SPD", ConfigCode::NotSymmetricPositiveDefinite, "P", [](DynamicConfig& c) {
    c.P(0, 1) = c.P(1, 0) = 1e13;  // |P01| > sqrt(P00 P11): indefinite
  });
  expect_refused("P not symmetric", ConfigCode::NotSymmetricPositiveDefinite, "P",
                 [](DynamicConfig& c) { c.P(0, 1) = 1e9; });  // 1e-3 of sqrt(P00 P11)
  expect_refused("P negative diagonal", ConfigCode::NotPositive, "P", [](DynamicConfig& c) { c.P(3, 3) = -1e3; });
  expect_refused("P wrong size", ConfigCode::SizeMismatch, "P",
                 [](DynamicConfig& c) { c.P = Eigen::MatrixXd::Identity(3, 3); });
  expect_refused("kd not positive", ConfigCode::NotSymmetricPositiveDefinite, "kd",
                 [](DynamicConfig& c) { c.kd(0, 0) = -3000.0; });
  expect_refused("B rank deficient", ConfigCode::NotFullRowRank, "B", [](DynamicConfig& c) {
    c.target_frequency_hz = Eigen::VectorXd::Constant(2, 1.2);
    c.target_damping = c.geophone_damping = c.corrected_damping = Eigen::VectorXd::Constant(2, 0.7);
    c.geophone_frequency_hz = Eigen::VectorXd::Constant(2, 5.0);
    c.corrected_frequency_hz = Eigen::VectorXd::Constant(2, 0.5);
    c.kd = 3000.0 * Eigen::MatrixXd::Identity(2, 2);
    c.B = Eigen::MatrixXd(2, 3);
    c.B << 1, 2, 3, 2, 4, 6;  // rank 1
    c.P = Eigen::MatrixXd::Identity(8, 8);
    c.initial_estimates = Eigen::VectorXd::Zero(8);
    c.output_min = Eigen::VectorXd::Constant(3, -10);
    c.output_max = Eigen::VectorXd::Constant(3, 10);
  });
  expect_refused("B fewer actuators than DOF", ConfigCode::SizeMismatch, "B",
                 [](DynamicConfig& c) { c.B = Eigen::MatrixXd::Zero(1, 0); });
  expect_refused("sample rate too low for the velocity estimator", ConfigCode::SampleRateTooLow,
                 "relative_velocity_pole_hz", [](DynamicConfig& c) { c.sample_rate_hz = 5000.0; });
  expect_refused("sample rate zero", ConfigCode::NotPositive, "sample_rate_hz",
                 [](DynamicConfig& c) { c.sample_rate_hz = 0.0; });
  expect_refused("raw geophone violates (17)", ConfigCode::GeophoneUnstable, "geophone_frequency_hz",
                 [](DynamicConfig& c) { c.geophone_correction = false; });
  expect_refused("corrected corner too high for (17)", ConfigCode::GeophoneUnstable, "corrected_frequency_hz",
                 [](DynamicConfig& c) { c.corrected_frequency_hz(0) = 0.65; });
  expect_refused("output range inverted", ConfigCode::InvalidRange, "output_max",
                 [](DynamicConfig& c) { c.output_max(0) = -20.0; });
  expect_refused("output range NaN", ConfigCode::NotFinite, "output_min",
                 [&](DynamicConfig& c) { c.output_min(0) = nan; });
  // The safe and disengaged output is 0: a range that excludes it is refused, naming the end to move.
  expect_refused("output range above 0", ConfigCode::InvalidRange, "output_min",
                 [](DynamicConfig& c) { c.output_min(0) = 1.0; });
  expect_refused("output range below 0", ConfigCode::InvalidRange, "output_max", [](DynamicConfig& c) {
    c.output_max(0) = -1.0;
    c.output_min(0) = -2.0;
  });
  expect_refused("initial estimates NaN", ConfigCode::NotFinite, "initial_estimates",
                 [&](DynamicConfig& c) { c.initial_estimates(2) = nan; });
  expect_refused("per-DOF vector of the wrong size", ConfigCode::SizeMismatch, "target_damping",
                 [](DynamicConfig& c) { c.target_damping = Eigen::VectorXd::Constant(2, 0.7); });
  // The eq. (17) message quotes the condition and the numbers.
  {
    DynamicConfig c = DynamicConfig::paper(1);
    c.geophone_correction = false;
    DynamicController ctl;
    const std::string msg = ctl.configure(c).message;
    CHECK(msg.find("eq. (17)") != std::string::npos);
    CHECK(msg.find("0.24") != std::string::npos);
    CHECK(msg.find("allow_unstable_geophone") != std::string::npos);
    // Opt-in for study.
    c.allow_unstable_geophone = true;
    CHECK(ctl.configure(c).ok());
    CHECK(!ctl.geophone_stability_of(0).stable());
  }
  // A fixed-size controller refuses a configuration of another size.
  {
    SdofController ctl;
    auto c = skyreach_test::make_config<1, 1, 4>(1, 1, Structure::Diagonal, false);
    c.structure.friction = false;
    CHECK(ctl.configure(c).code == ConfigCode::SizeMismatch);
  }

  // ---- sigma = 0 exactly at engage; output zero while disengaged ----
  SdofController ctl;
  CHECK(ctl.configure(SdofConfig::paper()).ok());
  const skyreach_test::InputStream in(30000, 1, 1e4);
  for (int k = 0; k < 10000; ++k) {
    CHECK_EQ(ctl.step(v1(in.d(k, 0)), v1(in.g(k, 0))), StepStatus::Disengaged);
    if (ctl.output()(0) != 0.0) CHECK_EQ(ctl.output()(0), 0.0);
  }
  CHECK(std::abs(ctl.sigma()(0)) > 0.0);  // the passive platform is off the manifold
  ctl.engage();
  CHECK_EQ(ctl.step(v1(in.d(10000, 0)), v1(in.g(10000, 0))), StepStatus::Ok);
  CHECK_EQ(ctl.sigma()(0), 0.0);
  // With sigma = 0 and a-hat(0) = 0, u = B+ (Y a-hat - kd sigma) = 0 at engage.
  CHECK_EQ(ctl.output()(0), 0.0);

  // ---- the laws: u = B+ (Y a-hat - kd sigma), a-hat <- a-hat - T P Y^T sigma ----
  for (int k = 10001; k < 10100; ++k) ctl.step(v1(in.d(k, 0)), v1(in.g(k, 0)));
  {
    const auto a_before = ctl.estimates();
    CHECK_EQ(ctl.step(v1(in.d(10100, 0)), v1(in.g(10100, 0))), StepStatus::Ok);
    const auto& s = ctl.regressor_signals();
    const double sigma = ctl.sigma()(0);
    const double Ya = a_before(0) * s.displacement(0) + a_before(1) * s.relative_velocity(0) +
                      a_before(2) * s.mass_signal(0) + a_before(3) * s.friction_signal(0);
    CHECK_REL(ctl.output()(0), Ya - 3000.0 * sigma, 1e-12);
    const double T = 1e-4, P[] = {1e14, 1e10, 3e8, 1e3};
    const double Y[] = {s.displacement(0), s.relative_velocity(0), s.mass_signal(0), s.friction_signal(0)};
    for (int j = 0; j < 4; ++j)
      CHECK_NEAR(ctl.estimates()(j), a_before(j) - T * P[j] * Y[j] * sigma, 1e-12 * (1.0 + std::abs(a_before(j))));
    // Regressor mass column is C-bar z - K-bar d (eq. 19's -kbar s/(s + cbar) d).
    const SkyhookTarget t = SkyhookTarget::from_hz(1.2, 0.7);
    CHECK_REL(s.mass_signal(0), t.cbar() * ctl.manifold_state()(0) - t.kbar() * s.displacement(0), 1e-12);
  }

  // ---- NaN/Inf: fault status, safe finite output, a-hat and states unchanged, recovery ----
  {
    const auto a_before = ctl.estimates();
    const double z_before = ctl.manifold_state()(0);
    for (double bad : {nan, inf, -inf}) {
      CHECK_EQ(ctl.step(v1(bad), v1(in.g(10101, 0))), StepStatus::InputFault);
      CHECK_EQ(ctl.output()(0), 0.0);
      CHECK_EQ(ctl.step(v1(in.d(10101, 0)), v1(bad)), StepStatus::InputFault);
      CHECK(ctl.output().allFinite());
    }
    CHECK((ctl.estimates() - a_before).cwiseAbs().maxCoeff() == 0.0);
    CHECK_EQ(ctl.manifold_state()(0), z_before);
    // Recovery: finite samples resume the law, with the manifold re-seated (sigma = 0).
    CHECK_EQ(ctl.step(v1(in.d(10101, 0)), v1(in.g(10101, 0))), StepStatus::Ok);
    CHECK_EQ(ctl.sigma()(0), 0.0);
    CHECK(ctl.output().allFinite());
  }
  // HoldLast keeps the last good output during a fault.
  {
    SdofConfig c = SdofConfig::paper();
    c.fault_output = FaultOutput::HoldLast;
    SdofController h;
    CHECK(h.configure(c).ok());
    h.engage();
    for (int k = 0; k < 2000; ++k) h.step(v1(in.d(k, 0)), v1(in.g(k, 0)));
    const double last = h.output()(0);
    CHECK(last != 0.0);
    CHECK_EQ(h.step(v1(nan), v1(0.0)), StepStatus::InputFault);
    CHECK_EQ(h.output()(0), last);
  }
  // A law that overflows reports a numeric fault, never a non-finite output or estimate.
  {
    SdofController h;
    CHECK(h.configure(SdofConfig::paper()).ok());
    h.engage();
    h.step(v1(0.0), v1(0.0));
    const double huge = overflow_threshold<double>();  // the largest a-hat set_estimates() takes
    CHECK(h.set_estimates(Eigen::Vector4d(huge, huge, 0.0, 0.0)).ok());
    CHECK_EQ(h.step(v1(1.0), v1(1.0)), StepStatus::NumericFault);
    CHECK(h.output().allFinite());
  }

  // ---- saturation: clamped to the range, reported, adaptation frozen ----
  {
    SdofConfig c = SdofConfig::paper();
    c.output_min(0) = -0.5;
    c.output_max(0) = 0.5;
    SdofController s;
    CHECK(s.configure(c).ok());
    s.engage();
    s.step(v1(0.0), v1(0.0));
    const auto a_before = s.estimates();
    CHECK_EQ(s.step(v1(0.0), v1(0.01)), StepStatus::Saturated);  // -kd sigma ~ -30 V
    CHECK_EQ(s.output()(0), -0.5);
    CHECK((s.estimates() - a_before).cwiseAbs().maxCoeff() == 0.0);
    c.freeze_adaptation_when_saturated = false;
    CHECK(s.configure(c).ok());
    s.engage();
    s.step(v1(0.0), v1(0.0));
    const auto a_unfrozen = s.estimates();
    CHECK_EQ(s.step(v1(1e-6), v1(0.01)), StepStatus::Saturated);
    CHECK((s.estimates() - a_unfrozen).cwiseAbs().maxCoeff() > 0.0);
  }

  // ---- B+ is a right inverse: B B+ = I, for more actuators than DOF ----
  {
    auto c = skyreach_test::make_config<Dynamic, Dynamic, Dynamic>(3, 5, Structure::Symmetric, true);
    DynamicController m;
    CHECK(m.configure(c).ok());
    CHECK_NEAR((c.B * m.B_pinv() - Eigen::MatrixXd::Identity(3, 3)).cwiseAbs().maxCoeff(), 0.0, 1e-12);
    CHECK_EQ(m.parameters(), Eigen::Index{6 * 3 + 3});
  }

  // ---- float tracks double on the same stream ----
  {
    SdofController d;
    SdofControllerF f;
    CHECK(d.configure(SdofConfig::paper()).ok());
    CHECK(f.configure(SdofConfig::paper()).ok());
    double worst = 0.0, scale = 0.0;
    for (int k = 0; k < 30000; ++k) {
      if (k == 5000) {
        d.engage();
        f.engage();
      }
      d.step(v1(in.d(k, 0)), v1(in.g(k, 0)));
      Eigen::Matrix<float, 1, 1> df, gf;
      df(0) = static_cast<float>(in.d(k, 0));
      gf(0) = static_cast<float>(in.g(k, 0));
      f.step(df, gf);
      if (std::isfinite(d.output()(0))) {
        worst = std::max(worst, std::abs(d.output()(0) - static_cast<double>(f.output()(0))));
        scale = std::max(scale, std::abs(d.output()(0)));
      }
    }
    std::printf("float vs double output: max difference %.3g of max |u| %.3g\n", worst, scale);
    CHECK(worst < 1e-3 * scale);
  }
  return check_summary("controller");
}
