// A 3-DOF coupled plant (symmetric M and K, 4 actuators, B 3 x 4 of full row rank) under the
// controller with symmetric K, C, M structures: the passive response matches the analytic coupled
// frequency response, and after engaging every DOF reaches its skyhook target at 10 Hz.
#include <skyreach/sim/simulation.hpp>

#include <cmath>
#include <complex>
#include <cstdio>

#include <Eigen/Dense>

#include "check.hpp"
#include "phasor.hpp"

using namespace skyreach;
using namespace skyreach::sim;
using skyreach::testing::phasor;
using skyreach::testing::tone_amplitude;

namespace {

SimulationConfig coupled() {
  SimulationConfig c = SimulationConfig::paper_10hz();
  Eigen::MatrixXd M(3, 3), K(3, 3), B(3, 4);
  M << 1.0, 0.1, 0.0, 0.1, 0.8, 0.05, 0.0, 0.05, 1.2;
  K << 6000, -1500, 0, -1500, 5000, -1000, 0, -1000, 7000;  // modes at 9.7, 12.2 and 15.3 Hz
  B << 1, 0, 0, 0.5, 0, 1, 0, 0.5, 0, 0, 1, -0.5;
  c.plant.M = M;
  c.plant.K = K;
  c.plant.C = 0.5 * M + 5e-4 * K;  // proportional, symmetric
  c.plant.friction = Eigen::Vector3d(0.004, 0.003, 0.005);
  c.plant.B = B;
  c.controller = DynamicConfig::paper(3);
  c.controller.B = B;
  c.controller.output_min = Eigen::VectorXd::Constant(4, -10.0);
  c.controller.output_max = Eigen::VectorXd::Constant(4, 10.0);
  c.controller.structure = RegressorLayout{Structure::Symmetric, Structure::Symmetric, Structure::Symmetric, true};
  const int p = c.controller.structure.parameter_count(3);  // 6 + 6 + 6 + 3
  Eigen::VectorXd gains(p);
  for (int j = 0; j < p; ++j) gains(j) = j < 6 ? 1e14 : j < 12 ? 1e10 : j < 18 ? 3e8 : 1e3;  // the paper's per block
  c.controller.P = gains.asDiagonal();
  c.controller.initial_estimates = Eigen::VectorXd::Zero(p);
  c.excitation.direction = Eigen::Vector3d(1.0, 0.6, -0.4);
  return c;
}

void test_passive_coupled_response() {
  SimulationConfig c = coupled();
  c.plant.friction.setZero();
  c.excitation.ambient_rms = 0.0;
  c.engage_at = -1.0;
  c.duration = 8.0;
  SimulationResult r;
  if (!CHECK(run(c, r).ok())) return;
  // x = (K - w^2 M + j w C)^-1 (K + j w C) x0.
  const double w = 2.0 * pi * 10.0;
  const std::complex<double> j(0.0, 1.0);
  const Eigen::MatrixXcd Z = c.plant.K.cast<std::complex<double>>() - w * w * c.plant.M.cast<std::complex<double>>() +
                             j * w * c.plant.C.cast<std::complex<double>>();
  const Eigen::VectorXcd x0 = c.excitation.direction.cast<std::complex<double>>();
  const Eigen::VectorXcd x = Z.partialPivLu().solve(
      (c.plant.K.cast<std::complex<double>>() + j * w * c.plant.C.cast<std::complex<double>>()) * x0);
  const std::complex<double> base = phasor(r.base_displacement, 0, 10.0, 1e4, 60000, 80000);  // direction 1
  for (Eigen::Index i = 0; i < 3; ++i) {
    const std::complex<double> sim = phasor(r.platform_displacement, i, 10.0, 1e4, 60000, 80000) / base;
    CHECK_NEAR(std::abs(sim - x(i)), 0.0, 2e-3 * std::abs(x(i)));
  }
}

void test_coupled_reaches_skyhook() {
  const SimulationConfig c = coupled();
  SimulationResult r;
  if (!CHECK(run(c, r).ok())) return;
  CHECK_EQ(r.params.cols(), 21);
  CHECK_EQ(r.control.cols(), 4);
  CHECK(r.param_names[1] == "K[0,1]");
  CHECK_EQ(r.true_params(1), -1500.0);
  Eigen::Index faults = 0;
  for (Eigen::Index k = 0; k < r.status.size(); ++k) faults += is_fault(static_cast<StepStatus>(r.status(k)));
  CHECK_EQ(faults, 0);
  for (Eigen::Index i = 0; i < 3; ++i) {
    const double pre = tone_amplitude(r.platform_velocity, i, 10.0, 1e4, 2.0, 5.0) /
                       tone_amplitude(r.base_velocity, i, 10.0, 1e4, 2.0, 5.0);
    const double post = tone_amplitude(r.platform_velocity, i, 10.0, 1e4, 15.0, 25.0) /
                        tone_amplitude(r.target_velocity, i, 10.0, 1e4, 15.0, 25.0);
    CHECK(pre > 3.0);             // amplified near the coupled modes
    CHECK_NEAR(post, 1.0, 0.05);  // isolated like the skyhook
    // ... after convergence (within 5 % from 10 s after engage, 1.00-1.01 at 120 s): both halves
    // hold on their own and agree.
    const double first = tone_amplitude(r.platform_velocity, i, 10.0, 1e4, 15.0, 20.0) /
                         tone_amplitude(r.target_velocity, i, 10.0, 1e4, 15.0, 20.0);
    const double second = tone_amplitude(r.platform_velocity, i, 10.0, 1e4, 20.0, 25.0) /
                          tone_amplitude(r.target_velocity, i, 10.0, 1e4, 20.0, 25.0);
    CHECK_NEAR(first, 1.0, 0.05);
    CHECK_NEAR(second, 1.0, 0.05);
    CHECK_NEAR(second, first, 0.02);
    CHECK_EQ(r.sigma(r.engage_index, i), 0.0);
    std::printf("3-DOF, DOF %d: pre-engage x'/x0' = %.2f, post-engage |x'|/|xs'| = %.4f (15-20 s %.4f, 20-25 s %.4f)\n",
                static_cast<int>(i), pre, post, first, second);
  }
}

// Four decoupled copies of the paper's rig (the run-time-sized kernel, n > 3): DOF 0 draws the same
// noise streams as the SDOF run (streams are indexed by DOF), so it must reproduce it.
void test_decoupled_matches_sdof() {
  SimulationConfig one = SimulationConfig::paper_10hz();
  one.duration = 3.0;
  one.engage_at = 1.0;
  // Ideal converters: the 4-DOF block's exponential rounds differently from the 1-DOF one in the
  // last bits, and with 16-bit ADCs and a 14-bit DAC that moves a code and the quantised loops part.
  one.sensors.quantise = false;
  SimulationConfig four = one;
  const Eigen::Index n = 4;
  four.plant.M = one.plant.M(0, 0) * Eigen::MatrixXd::Identity(n, n);
  four.plant.C = one.plant.C(0, 0) * Eigen::MatrixXd::Identity(n, n);
  four.plant.K = one.plant.K(0, 0) * Eigen::MatrixXd::Identity(n, n);
  four.plant.friction = Eigen::VectorXd::Constant(n, one.plant.friction(0));
  four.plant.B = Eigen::MatrixXd::Identity(n, n);
  four.controller = DynamicConfig::paper(n);
  SimulationResult a, b;
  if (!CHECK(run(one, a).ok() && run(four, b).ok())) return;
  CHECK_EQ(b.params.cols(), 16);
  const double scale = a.platform_velocity.cwiseAbs().maxCoeff();
  CHECK_NEAR((b.platform_velocity.col(0) - a.platform_velocity.col(0)).cwiseAbs().maxCoeff(), 0.0, 1e-9 * scale);
  CHECK_NEAR((b.params.col(0) - a.params.col(0)).cwiseAbs().maxCoeff(), 0.0, 1e-9 * a.true_params(0));
  // The other DOF see other ambient and noise realisations but the same physics.
  for (Eigen::Index i = 1; i < n; ++i) {
    CHECK((b.platform_velocity.col(i) - b.platform_velocity.col(0)).cwiseAbs().maxCoeff() > 0.0);
    CHECK_NEAR(tone_amplitude(b.platform_velocity, i, 10.0, 1e4, 0.5, 1.0) /
                   tone_amplitude(b.platform_velocity, 0, 10.0, 1e4, 0.5, 1.0),
               1.0, 0.01);
  }
}

}  // namespace

int main() {
  test_decoupled_matches_sdof();
  test_passive_coupled_response();
  test_coupled_reaches_skyhook();
  return check_summary("test_sim_mdof");
}
