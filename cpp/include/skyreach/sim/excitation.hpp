// Base motion x0(t) per DOF, generated at the control rate as displacement and velocity:
//
//   sine      x0 = amplitude sin(2 pi f t + phase)                   (the paper's 10 Hz shaker test)
//   random    band-limited Gaussian, rms random_rms, shaped between band_low_hz and band_high_hz
//             (not white: the paper's Fig. 9 bench excitation), see band_limited_noise.hpp
//   recorded  a measured record passed to the runner (samples x n, or samples x 1 for one signal)
//   none      no main excitation
//
// plus, for every kind, a small broadband ambient (ambient_rms, ambient_low_hz..ambient_high_hz),
// independent per DOF: the paper's "ambient excitation" that is always present. The main signal is
// multiplied per DOF by `direction` (default all ones: every coordinate moves with the same signal).
// The velocity is always the exact derivative of the displacement: analytic for the sine, a state
// read-out for the random processes, and for a record without velocity the derivative of the cubic
// spline through the samples (error ~ (w T)^4 / 180 in band).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <Eigen/Core>

#include "../filters.hpp"
#include "../status.hpp"
#include "../validation.hpp"

namespace skyreach::sim {

enum class ExcitationKind : std::uint8_t { None = 0, Sine = 1, Random = 2, Recorded = 3 };

inline const char* to_string(ExcitationKind k) {
  switch (k) {
    case ExcitationKind::None: return "none";
    case ExcitationKind::Sine: return "sine";
    case ExcitationKind::Random: return "random";
    case ExcitationKind::Recorded: return "recorded";
  }
  return "unknown";
}

inline bool parse_excitation_kind(const char* s, ExcitationKind& out) {
  if (s == nullptr) return false;
  if (std::strcmp(s, "none") == 0) return out = ExcitationKind::None, true;
  if (std::strcmp(s, "sine") == 0) return out = ExcitationKind::Sine, true;
  if (std::strcmp(s, "random") == 0) return out = ExcitationKind::Random, true;
  if (std::strcmp(s, "recorded") == 0) return out = ExcitationKind::Recorded, true;
  return false;
}

inline bool valid(ExcitationKind k) {
  return k == ExcitationKind::None || k == ExcitationKind::Sine || k == ExcitationKind::Random ||
         k == ExcitationKind::Recorded;
}

// The one list of ExcitationConfig's fields, X(name): the scenario keys excitation.<name> and the
// bound properties (recorded_file and recorded_sha256 are the scenario's, not the struct's; checked
// by tests/python/test_fmu_rig.py; the rig FMU's parameters).
#define SKYREACH_EXCITATION_CONFIG_FIELDS(X) \
  X(kind)                                    \
  X(frequency_hz)                            \
  X(amplitude)                               \
  X(phase)                                   \
  X(random_rms)                              \
  X(band_low_hz)                             \
  X(band_high_hz)                            \
  X(ambient_rms)                             \
  X(ambient_low_hz)                          \
  X(ambient_high_hz)                         \
  X(direction)

struct ExcitationConfig {
  ExcitationKind kind = ExcitationKind::Sine;
  double frequency_hz = 10.0, amplitude = 5e-6, phase = 0.0;                 // sine (Hz, m, rad)
  double random_rms = 5e-6, band_low_hz = 2.0, band_high_hz = 40.0;          // random (m, Hz)
  double ambient_rms = 2e-8, ambient_low_hz = 1.0, ambient_high_hz = 200.0;  // ambient (m, Hz)
  Eigen::VectorXd direction;  // n weights of the main signal per DOF (empty: all ones)

  // Highest frequency content allowed, as a fraction of the control rate: the base motion is
  // interpolated between samples by cubic Hermite, accurate to (w T)^4/384 (4e-4 at fs/10).
  static constexpr double max_frequency_fraction = 0.1;

