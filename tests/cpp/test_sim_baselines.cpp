// The simulator's baselines of issue 3: the base velocity sensor (rig.hpp), the
// model-reference law closing the loop (model_reference.hpp), and the fixed-gain controller
// (adaptation off, estimates set 20 % off).
#include <skyreach/sim/simulation.hpp>

#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>

#include "check.hpp"
#include "phasor.hpp"

using namespace skyreach;
using namespace skyreach::sim;
using skyreach::testing::phasor;
using skyreach::testing::tone_amplitude;

namespace {

double ratio_10hz(const SimulationResult& r, double fs, double t0, double t1) {
  return tone_amplitude(r.platform_velocity, 0, 10.0, fs, t0, t1) /
         tone_amplitude(r.target_velocity, 0, 10.0, fs, t0, t1);
}

// 10 Hz response of the base sensor channel: measured / true phasor over 1-3 s.
std::complex<double> base_sensor_response(const SimulationResult& r, double fs) {
  const Eigen::Index k0 = static_cast<Eigen::Index>(1.0 * fs), k1 = r.t.size();
  return phasor(r.measured_base_velocity, 0, 10.0, fs, k0, k1) / phasor(r.base_velocity, 0, 10.0, fs, k0, k1);
}

// Ideal: the true base velocity through the rig's 3 kHz anti-aliasing filter (bit for bit the true
// velocity without it). Band-limited: the sensor's low-pass times the anti-aliasing filter at 10 Hz
// (a Butterworth at its corner: |H| = 0.7071, -90 degrees), within the ADC's and the noise's reach.
void test_base_sensor() {
  SimulationConfig cfg = SimulationConfig::paper_10hz();
  cfg.duration = 3.0;
  cfg.engage_at = -1.0;
  const double fs = cfg.control_rate_hz();
  SimulationResult r;
  if (!CHECK(run(cfg, r).ok())) return;
  CHECK_EQ(r.reference_velocity.rows(), 0);  // model-reaching: no reference model
  const std::complex<double> aa = cfg.sensors.anti_aliasing_filter().response(10.0);
  const std::complex<double> ideal = base_sensor_response(r, fs);
  CHECK_NEAR(std::abs(ideal), std::abs(aa), 1e-5);
  CHECK_NEAR(std::arg(ideal), std::arg(aa), 1e-5);
  cfg.sensors.anti_aliasing = false;
  if (!CHECK(run(cfg, r).ok())) return;
  CHECK((r.measured_base_velocity.array() == r.base_velocity.array()).all());
  cfg.sensors.anti_aliasing = true;

  cfg.sensors.base_sensor = BaseSensorKind::BandLimited;
  cfg.sensors.base_sensor_noise_density = 3e-9;
  if (!CHECK(run(cfg, r).ok())) return;
  const std::complex<double> h = base_sensor_response(r, fs);
  const std::complex<double> expected = cfg.sensors.base_sensor_filter().response(10.0) * aa;
  CHECK_NEAR(std::abs(h), std::abs(expected), 0.005);
  CHECK_NEAR(std::arg(h), std::arg(expected), 0.005);
  std::printf("base sensor at 10 Hz: ideal |H| = %.6f, phase %.4f deg (anti-aliasing filter %.6f, %.4f deg); "
              "band-limited |H| = %.4f (analog %.4f), phase %.2f deg (analog %.2f)\n",
              std::abs(ideal), std::arg(ideal) * 180.0 / pi, std::abs(aa), std::arg(aa) * 180.0 / pi, std::abs(h),
              std::abs(expected), std::arg(h) * 180.0 / pi, std::arg(expected) * 180.0 / pi);

  cfg.sensors.base_sensor_bandwidth_hz = -1.0;
  const ConfigStatus s = run(cfg, r);
  CHECK(!s.ok());
  CHECK(std::strcmp(s.field, "sensors.base_sensor_bandwidth_hz") == 0);
}

// The model-reference law with an ideal base sensor, then with the band-limited one, on paper-10hz.
void test_model_reference_loop() {
  SimulationConfig cfg = SimulationConfig::paper_10hz();
  cfg.law = ControlLaw::ModelReference;
  const double fs = cfg.control_rate_hz();
  SimulationResult ideal, limited;
  if (!CHECK(run(cfg, ideal).ok())) return;
  CHECK_EQ(ideal.reference_velocity.rows(), ideal.t.size());
  CHECK_EQ(ideal.sigma(ideal.engage_index, 0), 0.0);  // s = 0: the reference is seated at engage
  const double r_ideal = ratio_10hz(ideal, fs, 15.0, 25.0);

  cfg.sensors.base_sensor = BaseSensorKind::BandLimited;
  cfg.sensors.base_sensor_noise_density = 3e-9;
  if (!CHECK(run(cfg, limited).ok())) return;
  const double r_limited = ratio_10hz(limited, fs, 15.0, 25.0);
  // A base sensor that is valid only below ~10 Hz drives the reference model with the wrong base
  // motion at 10 Hz: the loop leaves the skyhook by far more than it does with the ideal sensor.
  CHECK(std::abs(r_limited - 1.0) > 3.0 * std::abs(r_ideal - 1.0));
  std::printf("model-reference on paper-10hz, platform/target at 10 Hz (15-25 s): ideal base sensor %.4f, "
              "band-limited (10 Hz) %.4f; k-hat %.1f / %.1f\n",
              r_ideal, r_limited, ideal.params(ideal.t.size() - 1, 0), limited.params(limited.t.size() - 1, 0));

  cfg.tracking_bandwidth_hz.resize(2);
  cfg.tracking_bandwidth_hz.setConstant(10.0);
  const ConfigStatus s = run(cfg, limited);
  CHECK(!s.ok());
  CHECK(std::strcmp(s.field, "controller.tracking_bandwidth_hz") == 0);
  cfg.tracking_bandwidth_hz.resize(1);
  cfg.controller.kd(0, 0) = -1.0;
  const ConfigStatus s2 = run(cfg, limited);
  CHECK(!s2.ok());
  CHECK(std::strcmp(s2.field, "controller.kd") == 0);
}

// Adaptation off with every estimate 20 % above the plant's: a-hat never moves.
void test_fixed_gain() {
  SimulationConfig cfg = SimulationConfig::paper_10hz();
  cfg.duration = 8.0;
  SimulationResult r;
  if (!CHECK(run(cfg, r).ok())) return;  // for the true parameters in the controller's layout
  cfg.controller.adaptation = false;
  cfg.controller.initial_estimates = 1.2 * r.true_params;
  if (!CHECK(run(cfg, r).ok())) return;
  const Eigen::Index N = r.t.size();
  CHECK((r.params.row(N - 1).transpose().array() == cfg.controller.initial_estimates.array()).all());
  const double fs = cfg.control_rate_hz();
  std::printf("fixed gain (+20 %%) on paper-10hz: platform/target at 10 Hz (6.5-8 s) %.4f\n",
              ratio_10hz(r, fs, 6.5, 8.0));
}

}  // namespace

int main() {
  test_base_sensor();
  test_model_reference_loop();
  test_fixed_gain();
  return check_summary("test_sim_baselines");
}
