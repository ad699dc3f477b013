// The simulated plant of eq. (1): free vibration against the analytic solution, RK4 convergence
// order, MDOF natural frequencies, the passive base-to-platform transmissibility through the full
// runner, and validation of every plant field.
#include <skyreach/sim/plant.hpp>
#include <skyreach/sim/rk4.hpp>
#include <skyreach/sim/simulation.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <complex>
#include <cstring>
#include <vector>

#include "check.hpp"
#include "plant_oracle.hpp"
#include "phasor.hpp"

using namespace skyreach;
using namespace skyreach::sim;
using skyreach::testing::phasor;
using skyreach::testing::tone_amplitude;

namespace {

constexpr double kMass = 1.0, kFn = 12.0, kZeta = 0.03;

// Integrates the SDOF plant from x(0) = x0, x'(0) = 0 with fixed base, no actuation and no
// friction, storing x at every step.
std::vector<double> free_response(const skyreach_test::PlantOracle& p, double x_init, double h, int steps) {
  std::vector<double> y = {x_init, 0.0}, xs;
  xs.reserve(static_cast<std::size_t>(steps) + 1);
  xs.push_back(y[0]);
  Rk4Workspace w;
  w.resize(2);
  const double zero = 0.0;
  auto f = [&](int, double, const double* s, double* ds) {
    ds[0] = s[1];
    p.derivative(&s[0], &s[1], nullptr, &zero, &zero, &zero, &ds[1], nullptr);
  };
  for (int i = 0; i < steps; ++i) {
    rk4_step(f, i * h, h, y.data(), w);
    xs.push_back(y[0]);
  }
  return xs;
}

double analytic_free(double t, double x_init) {
  const double wn = 2.0 * pi * kFn, wd = wn * std::sqrt(1.0 - kZeta * kZeta);
  return std::exp(-kZeta * wn * t) * x_init * (std::cos(wd * t) + kZeta * wn / wd * std::sin(wd * t));
}

void test_free_vibration() {
  skyreach_test::PlantOracle p;
  CHECK(p.configure(PlantConfig::sdof(kMass, kFn, kZeta, 0.0)).ok());
  CHECK_REL(p.natural_frequencies_hz()(0), kFn, 1e-12);
  const double h = 1e-5, x_init = 1e-5;
  const int steps = 200000;  // 2 s
  const std::vector<double> x = free_response(p, x_init, h, steps);

  // Trajectory against the analytic solution.
  double max_err = 0.0;
  for (int i = 0; i <= steps; ++i)
    max_err = std::max(max_err, std::abs(x[static_cast<std::size_t>(i)] - analytic_free(i * h, x_init)));
  CHECK(max_err < 1e-10 * x_init);

  // Damped frequency from interpolated upward zero crossings, damping from successive peaks.
  std::vector<double> crossings, peaks;
  for (int i = 1; i < steps; ++i) {
    const std::size_t ii = static_cast<std::size_t>(i);
    const double a = x[ii - 1], b = x[ii], c = x[ii + 1];
    if (a < 0.0 && b >= 0.0) crossings.push_back((i - 1 + a / (a - b)) * h);
    if (b > a && b >= c && b > 0.0) peaks.push_back(b);
  }
  CHECK(crossings.size() > 20);
  CHECK(peaks.size() > 20);
  const double fd = static_cast<double>(crossings.size() - 1) / (crossings.back() - crossings.front());
  CHECK_REL(fd, kFn * std::sqrt(1.0 - kZeta * kZeta), 1e-6);
  const double cycles = static_cast<double>(peaks.size() - 1);
  const double delta = std::log(peaks.front() / peaks.back()) / cycles;  // log decrement
  const double zeta = delta / std::sqrt(4.0 * pi * pi + delta * delta);
  CHECK_REL(zeta, kZeta, 1e-4);
}

// Global error (max over the trajectory) against the analytic solution, for halving steps: RK4 is
// 4th order, so each halving divides the error by 2^4. (The error at one instant is a poor measure:
// its amplitude and phase parts can cancel there.)
void test_rk4_order() {
  skyreach_test::PlantOracle p;
  CHECK(p.configure(PlantConfig::sdof(kMass, kFn, kZeta, 0.0)).ok());
  const double t_end = 0.5, x_init = 1e-5;
  double err[3];
  const int steps[3] = {250, 500, 1000};  // h w_n = 0.15, 0.075, 0.038
  for (int j = 0; j < 3; ++j) {
    const double h = t_end / steps[j];
    const std::vector<double> x = free_response(p, x_init, h, steps[j]);
    err[j] = 0.0;
    for (int i = 0; i <= steps[j]; ++i)
      err[j] = std::max(err[j], std::abs(x[static_cast<std::size_t>(i)] - analytic_free(i * h, x_init)));
  }
  CHECK_NEAR(std::log2(err[0] / err[1]), 4.0, 0.05);
  CHECK_NEAR(std::log2(err[1] / err[2]), 4.0, 0.05);
}

// Two masses in a chain to the base: det(K - w^2 M) = 0 solved by hand.
void test_mdof_modes() {
  const double m1 = 2.0, m2 = 0.5, k1 = 8000.0, k2 = 3000.0;
  PlantConfig c;
  c.M = Eigen::Vector2d(m1, m2).asDiagonal();
  c.K.resize(2, 2);
  c.K << k1 + k2, -k2, -k2, k2;
  c.C = Eigen::MatrixXd::Zero(2, 2);
  c.friction = Eigen::VectorXd::Zero(2);
  c.B = Eigen::MatrixXd::Identity(2, 2);
  skyreach_test::PlantOracle p;
  CHECK(p.configure(c).ok());
  // m1 m2 l^2 - (m1 k2 + m2 (k1 + k2)) l + k1 k2 = 0, l = w^2.
  const double a = m1 * m2, b = -(m1 * k2 + m2 * (k1 + k2)), cc = k1 * k2;
  const double l1 = (-b - std::sqrt(b * b - 4 * a * cc)) / (2 * a), l2 = (-b + std::sqrt(b * b - 4 * a * cc)) / (2 * a);
  CHECK_REL(p.natural_frequencies_hz()(0), std::sqrt(l1) / (2 * pi), 1e-12);
  CHECK_REL(p.natural_frequencies_hz()(1), std::sqrt(l2) / (2 * pi), 1e-12);

  // Undamped free vibration conserves energy (to RK4's accuracy at h w = 0.02).
  Rk4Workspace w;
  w.resize(4);
  std::vector<double> y = {1e-5, -2e-5, 0.0, 0.0};
  const double zero2[2] = {0.0, 0.0};
  auto energy = [&] {
    const Eigen::Vector2d x(y[0], y[1]), v(y[2], y[3]);
    return 0.5 * v.dot(c.M * v) + 0.5 * x.dot(c.K * x);
  };
  auto f = [&](int, double, const double* s, double* ds) {
    ds[0] = s[2];
    ds[1] = s[3];
    p.derivative(&s[0], &s[2], nullptr, zero2, zero2, zero2, &ds[2], nullptr);
  };
  const double e0 = energy();
  for (int i = 0; i < 100000; ++i) rk4_step(f, i * 1e-5, 1e-5, y.data(), w);
  CHECK_REL(energy(), e0, 1e-8);

  // Actuation through B: M^-1 B u.
  c.B << 1.0, 0.5, 0.0, 2.0;
  CHECK(p.configure(c).ok());
  const double u[2] = {0.3, -0.1};
  double au[2];
  p.actuator_acceleration(u, au);
  CHECK_NEAR(au[0], (0.3 + 0.5 * -0.1) / m1, 1e-15);
  CHECK_NEAR(au[1], (2.0 * -0.1) / m2, 1e-15);
}

// The passive plant (controller never engaged) driven by a 10 Hz base sine through the whole runner:
// x/x0 = (c s + k) / (m s^2 + c s + k), the classical isolator of Fig. 1(b).
void test_passive_transmissibility() {
  SimulationConfig cfg = SimulationConfig::paper_10hz();
  cfg.plant.friction.setZero();
  cfg.excitation.ambient_rms = 0.0;
  cfg.engage_at = -1.0;
  cfg.duration = 6.0;
  SimulationResult r;
  const ConfigStatus s = run(cfg, r);
  if (!CHECK(s.ok())) return;
  CHECK_EQ(r.engage_index, -1);
  const double fs = cfg.control_rate_hz();
  const Eigen::Index k0 = 40000, k1 = 60000;  // after the 12 Hz transient (e^-9)
  const std::complex<double> ratio =
      phasor(r.platform_displacement, 0, 10.0, fs, k0, k1) / phasor(r.base_displacement, 0, 10.0, fs, k0, k1);
  const double k = cfg.plant.K(0, 0), c = cfg.plant.C(0, 0), m = cfg.plant.M(0, 0);
  const std::complex<double> sj(0.0, 2.0 * pi * 10.0);
  const std::complex<double> expected = (c * sj + k) / (m * sj * sj + c * sj + k);
  CHECK_REL(std::abs(ratio), std::abs(expected), 1e-4);
  CHECK_NEAR(std::arg(ratio), std::arg(expected), 1e-4);
  // Velocity is the derivative of displacement (same ratio).
  const std::complex<double> vratio =
      phasor(r.platform_velocity, 0, 10.0, fs, k0, k1) / phasor(r.base_velocity, 0, 10.0, fs, k0, k1);
  CHECK_REL(std::abs(vratio), std::abs(expected), 1e-4);
  // With no control the DAC output is zero throughout.
  CHECK_EQ(r.applied_control.cwiseAbs().maxCoeff(), 0.0);
}

bool field_is(const ConfigStatus& s, const char* field) {
  if (s.ok()) return false;
  if (std::strcmp(s.field, field) != 0) {
    std::fprintf(stderr, "expected field %s, got %s: %s\n", field, s.field, s.message);
    return false;
  }
  return std::strlen(s.message) > 10;
}

void test_validation() {
  const PlantConfig good = PlantConfig::sdof(1.0, 12.0, 0.03, 0.004);
  CHECK(good.validate().ok());
  PlantConfig c = good;
  c.M(0, 0) = -1.0;
  CHECK(field_is(c.validate(), "plant.M"));
  c = good;
  c.M.resize(0, 0);
  CHECK(field_is(c.validate(), "plant.M"));
  c = good;
  c.C = Eigen::MatrixXd::Zero(2, 2);
  CHECK(field_is(c.validate(), "plant.C"));
  c = good;
  c.K(0, 0) = -5.0;
  CHECK(field_is(c.validate(), "plant.K"));
  c = good;
  c.K(0, 0) = std::nan("");
  CHECK(field_is(c.validate(), "plant.K"));
  c = good;
  c.friction = Eigen::VectorXd::Zero(2);
  CHECK(field_is(c.validate(), "plant.friction"));
  c = good;
  c.friction(0) = -0.1;
  CHECK(field_is(c.validate(), "plant.friction"));
  c = good;
  c.friction_model = static_cast<FrictionModel>(7);
  CHECK(field_is(c.validate(), "plant.friction_model"));
  c = good;
  c.friction_model = FrictionModel::Stribeck;
  c.static_friction_ratio = 0.5;
  CHECK(field_is(c.validate(), "plant.static_friction_ratio"));
  c = good;
  c.friction_model = FrictionModel::Stribeck;
  c.smoothing_velocity = 0.0;
  CHECK(field_is(c.validate(), "plant.smoothing_velocity"));
  c = good;
  c.smoothing_velocity = 0.0;  // unused by Coulomb: accepted
  CHECK(c.validate().ok());
  c = good;
  c.friction_model = FrictionModel::LuGre;
  c.bristle_stiffness = -1.0;
  CHECK(field_is(c.validate(), "plant.bristle_stiffness"));
  c = good;
  c.friction_model = FrictionModel::LuGre;
  c.bristle_damping = std::nan("");
  CHECK(field_is(c.validate(), "plant.bristle_damping"));
  c = good;
  c.stribeck_velocity = std::nan("");  // NaN is refused even where unused
  CHECK(field_is(c.validate(), "plant.stribeck_velocity"));
  c = good;
  c.B = Eigen::MatrixXd::Identity(2, 2);
  CHECK(field_is(c.validate(), "plant.B"));

  // Non-symmetric M and C, 2 DOF.
  PlantConfig d;
  d.M = Eigen::Matrix2d::Identity();
  d.M(0, 1) = 0.1;
  d.C = Eigen::Matrix2d::Zero();
  d.K = Eigen::Matrix2d::Identity();
  d.friction = Eigen::VectorXd::Zero(2);
  d.B = Eigen::MatrixXd::Identity(2, 2);
  CHECK(field_is(d.validate(), "plant.M"));
  d.M(0, 1) = 0.0;
  d.C(0, 1) = 1.0;
  CHECK(field_is(d.validate(), "plant.C"));
  d.C(1, 0) = 1.0;  // symmetric but indefinite (eigenvalues +1, -1)
  CHECK(field_is(d.validate(), "plant.C"));
  d.C.setZero();
  CHECK(d.validate().ok());
}

}  // namespace

int main() {
  test_free_vibration();
  test_rk4_order();
  test_mdof_modes();
  test_passive_transmissibility();
  test_validation();
  return check_summary("test_sim_plant");
}