  // Every field, named "excitation.<field>". NaN is refused everywhere; ranges are checked where
  // the field has an effect (e.g. the random band only for kind = random).
  ConfigStatus validate(Eigen::Index n, double sample_rate_hz) const {
    if (!valid(kind))
      return ConfigStatus::error(ConfigCode::InvalidOption, "excitation.kind",
                                 "unknown excitation kind %d; use none, sine, random or recorded",
                                 static_cast<int>(kind));
    const struct {
      const char* field;
      double value;
    } all[] = {{"excitation.frequency_hz", frequency_hz},
               {"excitation.amplitude", amplitude},
               {"excitation.phase", phase},
               {"excitation.random_rms", random_rms},
               {"excitation.band_low_hz", band_low_hz},
               {"excitation.band_high_hz", band_high_hz},
               {"excitation.ambient_rms", ambient_rms},
               {"excitation.ambient_low_hz", ambient_low_hz},
               {"excitation.ambient_high_hz", ambient_high_hz}};
    for (const auto& f : all)
      if (!std::isfinite(f.value))
        return ConfigStatus::error(ConfigCode::NotFinite, f.field, "must be a finite number, got %g", f.value);
    const double f_max = max_frequency_fraction * sample_rate_hz;
    ConfigStatus s;
    if (kind == ExcitationKind::Sine) {
      s = check_positive("excitation.frequency_hz", frequency_hz, "the sine frequency (Hz)");
      if (!s) return s;
      if (frequency_hz > f_max)
        return ConfigStatus::error(ConfigCode::SampleRateTooLow, "excitation.frequency_hz",
                                   "%g Hz is above %g x the control rate (%g Hz), where the base-motion "
                                   "interpolation loses accuracy; lower it or raise controller.sample_rate_hz",
                                   frequency_hz, max_frequency_fraction, f_max);
      if (amplitude < 0.0)
        return ConfigStatus::error(ConfigCode::InvalidRange, "excitation.amplitude",
                                   "the sine amplitude must be >= 0 (m), got %g; use excitation.phase for sign",
                                   amplitude);
    }
    if (kind == ExcitationKind::Random) {
      s = check_band("excitation.random_rms", random_rms, "excitation.band_low_hz", band_low_hz,
                     "excitation.band_high_hz", band_high_hz, f_max);
      if (!s) return s;
    }
    if (ambient_rms != 0.0) {
      s = check_band("excitation.ambient_rms", ambient_rms, "excitation.ambient_low_hz", ambient_low_hz,
                     "excitation.ambient_high_hz", ambient_high_hz, f_max);
      if (!s) return s;
    }
    if (direction.size() != 0 && direction.size() != n)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "excitation.direction",
                                 "needs one weight per DOF (%d), got %d; leave it empty for all ones",
                                 static_cast<int>(n), static_cast<int>(direction.size()));
    return check_finite("excitation.direction", direction);
  }

  // Weight of the main signal on DOF i.
  double weight(Eigen::Index i) const { return direction.size() ? direction(i) : 1.0; }

 private:
  static ConfigStatus check_band(const char* rms_field, double rms, const char* low_field, double low,
                                 const char* high_field, double high, double f_max) {
    if (rms < 0.0)
      return ConfigStatus::error(ConfigCode::InvalidRange, rms_field, "the rms must be >= 0 (m), got %g", rms);
    ConfigStatus s = check_positive(low_field, low, "the lower band edge (Hz)");
    if (!s) return s;
    if (!(high > low))
      return ConfigStatus::error(ConfigCode::InvalidRange, high_field,
                                 "the upper band edge (%g Hz) must exceed the lower one (%g Hz)", high, low);
    if (high > f_max)
      return ConfigStatus::error(ConfigCode::SampleRateTooLow, high_field,
                                 "%g Hz is above %g x the control rate (%g Hz), where the base-motion interpolation "
                                 "loses accuracy; lower it or raise controller.sample_rate_hz",
                                 high, max_frequency_fraction, f_max);
    return ConfigStatus::success();
  }
};

