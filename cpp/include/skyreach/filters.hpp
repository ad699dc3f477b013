// Discrete filters designed at a given sample rate from continuous parameters (omega, zeta, tau).
//
// Realisation (why it is not a direct-form biquad): a 0.5 Hz, zeta 0.7 section at 10 kHz has
// 1 + a1 + a2 ~ 1e-7, below float's spacing near 2, so a direct-form float biquad misplaces the pole
// by ~20% and its DC gain is badly wrong. Here each section is the trapezoidal (Tustin) discretisation
// of a state-space model whose states are scaled to the signal (a second-order section's states are
// p = omega^2 x1 and q = omega x1', so p equals the input at DC), written in delta form:
//
//     x[k] = x[k-1] + G x[k-1] + H (u[k-1] + u[k]),   y[k] = C x[k] + D u[k],
//     G = (I - A T/2)^-1 A T,   H = (I - A T/2)^-1 B T/2.
//
// G and H are small numbers (~ omega T) that are stored to full relative precision, never as
// 1 + tiny, and no step forms a difference of nearly equal coefficients. The state is the continuous
// state at t_k, so it can be initialised at a steady state. Tustin maps the continuous pole s to
// z = (1 + sT/2)/(1 - sT/2): ln(z)/T = s (1 + (sT)^2/12 + ...), a relative error of 1e-8 for a 1.2 Hz
// pole at 10 kHz; frequency warping is (omega T)^2/12, 3e-4 at 100 Hz and 10 kHz.
#pragma once

#include <cmath>
#include <complex>

#include <Eigen/Core>
#include <Eigen/LU>

#include "status.hpp"
#include "types.hpp"
#include "validation.hpp"

namespace skyreach {

// A continuous section of order 1 or 2, in SI units (rad/s):
//   order 2: H(s) = (b2 s^2 + b1 s + b0) / (s^2 + 2 zeta omega s + omega^2)
//   order 1: H(s) = (b1 s + b0) / (s + omega)                 (zeta unused, b2 must be 0)
struct SectionDesign {
  int order = 2;
  double b2 = 0.0, b1 = 0.0, b0 = 0.0;
  double omega = 0.0;
  double zeta = 0.0;

