// Persistent excitation, eq. (14): the adaptation law (12) identifies the parameters only if there
// are alpha, delta > 0 with  integral_{t0}^{t0+delta} Y^T Y dt >= alpha I  for every t0.
//
// From a record of the regressor's four signals (one row per control sample, the RegressorSignals
// of regressor.hpp: d, d', the mass signal C-bar z - K-bar d, sgn d'), this computes over windows
// [t0, t0 + delta) the p x p Gram matrix
//
//   G = integral Y^T Y dt  ~=  T sum_k Y_k^T Y_k,   T = 1/fs, rows k with t0 <= k T < t0 + delta,
//
// with Y_k the dense n x p regressor of sample k built by Regressor::dense() (the same layout and
// parameter order as the controller, eq. 18), and what the paper reads off it (section III, 10 Hz:
// "singular values 2.0, 8.64e-8, 7.18e-8, and 0 ... not persistently excited"):
//
//   singular values   of G, descending (G is symmetric PSD: they are its eigenvalues). The smallest
//                     is the largest alpha of eq. (14) for this window.
//   condition number  sigma_max / sigma_min of G (+inf if sigma_min = 0; NaN if G = 0). It mixes units
//                     (d in m, sgn d' dimensionless), so it also measures scaling, not only collinearity.
//   correlation       R_ij = G_ij / sqrt(G_ii G_jj): G with every column of Y scaled to unit L2 norm over
//                     the window. Its singular values and condition number are unit-free: a condition
//                     number near 1 is a well-excited window, a large one a (nearly) collinear one.
//   column angle      theta_ij = acos(|G_ij| / sqrt(G_ii G_jj)) in degrees, 0..90: the angle between
//                     columns Y_i(t) and Y_j(t) as functions of time in L2 over the window. 0 deg:
//                     collinear (one parameter's error can cancel another's, as Y3 ~ -K-bar Y1 at 10 Hz),
//                     90 deg: orthogonal. The ratio is capped at 1 against rounding (Cauchy-Schwarz).
//   A column that is zero over the window (G_ii = 0) makes its angles and the correlation NaN.
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SVD>

#include "../regressor.hpp"
#include "../status.hpp"
#include "time_window.hpp"