// Checks a recorded base motion: displacement (samples x n, or samples x 1 for one signal on every
// DOF through `direction`) and optional velocity of the same shape.
inline ConfigStatus check_recorded(const Eigen::MatrixXd* displacement, const Eigen::MatrixXd* velocity,
                                   Eigen::Index n) {
  if (displacement == nullptr)
    return ConfigStatus::error(ConfigCode::SizeMismatch, "base_displacement",
                               "excitation.kind is 'recorded' but no base displacement was given; pass a (samples, "
                               "%d) array sampled at controller.sample_rate_hz",
                               static_cast<int>(n));
  if (displacement->rows() < 2 || (displacement->cols() != n && displacement->cols() != 1))
    return ConfigStatus::error(ConfigCode::SizeMismatch, "base_displacement",
                               "expected (samples >= 2, %d) or (samples, 1), got (%d, %d)", static_cast<int>(n),
                               static_cast<int>(displacement->rows()), static_cast<int>(displacement->cols()));
  ConfigStatus s = check_finite("base_displacement", *displacement);
  if (!s) return s;
  if (velocity != nullptr) {
    s = check_shape("base_velocity", *velocity, displacement->rows(), displacement->cols());
    if (!s) return s;
    s = check_finite("base_velocity", *velocity);
    if (!s) return s;
  }
  return ConfigStatus::success();
}

// Knot slopes of the C2 cubic spline through uniformly spaced samples y[k * stride], k < count,
// written to slope[k * out_stride]: m_{k-1} + 4 m_k + m_{k+1} = 3 (y_{k+1} - y_{k-1}) / dt, with end
// slopes from one-sided fourth-order differences (second order for fewer than 5 samples).
inline void spline_slopes(const double* y, Eigen::Index count, Eigen::Index stride, double dt, double* slope,
                          Eigen::Index out_stride) {
  auto Y = [&](Eigen::Index k) { return y[k * stride]; };
  auto S = [&](Eigen::Index k) -> double& { return slope[k * out_stride]; };
  if (count < 2) {
    if (count == 1) S(0) = 0.0;
    return;
  }
  const Eigen::Index N = count;
  if (N == 2) {
    S(0) = S(1) = (Y(1) - Y(0)) / dt;
    return;
  }
  if (N >= 5) {
    S(0) = (-25.0 * Y(0) + 48.0 * Y(1) - 36.0 * Y(2) + 16.0 * Y(3) - 3.0 * Y(4)) / (12.0 * dt);
    S(N - 1) = (25.0 * Y(N - 1) - 48.0 * Y(N - 2) + 36.0 * Y(N - 3) - 16.0 * Y(N - 4) + 3.0 * Y(N - 5)) / (12.0 * dt);
  } else {
    S(0) = (-3.0 * Y(0) + 4.0 * Y(1) - Y(2)) / (2.0 * dt);
    S(N - 1) = (3.0 * Y(N - 1) - 4.0 * Y(N - 2) + Y(N - 3)) / (2.0 * dt);
  }
  // Thomas algorithm on the interior (diagonally dominant: stable without pivoting).
  const Eigen::Index m = N - 2;
  std::vector<double> c(static_cast<std::size_t>(m)), d(static_cast<std::size_t>(m));
  for (Eigen::Index i = 0; i < m; ++i) {
    const Eigen::Index k = i + 1;
    double rhs = 3.0 * (Y(k + 1) - Y(k - 1)) / dt;
    if (i == 0) rhs -= S(0);
    if (i == m - 1) rhs -= S(N - 1);
    const double upper = i == m - 1 ? 0.0 : 1.0;
    const std::size_t si = static_cast<std::size_t>(i);
    if (i == 0) {
      c[si] = upper / 4.0;
      d[si] = rhs / 4.0;
    } else {
      const double den = 4.0 - c[si - 1];
      c[si] = upper / den;
      d[si] = (rhs - d[si - 1]) / den;
    }
  }
  for (Eigen::Index i = m - 1; i >= 0; --i) {
    const std::size_t si = static_cast<std::size_t>(i);
    S(i + 1) = d[si] - (i == m - 1 ? 0.0 : c[si] * S(i + 2));
  }
}

}  // namespace skyreach::sim