  std::complex<double> response(double f_hz) const {
    const std::complex<double> s(0.0, 2.0 * pi * f_hz);
    if (order == 1) return (b1 * s + b0) / (s + omega);
    return ((b2 * s + b1) * s + b0) / ((s + 2.0 * zeta * omega) * s + omega * omega);
  }
};

// The continuous designs used by the paper's loop.
namespace design {

// omega^2 / (s^2 + 2 zeta omega s + omega^2): second-order low-pass (anti-aliasing, target skyhook x/x0).
inline SectionDesign lowpass2(double omega, double zeta) { return {2, 0.0, 0.0, omega * omega, omega, zeta}; }

// omega / (s + omega): first-order low-pass.
inline SectionDesign lowpass1(double omega) { return {1, 0.0, 0.0, omega, omega, 0.0}; }

// Eq. (15): a geophone's output per unit velocity, s^2 / (s^2 + 2 zeta_g omega_g s + omega_g^2).
inline SectionDesign geophone(double omega_g, double zeta_g) { return {2, 1.0, 0.0, 0.0, omega_g, zeta_g}; }

// Geophone correction network (section III): cancels the raw geophone's poles and puts new ones at a
// lower corner, (s^2 + 2 zeta1 omega1 s + omega1^2) / (s^2 + 2 zeta2 omega2 s + omega2^2).
inline SectionDesign geophone_correction(double omega1, double zeta1, double omega2, double zeta2) {
  return {2, 1.0, 2.0 * zeta1 * omega1, omega1 * omega1, omega2, zeta2};
}

// Relative-velocity estimator of section III: s / (1 + tau s) = (1/tau) s / (s + 1/tau).
inline SectionDesign derivative(double tau) { return {1, 0.0, 1.0 / tau, 0.0, 1.0 / tau, 0.0}; }

}  // namespace design

// Highest corner (pole or zero natural frequency) allowed, as a fraction of the sample rate: above
// fs/4 Tustin's warping exceeds 27% and the section no longer resembles its design.
inline constexpr double max_corner_fraction_of_sample_rate = 0.25;

// Validates a design for a sample rate; `field` names it in the error.
inline ConfigStatus check_section_design(const SectionDesign& d, double sample_rate_hz, const char* field) {
  if (d.order != 1 && d.order != 2)
    return ConfigStatus::error(ConfigCode::InvalidOption, field, "order must be 1 or 2, got %d", d.order);
  ConfigStatus s = check_positive(field, sample_rate_hz, "sample rate (Hz)");
  if (!s) return s;
  s = check_positive(field, d.omega, "pole natural frequency omega (rad/s)");
  if (!s) return s;
  if (d.order == 2) {
    s = check_positive(field, d.zeta, "damping ratio zeta");
    if (!s) return s;
  } else if (d.b2 != 0.0) {
    return ConfigStatus::error(ConfigCode::InvalidOption, field, "a first-order section has no b2 (got %g)", d.b2);
  }
  if (!finite(d.b0) || !finite(d.b1) || !finite(d.b2))
    return ConfigStatus::error(ConfigCode::NotFinite, field, "numerator coefficients must be finite");
  const double f_pole = d.omega / (2.0 * pi);
  const double f_zero = d.order == 2 && d.b2 != 0.0 ? std::sqrt(std::abs(d.b0 / d.b2)) / (2.0 * pi) : 0.0;
  const double f_max = f_pole > f_zero ? f_pole : f_zero;
  if (f_max > max_corner_fraction_of_sample_rate * sample_rate_hz)
    return ConfigStatus::error(ConfigCode::SampleRateTooLow, field,
                               "corner at %g Hz is above fs/4 = %g Hz; raise the sample rate to at least %g Hz "
                               "or lower the corner",
                               f_max, max_corner_fraction_of_sample_rate * sample_rate_hz,
                               f_max / max_corner_fraction_of_sample_rate);
  return ConfigStatus::success();
}

// Coefficients of one channel in delta form, in design precision (double).
template <int Order>
struct SectionCoefficients {
  Eigen::Matrix<double, Order, Order> G;
  Eigen::Matrix<double, Order, 1> H;
  Eigen::Matrix<double, 1, Order> C;
  double D = 0.0;
};

// Discretises a validated design (see the header comment for the realisation).
template <int Order>
SectionCoefficients<Order> discretise(const SectionDesign& d, double sample_rate_hz) {
  static_assert(Order == 1 || Order == 2, "sections are of order 1 or 2");
  const double T = 1.0 / sample_rate_hz;
  const double w = d.omega;
  SectionCoefficients<Order> c;
  if constexpr (Order == 2) {
    // A = [[0, w], [-w, -2 zeta w]], B = [0, w]^T, states p = w^2 x1, q = w x1'.
    const double a = w * T / 2.0;
    const double b = d.zeta * w * T;
    // (I - A T/2) = [[1, -a], [a, 1 + b]]; det > 1, no cancellation.
    const double det = 1.0 + b + a * a;
    Eigen::Matrix2d Minv;
    Minv << (1.0 + b) / det, a / det, -a / det, 1.0 / det;
    Eigen::Matrix2d AT;
    AT << 0.0, w * T, -w * T, -2.0 * d.zeta * w * T;
    c.G = Minv * AT;
    c.H = Minv * Eigen::Vector2d(0.0, w * T / 2.0);
    c.C << (d.b0 - d.b2 * w * w) / (w * w), (d.b1 - d.b2 * 2.0 * d.zeta * w) / w;
    c.D = d.b2;
  } else {
    // x' = -w x + w u (x equals u at DC), y = ((b0 - b1 w)/w) x + b1 u.
    const double m = 1.0 / (1.0 + w * T / 2.0);
    c.G(0, 0) = -m * w * T;
    c.H(0) = m * w * T / 2.0;
    c.C(0) = (d.b0 - d.b1 * w) / w;
    c.D = d.b1;
  }
  return c;
}

// A bank of N independent channels of the same order (one per degree of freedom), each with its own
// design. step() is noexcept, allocation-free and of fixed cost. For Dynamic N, storage is sized by
// resize() at configuration time.
template <typename Scalar, int Order, int N>
class FilterBank {
  static_assert(Order == 1 || Order == 2, "sections are of order 1 or 2");

 public:
  static constexpr int kCoefficients = Order * Order + 2 * Order + 1;  // G, H, C, D
  using Channels = Vector<Scalar, N>;

  FilterBank() {
    if constexpr (N != Dynamic) resize(N);
  }

  // Sizes the bank (configuration time; allocates only for Dynamic N). Returns false if a fixed size
  // does not match.
  bool resize(Eigen::Index channels) {
    if (!fit_size(coeff_, channels, kCoefficients) || !fit_size(state_, channels, Order + 1)) return false;
    coeff_.setZero();
    state_.setZero();
    return true;
  }