namespace skyreach::analysis {

// Views of the regressor's signal records, each N x n (rows: samples at t_k = k / fs). Views, not
// copies: build it where it is passed, e.g. excitation_gram({r.d, r.dd, r.m, r.f}, ...).
struct RegressorRecord {
  Eigen::Ref<const Eigen::MatrixXd> displacement;       // d                  -> K columns
  Eigen::Ref<const Eigen::MatrixXd> relative_velocity;  // d'                 -> C columns
  Eigen::Ref<const Eigen::MatrixXd> mass_signal;        // C-bar z - K-bar d  -> M columns
  Eigen::Ref<const Eigen::MatrixXd> friction_signal;    // sgn d'             -> F columns; ignored (may be
                                                        //   empty) when the layout has no F
};

// Consecutive windows [start + i window, start + (i + 1) window), i < count.
struct GramWindows {
  std::vector<std::string> parameter_names;  // p names, Regressor::parameter_name: k, c, m, f or K[0,1], ...
  Eigen::VectorXd t_first, t_last;           // window bounds, s
  std::vector<Eigen::MatrixXd> gram;         // G per window, p x p, in (unit of Y_i)(unit of Y_j) s
  Eigen::MatrixXd singular_values;           // windows x p, descending
  Eigen::VectorXd condition_number;          // per window
  std::vector<Eigen::MatrixXd> correlation;  // R per window, p x p, unit diagonal
  Eigen::MatrixXd correlation_singular_values;
  Eigen::VectorXd correlation_condition_number;
  std::vector<Eigen::MatrixXd> angle_deg;  // theta per window, p x p, degrees
};

// Singular values of a symmetric PSD matrix, descending.
inline Eigen::VectorXd singular_values(const Eigen::Ref<const Eigen::MatrixXd>& G) {
  return Eigen::JacobiSVD<Eigen::MatrixXd>(G).singularValues();
}

// sigma_max / sigma_min of descending singular values: +inf if sigma_min = 0, NaN if all are 0 or any is NaN.
inline double condition_number(const Eigen::Ref<const Eigen::VectorXd>& sv) {
  if (sv.size() == 0 || !sv.allFinite() || !(sv(0) > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  const double lo = sv(sv.size() - 1);
  return lo > 0.0 ? sv(0) / lo : std::numeric_limits<double>::infinity();
}

// R_ij = G_ij / sqrt(G_ii G_jj); NaN entries where G_ii or G_jj is 0.
inline Eigen::MatrixXd correlation_matrix(const Eigen::Ref<const Eigen::MatrixXd>& G) {
  const Eigen::Index p = G.rows();
  Eigen::MatrixXd R(p, p);
  for (Eigen::Index i = 0; i < p; ++i)
    for (Eigen::Index j = 0; j < p; ++j) {
      const double norm2 = G(i, i) * G(j, j);
      R(i, j) = norm2 > 0.0 ? (i == j ? 1.0 : G(i, j) / std::sqrt(norm2)) : std::numeric_limits<double>::quiet_NaN();
    }
  return R;
}

// theta_ij = acos(|G_ij| / sqrt(G_ii G_jj)) in degrees.
inline double column_angle_deg(const Eigen::Ref<const Eigen::MatrixXd>& G, Eigen::Index i, Eigen::Index j) {
  const double norm2 = G(i, i) * G(j, j);
  if (!(norm2 > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  if (i == j) return 0.0;
  const double cosine = std::fmin(1.0, std::abs(G(i, j)) / std::sqrt(norm2));
  return std::acos(cosine) * (180.0 / 3.14159265358979323846);
}

inline Eigen::MatrixXd column_angles_deg(const Eigen::Ref<const Eigen::MatrixXd>& G) {
  Eigen::MatrixXd A(G.rows(), G.cols());
  for (Eigen::Index i = 0; i < G.rows(); ++i)
    for (Eigen::Index j = 0; j < G.cols(); ++j) A(i, j) = column_angle_deg(G, i, j);
  return A;
}

namespace detail {

inline ConfigStatus check_signal(const Eigen::Ref<const Eigen::MatrixXd>& m, const char* field, Eigen::Index rows,
                                 Eigen::Index cols) {
  if (m.rows() != rows || m.cols() != cols)
    return ConfigStatus::error(
        ConfigCode::SizeMismatch, field, "expected shape (%d, %d) (samples x DOF, like displacement), got (%d, %d)",
        static_cast<int>(rows), static_cast<int>(cols), static_cast<int>(m.rows()), static_cast<int>(m.cols()));
  return check_record_finite(m, field);
}

}  // namespace detail

// Checks the record against the layout: every used signal N x n with the displacement's shape, and finite.
inline ConfigStatus check_regressor_record(const RegressorRecord& r, const RegressorLayout& layout) {
  const Eigen::Index N = r.displacement.rows(), n = r.displacement.cols();
  if (N == 0 || n == 0)
    return ConfigStatus::error(ConfigCode::SizeMismatch, "displacement", "the record is empty (%d samples x %d DOF)",
                               static_cast<int>(N), static_cast<int>(n));
  ConfigStatus s = detail::check_signal(r.displacement, "displacement", N, n);
  if (!s) return s;
  if (!(s = detail::check_signal(r.relative_velocity, "relative_velocity", N, n))) return s;
  if (!(s = detail::check_signal(r.mass_signal, "mass_signal", N, n))) return s;
  if (layout.friction && !(s = detail::check_signal(r.friction_signal, "friction_signal", N, n))) return s;
  return ConfigStatus::success();
}

// G over rows [first, last) (checked by the caller): T sum_k Y_k^T Y_k, Y_k from Regressor::dense().
inline Eigen::MatrixXd gram_matrix(const RegressorRecord& r, const Regressor<double, Dynamic, Dynamic>& reg, double fs,
                                   SampleRange rows) {
  const Eigen::Index n = reg.dofs(), p = reg.parameters();
  RegressorSignals<double, Dynamic> s;
  s.resize(n);
  Eigen::MatrixXd Y(n, p), G = Eigen::MatrixXd::Zero(p, p);
  for (Eigen::Index k = rows.first; k < rows.last; ++k) {
    s.displacement = r.displacement.row(k).transpose();
    s.relative_velocity = r.relative_velocity.row(k).transpose();
    s.mass_signal = r.mass_signal.row(k).transpose();
    if (reg.layout().friction) s.friction_signal = r.friction_signal.row(k).transpose();
    reg.dense(s, Y);
    G.noalias() += Y.transpose() * Y;
  }
  return G / fs;
}

// Windows [start + i window, start + (i + 1) window) for i < count (count <= 0: as many whole windows
// as the record holds from start). Errors name the argument: displacement, relative_velocity,
// mass_signal, friction_signal (shape, non-finite sample), fs, start, window, count (a window past
// the record's end or before its start).
inline ConfigStatus excitation_gram(const RegressorRecord& r, const RegressorLayout& layout, double fs, double start,
                                    double window, Eigen::Index count, GramWindows& out) {
  ConfigStatus s = check_sample_rate(fs);
  if (!s) return s;
  if (!(s = check_regressor_record(r, layout))) return s;
  Regressor<double, Dynamic, Dynamic> reg;
  if (!(s = reg.configure(r.displacement.cols(), layout))) return s;
  const Eigen::Index N = r.displacement.rows();
  if (!std::isfinite(window) || !(window > 0.0))
    return ConfigStatus::error(std::isfinite(window) ? ConfigCode::NotPositive : ConfigCode::NotFinite, "window",
                               "the window length must be a finite number > 0 s, got %g", window);
  if (!std::isfinite(start) || row_at_or_after(start, fs) < 0 || row_at_or_after(start, fs) >= N)
    return ConfigStatus::error(std::isfinite(start) ? ConfigCode::InvalidRange : ConfigCode::NotFinite, "start",
                               "the first window must start inside the record [0, %g) s, got %g",
                               static_cast<double>(N) / fs, start);
  if (window * fs < 1.0)
    return ConfigStatus::error(ConfigCode::InvalidRange, "window",
                               "a %g s window holds no sample at %g Hz; use window >= 1/fs = %g s", window, fs,
                               1.0 / fs);
  if (count <= 0) {
    count = 0;
    while (row_at_or_after(start + static_cast<double>(count + 1) * window, fs) <= N) ++count;
    if (count == 0)
      return ConfigStatus::error(ConfigCode::InvalidRange, "window",
                                 "a %g s window from %g s does not fit in the record [0, %g) s", window, start,
                                 static_cast<double>(N) / fs);
  }
  for (Eigen::Index i = 0; i < count; ++i) {
    const double a = start + static_cast<double>(i) * window, b = a + window;
    if (!(s = check_window(a, b, fs, N, "count"))) return s;
  }
  const Eigen::Index p = reg.parameters();
  out = GramWindows{};
  char name[32];
  for (Eigen::Index j = 0; j < p; ++j) {
    reg.parameter_name(j, name, sizeof name);
    out.parameter_names.emplace_back(name);
  }
  out.t_first.resize(count);
  out.t_last.resize(count);
  out.singular_values.resize(count, p);
  out.condition_number.resize(count);
  out.correlation_singular_values.resize(count, p);
  out.correlation_condition_number.resize(count);
  for (Eigen::Index i = 0; i < count; ++i) {
    const double a = start + static_cast<double>(i) * window, b = a + window;
    out.t_first(i) = a;
    out.t_last(i) = b;
    const Eigen::MatrixXd G = gram_matrix(r, reg, fs, rows_of(a, b, fs));
    const Eigen::VectorXd sv = singular_values(G);
    out.singular_values.row(i) = sv.transpose();
    out.condition_number(i) = condition_number(sv);
    Eigen::MatrixXd R = correlation_matrix(G);
    if (R.allFinite()) {
      const Eigen::VectorXd rsv = singular_values(R);
      out.correlation_singular_values.row(i) = rsv.transpose();
      out.correlation_condition_number(i) = condition_number(rsv);
    } else {
      out.correlation_singular_values.row(i).setConstant(std::numeric_limits<double>::quiet_NaN());
      out.correlation_condition_number(i) = std::numeric_limits<double>::quiet_NaN();
    }
    out.angle_deg.push_back(column_angles_deg(G));
    out.correlation.push_back(std::move(R));
    out.gram.push_back(G);
  }
  return ConfigStatus::success();
}

}  // namespace skyreach::analysis
