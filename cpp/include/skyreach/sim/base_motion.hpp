// The base motion x0(t), x0'(t) per DOF, generated sample by sample as the closed loop runs, so that
// a run's memory does not grow with its length (excitation.hpp describes the kinds), and
// generate_base_motion(), the same for a whole record at once.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "band_limited_noise.hpp"
#include "excitation.hpp"
#include "random.hpp"
#include "run_monitor.hpp"

namespace skyreach::sim {

class BaseMotion {
 public:
  // For a validated excitation; `recorded` (samples x n or x 1) and its optional velocity for
  // kind = recorded (checked by check_recorded(); the caller keeps them alive while sampling).
  ConfigStatus configure(const ExcitationConfig& c, Eigen::Index n, double sample_rate_hz, std::uint64_t seed,
                         const Eigen::MatrixXd* recorded = nullptr,
                         const Eigen::MatrixXd* recorded_velocity = nullptr) {
    c_ = c;
    n_ = n;
    T_ = 1.0 / sample_rate_hz;
    recorded_ = nullptr;
    recorded_velocity_ = nullptr;
    if (c.kind == ExcitationKind::Recorded) {
      ConfigStatus s = check_recorded(recorded, recorded_velocity, n);
      if (!s) return s;
      recorded_ = recorded;
      recorded_velocity_ = recorded_velocity;
      if (recorded_velocity == nullptr) {
        const Eigen::Index N = recorded->rows(), cols = recorded->cols();
        slope_.resize(N, cols);
        for (Eigen::Index j = 0; j < cols; ++j) spline_slopes(&(*recorded)(0, j), N, 1, T_, &slope_(0, j), 1);
      }
    }
    if (c.kind == ExcitationKind::Random) {
      main_.configure(c.band_low_hz, c.band_high_hz, c.random_rms, sample_rate_hz);
      main_rng_ = NormalSource(stream_seed(seed, streams::excitation));
      main_.start(main_rng_);
    }
    ambient_.clear();
    ambient_rng_.clear();
    if (c.ambient_rms > 0.0) {
      for (Eigen::Index i = 0; i < n; ++i) {
        ambient_.emplace_back();
        ambient_.back().configure(c.ambient_low_hz, c.ambient_high_hz, c.ambient_rms, sample_rate_hz);
        ambient_rng_.emplace_back(stream_seed(seed, streams::ambient + static_cast<std::uint64_t>(i)));
        ambient_.back().start(ambient_rng_.back());
      }
    }
    next_ = 0;
    return ConfigStatus::success();
  }

  // Samples of a recorded motion (its length), or -1 for a generated one.
  Eigen::Index recorded_samples() const { return recorded_ ? recorded_->rows() : -1; }

  // The next sample, k = 0, 1, 2, ... in order: x0 and v0 (n each).
  void next(double* x0, double* v0) {
    const Eigen::Index k = next_++;
    double x = 0.0, v = 0.0;
    switch (c_.kind) {
      case ExcitationKind::None: break;
      case ExcitationKind::Sine: {
        // sin and cos of w t_k + phase by rotation, re-anchored on the exact values every
        // `anchor` samples (the rotation's rounding then stays below ~1e-13 of the amplitude).
        const double w = 2.0 * pi * c_.frequency_hz;
        if (k % anchor == 0) {
          const double arg = w * (static_cast<double>(k) * T_) + c_.phase;
          sin_ = std::sin(arg);
          cos_ = std::cos(arg);
          if (k == 0) {
            step_sin_ = std::sin(w * T_);
            step_cos_ = std::cos(w * T_);
          }
        } else {
          const double s = sin_ * step_cos_ + cos_ * step_sin_;
          cos_ = cos_ * step_cos_ - sin_ * step_sin_;
          sin_ = s;
        }
        x = c_.amplitude * sin_;
        v = c_.amplitude * w * cos_;
        break;
      }
      case ExcitationKind::Random: main_.next(main_rng_, x, v); break;
      case ExcitationKind::Recorded: break;
    }
    for (Eigen::Index i = 0; i < n_; ++i) {
      if (c_.kind == ExcitationKind::Recorded) {
        const Eigen::Index col = recorded_->cols() == 1 ? 0 : i;
        x0[i] = c_.weight(i) * (*recorded_)(k, col);
        v0[i] = c_.weight(i) * (recorded_velocity_ ? (*recorded_velocity_)(k, col) : slope_(k, col));
      } else {
        x0[i] = c_.weight(i) * x;
        v0[i] = c_.weight(i) * v;
      }
    }
    for (std::size_t i = 0; i < ambient_.size(); ++i) {
      double ax, av;
      ambient_[i].next(ambient_rng_[i], ax, av);
      x0[i] += ax;
      v0[i] += av;
    }
  }

 private:
  static constexpr Eigen::Index anchor = 1024;
  ExcitationConfig c_;
  Eigen::Index n_ = 0, next_ = 0;
  double sin_ = 0.0, cos_ = 1.0, step_sin_ = 0.0, step_cos_ = 1.0;
  double T_ = 1e-4;
  const Eigen::MatrixXd* recorded_ = nullptr;
  const Eigen::MatrixXd* recorded_velocity_ = nullptr;
  Eigen::MatrixXd slope_;
  BandLimitedNoise main_;
  NormalSource main_rng_;
  std::vector<BandLimitedNoise> ambient_;
  std::vector<NormalSource> ambient_rng_;
};

// Base displacement and velocity (samples x n) at t_k = k / sample_rate_hz, for a validated config:
// BaseMotion over a whole record. For kind = recorded, `samples` is the record's length and the
// record is checked here. A `monitor` that says stop leaves the motion partly generated
// (monitor->stopped() tells).
inline ConfigStatus generate_base_motion(const ExcitationConfig& c, Eigen::Index n, double sample_rate_hz,
                                         Eigen::Index samples, std::uint64_t seed,
                                         const Eigen::MatrixXd* recorded_displacement,
                                         const Eigen::MatrixXd* recorded_velocity, Eigen::MatrixXd& displacement,
                                         Eigen::MatrixXd& velocity, RunMonitor* monitor = nullptr) {
  BaseMotion b;
  ConfigStatus s = b.configure(c, n, sample_rate_hz, seed, recorded_displacement, recorded_velocity);
  if (!s) return s;
  if (b.recorded_samples() >= 0) samples = b.recorded_samples();
  displacement.setZero(samples, n);
  velocity.setZero(samples, n);
  std::vector<double> x(static_cast<std::size_t>(n)), v(x);
  for (Eigen::Index k = 0; k < samples; ++k) {
    if (stop_requested(monitor, k, samples)) return ConfigStatus::success();
    b.next(x.data(), v.data());
    for (Eigen::Index i = 0; i < n; ++i) {
      displacement(k, i) = x[static_cast<std::size_t>(i)];
      velocity(k, i) = v[static_cast<std::size_t>(i)];
    }
  }
  return ConfigStatus::success();
}

}  // namespace skyreach::sim