  Eigen::Index channels() const { return coeff_.rows(); }

  // Designs channel i for the given sample rate. `coefficient_field` (default: field) is named if a
  // discretised coefficient does not fit Scalar (overflows, or a nonzero one becomes 0 or subnormal).
  ConfigStatus configure_channel(Eigen::Index i, const SectionDesign& d, double sample_rate_hz, const char* field,
                                 const char* coefficient_field = nullptr) {
    if (d.order != Order)
      return ConfigStatus::error(ConfigCode::InvalidOption, field, "this filter takes order-%d sections, got %d", Order,
                                 d.order);
    ConfigStatus s = check_section_design(d, sample_rate_hz, field);
    if (!s) return s;
    const SectionCoefficients<Order> c = discretise<Order>(d, sample_rate_hz);
    const char* cf = coefficient_field != nullptr ? coefficient_field : field;
    s = check_all_in_precision<Scalar>(cf, c.G, "discretised coefficient G", true);
    if (s) s = check_all_in_precision<Scalar>(cf, c.H, "discretised coefficient H", true);
    if (s) s = check_all_in_precision<Scalar>(cf, c.C, "discretised coefficient C", true);
    if (s) s = check_in_precision<Scalar>(cf, c.D, "discretised coefficient D", true);
    if (!s) return s;
    Eigen::Index k = 0;
    for (int r = 0; r < Order; ++r)
      for (int q = 0; q < Order; ++q) coeff_(i, k++) = static_cast<Scalar>(c.G(r, q));
    for (int r = 0; r < Order; ++r) coeff_(i, k++) = static_cast<Scalar>(c.H(r));
    for (int r = 0; r < Order; ++r) coeff_(i, k++) = static_cast<Scalar>(c.C(r));
    coeff_(i, k) = static_cast<Scalar>(c.D);
    return ConfigStatus::success();
  }

  // Puts every channel at the steady state of a constant input u (DC: p = u, q = 0).
  template <typename Derived>
  void reset(const Eigen::MatrixBase<Derived>& u) noexcept {
    for (Eigen::Index i = 0; i < channels(); ++i) {
      state_(i, 0) = u(i);
      if constexpr (Order == 2) state_(i, 1) = Scalar(0);
      state_(i, Order) = u(i);
    }
  }
  void reset_zero() noexcept { state_.setZero(); }
  // States zero and u the previous input: the output is D u, the section's high-frequency gain (a
  // geophone correction network then passes the current reading through).
  template <typename Derived>
  void reset_passthrough(const Eigen::MatrixBase<Derived>& u) noexcept {
    state_.template leftCols<Order>().setZero();
    for (Eigen::Index i = 0; i < channels(); ++i) state_(i, Order) = u(i);
  }

  // Sum of |state| over every channel (not the stored inputs): a cheap, fixed-cost health figure; it is
  // NaN or Inf if any state is, and huge if any state is.
  Scalar state_magnitude() const noexcept { return state_.template leftCols<Order>().cwiseAbs().sum(); }

  // One sample on every channel: y = H(u). No allocation, fixed cost.
  template <typename In, typename Out>
  void step(const Eigen::MatrixBase<In>& u, Eigen::MatrixBase<Out> const& y_out) noexcept {
    Eigen::MatrixBase<Out>& y = const_cast<Eigen::MatrixBase<Out>&>(y_out);
    for (Eigen::Index i = 0; i < channels(); ++i) y(i) = step_channel(i, u(i));
  }

  // One sample on channel i. A state decaying passes flush_tiny() (never subnormal) (branch-free),
  // so a quiet input never leaves subnormal states behind (each costs ~100 cycles per operation).
  Scalar step_channel(Eigen::Index i, Scalar u) noexcept {
    const Scalar tiny = flush_offset<Scalar>();
    const Scalar drive = state_(i, Order) + u;  // u[k-1] + u[k]
    if constexpr (Order == 2) {
      const Scalar p = state_(i, 0), q = state_(i, 1);
      state_(i, 0) = flush_tiny(p + (coeff_(i, 0) * p + coeff_(i, 1) * q + coeff_(i, 4) * drive), tiny);
      state_(i, 1) = flush_tiny(q + (coeff_(i, 2) * p + coeff_(i, 3) * q + coeff_(i, 5) * drive), tiny);
      state_(i, 2) = u;
      return coeff_(i, 6) * state_(i, 0) + coeff_(i, 7) * state_(i, 1) + coeff_(i, 8) * u;
    } else {
      const Scalar x = state_(i, 0);
      state_(i, 0) = flush_tiny(x + (coeff_(i, 0) * x + coeff_(i, 1) * drive), tiny);
      state_(i, 1) = u;
      return coeff_(i, 2) * state_(i, 0) + coeff_(i, 3) * u;
    }
  }

