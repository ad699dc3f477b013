// The sensing chain: ADC/DAC quantisation and clamping, the analog anti-aliasing filter and
// geophone (eq. 15) responses, the chain's transfer through the runner, and the noise calibration.
#include <skyreach/sim/analog_filter.hpp>
#include <skyreach/sim/converter.hpp>
#include <skyreach/sim/rk4.hpp>
#include <skyreach/sim/sensors.hpp>
#include <skyreach/sim/simulation.hpp>

#include <cmath>
#include <complex>
#include <cstring>
#include <vector>

#include "check.hpp"
#include "status_checks.hpp"
#include "phasor.hpp"

using namespace skyreach;
using namespace skyreach::sim;
using skyreach::testing::phasor;
using skyreach::testing::tone_amplitude;

namespace {

void test_converters() {
  const Converter adc(16, 10.0);
  const double lsb = 20.0 / 65536.0;
  CHECK_EQ(adc.lsb(), lsb);
  CHECK_EQ(adc(0.0), 0.0);
  CHECK_EQ(adc(0.4 * lsb), 0.0);
  CHECK_EQ(adc(0.6 * lsb), lsb);
  CHECK_EQ(adc(-0.6 * lsb), -lsb);
  CHECK_EQ(adc(0.5 * lsb), lsb);  // ties upwards
  // Error at most half an lsb inside the range, outputs on the code grid, monotonic.
  double max_err = 0.0, prev = -1e9, off_grid = 0.0;
  bool monotonic = true;
  for (int i = 0; i <= 200000; ++i) {
    const double v = -9.99 + 19.98 * i / 200000.0;
    const double q = adc(v);
    max_err = std::max(max_err, std::abs(q - v));
    off_grid = std::max(off_grid, std::abs(q / lsb - std::round(q / lsb)));
    monotonic = monotonic && q >= prev;
    prev = q;
  }
  CHECK(max_err <= 0.5 * lsb * (1.0 + 1e-12));
  CHECK_EQ(off_grid, 0.0);
  CHECK(monotonic);
  // Clamping to the end codes: -range .. range - lsb (two's complement).
  CHECK_EQ(adc(11.0), 10.0 - lsb);
  CHECK_EQ(adc(10.0), 10.0 - lsb);
  CHECK_EQ(adc(-10.0), -10.0);
  CHECK_EQ(adc(-1e9), -10.0);
  CHECK_EQ(adc.code(1e9), 32767.0);
  CHECK_EQ(adc.code(-1e9), -32768.0);
  CHECK(adc.clips(10.0) && !adc.clips(9.9));
  CHECK_EQ(adc(std::nan("")), 0.0);

  const Converter dac(14, 10.0);
  CHECK_EQ(dac.lsb(), 20.0 / 16384.0);
  CHECK_EQ(dac(1e-3), dac.lsb());  // 1 mV rounds to the 1.22 mV code
  CHECK_EQ(dac(12.0), 10.0 - 20.0 / 16384.0);
  CHECK_EQ(dac.code(-12.0), -8192.0);

  const Converter ideal(16, 10.0, false);
  CHECK_EQ(ideal(1.2345678e-6), 1.2345678e-6);
  CHECK_EQ(ideal(12.0), 10.0);
  CHECK_EQ(ideal(-12.0), -10.0);
}

// Steady-state response to u = sin(2 pi f t) of a section integrated by RK4 at rate fs_int:
// deriv(p, q, u, dp, dq) is its state equation, output(u, p, q) its reading.
template <typename Deriv, typename Output>
std::complex<double> simulated_response(Deriv deriv, Output output, double f, double fs_int, double settle) {
  Rk4Workspace w;
  w.resize(2);
  std::vector<double> y = {0.0, 0.0};
  const double h = 1.0 / fs_int, wf = 2.0 * pi * f;
  auto rhs = [&](int, double t, const double* s, double* ds) { deriv(s[0], s[1], std::sin(wf * t), ds[0], ds[1]); };
  const int settle_steps = static_cast<int>(settle * fs_int);
  const int window = static_cast<int>(std::lround(20.0 * fs_int / f));  // 20 periods
  Eigen::MatrixXd out(settle_steps + window, 2);
  for (int i = 0; i < settle_steps + window; ++i) {
    const double u = std::sin(wf * i * h);
    out(i, 0) = u;
    out(i, 1) = output(u, y[0], y[1]);
    rk4_step(rhs, i * h, h, y.data(), w);
  }
  return phasor(out, 1, f, fs_int, settle_steps, settle_steps + window) /
         phasor(out, 0, f, fs_int, settle_steps, settle_steps + window);
}

void test_analog_filters() {
  SensorConfig sc;
  const AnalogLowpass2 aa = sc.anti_aliasing_filter();
  CHECK_NEAR(std::abs(aa.response(3000.0)), 1.0 / (2.0 * 0.7071), 1e-12);  // -3 dB at the corner
  CHECK_NEAR(std::arg(aa.response(3000.0)), -pi / 2, 1e-12);
  for (double f : {100.0, 1000.0, 3000.0, 8000.0}) {
    const std::complex<double> sim = simulated_response(
        [&](double p, double q, double u, double& dp, double& dq) { aa.derivative(p, q, u, dp, dq); },
        [](double, double p, double) { return p; }, f, 1e5, 0.005);
    CHECK_NEAR(std::abs(sim / aa.response(f) - 1.0), 0.0, 1e-4);  // RK4 at 100 kHz
  }
  const AnalogGeophone geo = sc.geophone();
  CHECK_NEAR(std::abs(geo.response(5.0)), 1.0 / (2.0 * 0.7), 1e-12);
  CHECK_NEAR(std::abs(geo.response(500.0)), 1.0, 1e-4);
  CHECK(std::abs(geo.response(0.5)) < 0.011);  // (f/f_g)^2 roll-off below resonance
  for (double f : {0.7, 5.0, 30.0}) {
    const std::complex<double> sim = simulated_response(
        [&](double p, double q, double u, double& dp, double& dq) { geo.derivative(p, q, u, dp, dq); },
        [&](double u, double p, double q) { return geo.output(u, p, q); }, f, 1e4, 1.0);
    CHECK_NEAR(std::abs(sim / geo.response(f) - 1.0), 0.0, 1e-5);
  }
}

SimulationConfig quiet_passive() {
  SimulationConfig cfg = SimulationConfig::paper_10hz();
  cfg.plant.friction.setZero();
  cfg.excitation.ambient_rms = 0.0;
  cfg.sensors.geophone_noise_density = cfg.sensors.gap_noise_density = 0.0;
  cfg.engage_at = -1.0;
  cfg.duration = 3.0;
  return cfg;
}

// The chain's transfer at 10 Hz from the true signals to the ADC readings: geophone (eq. 15) and
// anti-aliasing filter, sampled at t_k without further delay.
void test_chain_transfer() {
  SimulationConfig cfg = quiet_passive();
  cfg.sensors.quantise = false;
  cfg.plant = PlantConfig::sdof(1.0, 12.0, 0.5, 0.0);  // its own 12 Hz transient gone before the window
  const double fs = cfg.control_rate_hz(), f = 10.0;
  const Eigen::Index k0 = 10000, k1 = 30000;
  for (bool aa_on : {true, false}) {
    cfg.sensors.anti_aliasing = aa_on;
    SimulationResult r;
    if (!CHECK(run(cfg, r).ok())) return;
    const std::complex<double> aa = aa_on ? cfg.sensors.anti_aliasing_filter().response(f) : 1.0;
    const std::complex<double> geo = cfg.sensors.geophone().response(f);
    const std::complex<double> gv =
        phasor(r.measured_velocity, 0, f, fs, k0, k1) / phasor(r.platform_velocity, 0, f, fs, k0, k1);
    const std::complex<double> gd =
        phasor(r.measured_relative_displacement, 0, f, fs, k0, k1) / phasor(r.relative_displacement, 0, f, fs, k0, k1);
    CHECK_NEAR(std::abs(gv / (geo * aa) - 1.0), 0.0, 2e-5);
    CHECK_NEAR(std::abs(gd / aa - 1.0), 0.0, 2e-5);
  }
  // Quantised readings lie on the ADC grid in SI units: lsb / gain.
  cfg = quiet_passive();
  SimulationResult r;
  if (!CHECK(run(cfg, r).ok())) return;
  const double step_d = cfg.sensors.adc().lsb() / cfg.sensors.gap_gain;
  const double step_v = cfg.sensors.adc().lsb() / cfg.sensors.geophone_gain;
  double off = 0.0;
  for (Eigen::Index k = 0; k < r.t.size(); ++k) {
    off = std::max(off, std::abs(r.measured_relative_displacement(k, 0) / step_d -
                                 std::round(r.measured_relative_displacement(k, 0) / step_d)));
    off = std::max(off, std::abs(r.measured_velocity(k, 0) / step_v - std::round(r.measured_velocity(k, 0) / step_v)));
  }
  CHECK(off < 1e-6);
  // An out-of-range reading clamps at the ADC's end codes: the uncontrolled platform moves at
  // ~1 mm/s, which a 2e4 V/(m/s) geophone channel would put at 20 V, beyond the +/-10 V ADC.
  cfg.sensors.geophone_gain = 2e4;
  if (!CHECK(run(cfg, r).ok())) return;
  CHECK_NEAR(r.measured_velocity.maxCoeff(), (10.0 - cfg.sensors.adc().lsb()) / 2e4, 1e-15);
  CHECK_NEAR(r.measured_velocity.minCoeff(), -10.0 / 2e4, 1e-15);
}

// White noise of one-sided density rho before the anti-aliasing filter gives, at the ADC, a variance
// rho^2 x (noise bandwidth of the filter) = rho^2 pi f_a / (4 zeta); without the filter, the
// sampled white noise's rho^2 fs / 2.
void test_noise_level() {
  SimulationConfig quiet = quiet_passive();
  quiet.sensors.quantise = false;
  quiet.duration = 10.0;
  for (bool aa_on : {true, false}) {
    quiet.sensors.anti_aliasing = aa_on;
    SimulationConfig noisy = quiet;
    noisy.sensors.gap_noise_density = 1e-9;
    noisy.sensors.geophone_noise_density = 3e-9;
    SimulationResult a, b;
    if (!CHECK(run(quiet, a).ok() && run(noisy, b).ok())) return;
    const Eigen::VectorXd nd = b.measured_relative_displacement.col(0) - a.measured_relative_displacement.col(0);
    const Eigen::VectorXd nv = b.measured_velocity.col(0) - a.measured_velocity.col(0);
    const double bw = aa_on ? pi * quiet.sensors.anti_aliasing_hz / (4.0 * quiet.sensors.anti_aliasing_damping)
                            : quiet.control_rate_hz() / 2.0;  // sampled directly: the Nyquist band (rig.hpp)
    const double n = static_cast<double>(nd.size());
    CHECK_REL(std::sqrt(nd.squaredNorm() / n), 1e-9 * std::sqrt(bw), 0.03);
    CHECK_REL(std::sqrt(nv.squaredNorm() / n), 3e-9 * std::sqrt(bw), 0.03);
    CHECK_NEAR(nd.mean(), 0.0, 3.0 * 1e-9 * std::sqrt(bw) / std::sqrt(n / 10.0));
    // The sensor noise does not move the passive plant.
    CHECK_EQ((b.platform_velocity - a.platform_velocity).cwiseAbs().maxCoeff(), 0.0);
  }
}

using skyreach_test::refused_on;

void test_validation() {
  const SensorConfig good;
  CHECK(good.validate().ok());
  SensorConfig s = good;
  s.adc_bits = 1;
  CHECK(refused_on(s.validate(), "sensors.adc_bits"));
  s = good;
  s.dac_bits = 40;
  CHECK(refused_on(s.validate(), "sensors.dac_bits"));
  s = good;
  s.adc_range = 0.0;
  CHECK(refused_on(s.validate(), "sensors.adc_range"));
  s = good;
  s.geophone_gain = -1.0;
  CHECK(refused_on(s.validate(), "sensors.geophone_gain"));
  s = good;
  s.gap_noise_density = -1e-9;
  CHECK(refused_on(s.validate(), "sensors.gap_noise_density"));
  s = good;
  s.geophone_noise_density = std::nan("");
  CHECK(refused_on(s.validate(), "sensors.geophone_noise_density"));
  s = good;
  s.anti_aliasing_hz = 0.0;
  CHECK(refused_on(s.validate(), "sensors.anti_aliasing_hz"));
  s = good;
  s.geophone_damping = std::nan("");
  CHECK(refused_on(s.validate(), "sensors.geophone_damping"));
  s = good;
  s.delay_samples = -1;
  CHECK(refused_on(s.validate(), "sensors.delay_samples"));
  // Through the scenario: same names.
  SimulationConfig cfg = SimulationConfig::paper_10hz();
  cfg.sensors.adc_bits = 0;
  CHECK(refused_on(cfg.validate(), "sensors.adc_bits"));
}

}  // namespace

int main() {
  test_converters();
  test_analog_filters();
  test_chain_transfer();
  test_noise_level();
  test_validation();
  return check_summary("test_sim_sensors");
}
