// The base velocity as a sensor reports it at the control samples (see sensors.hpp).
//
// The base motion does not depend on the plant, so the sensor's output is computed for the whole
// record before the closed loop runs, integrated with RK4 at the simulator's fine step and driven by
// the cubic-Hermite base velocity (hermite.hpp):
//   'ideal'         a perfect transducer in the rig's acquisition chain: the true base velocity
//                   through the same anti-aliasing filter as the other channels (if enabled), no
//                   noise, no quantisation. The filter matters: the model-reference law compares
//                   the gap sensor's d = x - x0 with the reference model driven by this signal, and
//                   under isolation the platform moves ~1/70 of the base at 10 Hz, so a timing
//                   mismatch of the anti-aliasing filter's ~75 us between the two channels alone
//                   would be a ~30 % error on the platform's motion.
//   'band_limited'  white noise added to the velocity, the sensor's low-pass at
//                   base_sensor_bandwidth_hz, the anti-aliasing filter, the gain and the ADC.
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "hermite.hpp"
#include "random.hpp"
#include "rk4.hpp"
#include "run_monitor.hpp"
#include "sensors.hpp"

namespace skyreach::sim {

// x0, v0: base displacement and velocity, N x n at the control rate fs; substeps RK4 steps per
// sample. Writes `measured` (N x n, m/s).
// Returns false if `monitor` stopped it (the rest of `measured` is then unset).
inline bool measure_base_velocity(const SensorConfig& sc, const Eigen::MatrixXd& x0, const Eigen::MatrixXd& v0,
                                  double fs, int substeps, std::uint64_t seed, Eigen::MatrixXd& measured,
                                  RunMonitor* monitor = nullptr) {
  const Eigen::Index N = v0.rows(), n = v0.cols();
  measured.resize(N, n);
  const bool limited = sc.base_sensor == BaseSensorKind::BandLimited;
  if (!limited && !sc.anti_aliasing) {
    measured = v0;
    return true;
  }
  const AnalogLowpass2 sensor = sc.base_sensor_filter(), aa = sc.anti_aliasing_filter();
  const Converter adc = sc.adc();
  const double T = 1.0 / fs, h = T / substeps;
  const double noise_sd = limited ? sc.base_sensor_noise_density / std::sqrt(2.0 * h) : 0.0;
  Rk4Workspace ws;
  ws.resize(4);
  for (Eigen::Index i = 0; i < n; ++i) {
    NormalSource rng(stream_seed(seed, streams::base_sensor_noise + static_cast<std::uint64_t>(i)));
    // States (sensor low-pass p, p'; anti-aliasing p, p'), at the steady state of the initial velocity.
    double y[4] = {v0(0, i), 0.0, v0(0, i), 0.0};
    double noise = 0.0;
    HermiteSegment seg;
    for (Eigen::Index k = 0; k < N; ++k) {
      if (stop_requested(monitor, k, N)) return false;
      const double analog = sc.anti_aliasing ? y[2] : y[0];
      measured(k, i) = limited ? adc(sc.base_sensor_gain * analog) / sc.base_sensor_gain : analog;
      if (k + 1 == N) break;
      seg.fit(x0(k, i), v0(k, i), x0(k + 1, i), v0(k + 1, i), T);
      for (int j = 0; j < substeps; ++j) {
        if (noise_sd > 0.0) noise = noise_sd * rng.normal();
        const double tau0 = static_cast<double>(j) / substeps, dtau = 1.0 / substeps;
        auto rhs = [&](int stage, double, const double* yy, double* dy) {
          const double tau = tau0 + (stage == 0 ? 0.0 : stage == 3 ? dtau : 0.5 * dtau);
          const double v = seg.velocity(tau) + noise;
          if (limited) {
            sensor.derivative(yy[0], yy[1], v, dy[0], dy[1]);
          } else {
            dy[0] = dy[1] = 0.0;
          }
          aa.derivative(yy[2], yy[3], limited ? yy[0] : v, dy[2], dy[3]);
        };
        rk4_step<4>(rhs, 0.0, h, y, ws);
      }
    }
  }
  return true;
}

}  // namespace skyreach::sim