  // ---- analysis (design time; computed from the coefficients actually stored, in Scalar) ----

  // The stored coefficients of channel i, widened to double.
  SectionCoefficients<Order> coefficients(Eigen::Index i) const {
    SectionCoefficients<Order> c;
    Eigen::Index k = 0;
    for (int r = 0; r < Order; ++r)
      for (int q = 0; q < Order; ++q) c.G(r, q) = static_cast<double>(coeff_(i, k++));
    for (int r = 0; r < Order; ++r) c.H(r) = static_cast<double>(coeff_(i, k++));
    for (int r = 0; r < Order; ++r) c.C(r) = static_cast<double>(coeff_(i, k++));
    c.D = static_cast<double>(coeff_(i, k));
    return c;
  }

  // Frequency response of channel i's discrete realisation at f_hz for sample rate fs:
  // X ((z - 1) I - G) = H (z + 1) U, Y = C X + D U, with z - 1 formed without cancellation.
  std::complex<double> frequency_response(Eigen::Index i, double f_hz, double sample_rate_hz) const {
    using cd = std::complex<double>;
    const SectionCoefficients<Order> c = coefficients(i);
    const double th = 2.0 * pi * f_hz / sample_rate_hz;
    const cd half = std::polar(1.0, th / 2.0);
    const cd zm1 = cd(0.0, 2.0 * std::sin(th / 2.0)) * half;  // e^{j th} - 1
    const cd zp1 = cd(2.0 * std::cos(th / 2.0), 0.0) * half;  // e^{j th} + 1
    Eigen::Matrix<cd, Order, Order> Mz = -c.G.template cast<cd>();
    for (int r = 0; r < Order; ++r) Mz(r, r) += zm1;
    const Eigen::Matrix<cd, Order, 1> x = Mz.inverse() * (c.H.template cast<cd>() * zp1);
    return (c.C.template cast<cd>() * x)(0, 0) + c.D;
  }

  // Continuous-time equivalents ln(z)/T of channel i's discrete poles, with z - 1 = eig(G) so the
  // slow poles keep full precision (z itself would round to 1 - 3e-4 +/- 1e-16).
  Eigen::Matrix<std::complex<double>, Order, 1> equivalent_poles(Eigen::Index i, double sample_rate_hz) const {
    using cd = std::complex<double>;
    const SectionCoefficients<Order> c = coefficients(i);
    Eigen::Matrix<cd, Order, 1> out;
    if constexpr (Order == 2) {
      const double tr = c.G.trace(), det = c.G.determinant();
      const cd disc = std::sqrt(cd(tr * tr / 4.0 - det, 0.0));
      // Roots of l^2 - tr l + det: pick the stable formula for each root.
      const cd l1 = tr / 2.0 + (tr >= 0 ? disc : -disc);
      const cd l2 = (std::abs(l1) > 0.0) ? cd(det, 0.0) / l1 : cd(0.0, 0.0);
      out(0) = log1p_complex(l1) * sample_rate_hz;
      out(1) = log1p_complex(l2) * sample_rate_hz;
    } else {
      out(0) = log1p_complex(cd(c.G(0, 0), 0.0)) * sample_rate_hz;
    }
    return out;
  }

  // Channel state (p, q or x, then the previous input), for tests and diagnostics.
  const Matrix<Scalar, N, Order + 1>& state() const { return state_; }
  Matrix<Scalar, N, Order + 1>& state() { return state_; }

  // Every state (snapshots, snapshot.hpp); the coefficients are configuration.
  template <class V>
  void visit_state(V&& v) {
    v(state_);
  }

 private:
  // ln(1 + l) for complex l, accurate for small |l|.
  static std::complex<double> log1p_complex(std::complex<double> l) {
    // ln|1+l| = 0.5 log1p(2 Re l + |l|^2); arg(1+l) = atan2(Im l, 1 + Re l)
    const double re = 0.5 * std::log1p(2.0 * l.real() + std::norm(l));
    const double im = std::atan2(l.imag(), 1.0 + l.real());
    return {re, im};
  }

  Matrix<Scalar, N, kCoefficients> coeff_;
  Matrix<Scalar, N, Order + 1> state_;
};

}  // namespace skyreach
