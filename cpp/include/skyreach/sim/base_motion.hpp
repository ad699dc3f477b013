// The base motion x0(t), x0'(t) per DOF, generated sample by sample as the closed loop runs, so that
// a run's memory does not grow with its length (excitation.hpp describes the kinds).
//
// It draws the same numbers in the same order per stream as generate_base_motion() (excitation.hpp),
// which fills whole arrays: the two agree bit for bit, and the tests hold them to it.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "band_limited_noise.hpp"
#include "excitation.hpp"
#include "random.hpp"

namespace skyreach::sim {

class BaseMotion {
 public:
  // For a validated excitation; `recorded` (samples x n or x 1) and its optional velocity for
  // kind = recorded (checked by check_recorded(); the caller keeps them alive while sampling).
  ConfigStatus configure(const ExcitationConfig& c, Eigen::Index n, double sample_rate_hz, std::uint64_t seed,
                         const Eigen::MatrixXd* recorded = nullptr, const Eigen::MatrixXd* recorded_velocity = nullptr) {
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
        const double w = 2.0 * pi * c_.frequency_hz;
        const double arg = w * (static_cast<double>(k) * T_) + c_.phase;
        x = c_.amplitude * std::sin(arg);
        v = c_.amplitude * w * std::cos(arg);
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
  ExcitationConfig c_;
  Eigen::Index n_ = 0, next_ = 0;
  double T_ = 1e-4;
  const Eigen::MatrixXd* recorded_ = nullptr;
  const Eigen::MatrixXd* recorded_velocity_ = nullptr;
  Eigen::MatrixXd slope_;
  BandLimitedNoise main_;
  NormalSource main_rng_;
  std::vector<BandLimitedNoise> ambient_;
  std::vector<NormalSource> ambient_rng_;
};

}  // namespace skyreach::sim
