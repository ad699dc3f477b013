// Configuration checks shared by every configurable object. Each returns a ConfigStatus that names
// the field and says how to fix it. Design-time only: these may use double and Eigen decompositions.
#pragma once

#include <cmath>
#include <cstdio>
#include <limits>
#include <type_traits>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "status.hpp"

namespace skyreach {

// A double matrix with Derived's compile-time sizes: fixed sizes stay on the stack (no heap in configure()).
template <typename Derived>
using DoubleOf = Eigen::Matrix<double, Derived::RowsAtCompileTime, Derived::ColsAtCompileTime, 0,
                               Derived::MaxRowsAtCompileTime, Derived::MaxColsAtCompileTime>;

inline bool finite(double v) { return std::isfinite(v); }

// ---- numbers as a controller of precision Scalar holds them ----
// Configurations are designed in double; a float controller stores what it uses in float. These
// checks refuse a value that is finite in double but not in Scalar (it would overflow to inf), and a
// nonzero coefficient that would become 0 or subnormal (an adaptation gain of 0 switches adaptation
// off; a subnormal one costs ~100 cycles per operation).

template <typename Scalar>
inline const char* scalar_name() {
  return std::is_same<Scalar, float>::value ? "float" : std::is_same<Scalar, double>::value ? "double" : "Scalar";
}

// Subnormal numbers cost ~100 cycles per operation on x86 (microcode assists), which breaks
// step()'s fixed cost. step() therefore passes every input and every filter, manifold and
// reference-model state through flush_tiny(x) = (x + c) - c with c = flush_offset(): two
// instructions, branch-free, and it needs no FTZ/DAZ mode. The result is x exactly for |x| >= 2^54 c
// (1.6e-121 in double; in float, 2^-11 = 4.9e-4, below which at most one extra rounding of ulp(x)/2
// can occur), and is always 0 or a multiple of ulp(c) = 2^-507 (double) / 2^-59 (float), i.e.
// 16 sqrt(smallest normal): never subnormal, and neither is a product of two such values. NaN and
// Inf pass unchanged. It relies on IEEE arithmetic: -ffast-math (-fassociative-math) would delete
// it, and -ffinite-math-only the fault checks, so do not build the core with them.
template <typename Scalar>
constexpr Scalar flush_offset() {
  static_assert(std::numeric_limits<Scalar>::is_iec559, "IEEE float or double");
  // ulp(c) = c 2^-23 (float) or c 2^-52 (double) = 16 sqrt(smallest normal) = 2^-59 or 2^-507.
  return std::is_same<Scalar, float>::value ? Scalar(0x1p-36) : Scalar(0x1p-455);
}

// A state or estimate whose magnitude passes this (2^-10 of the largest finite Scalar) counts as
// overflowed: step() treats it as a numeric fault before it can become Inf.
template <typename Scalar>
constexpr Scalar overflow_threshold() {
  return std::numeric_limits<Scalar>::max() / Scalar(1024);
}

// Sum of |v_i| by a plain loop (Eigen's vectorised reduction costs more than it saves for the few
// entries of a controller's vectors): NaN or Inf if any entry is, huge if any entry is.
// v must not be empty.
template <typename Derived>
typename Derived::Scalar magnitude_sum(const Eigen::DenseBase<Derived>& v) noexcept {
  typename Derived::Scalar m = std::abs(v.derived().coeff(0));
  for (Eigen::Index i = 1; i < v.size(); ++i) m += std::abs(v.derived().coeff(i));
  return m;
}

// See flush_offset(): (x + c) - c, never subnormal.
template <typename Scalar>
inline Scalar flush_tiny(Scalar x, Scalar c) noexcept {
  return (x + c) - c;
}

// x (design precision) as Scalar: NotFinite if x or Scalar(x) is not finite; with nonzero_required,
// InvalidRange if a nonzero x becomes 0 or subnormal. `what` names the entry in the message.
template <typename Scalar>
ConfigStatus check_in_precision(const char* field, double x, const char* what, bool nonzero_required) {
  using L = std::numeric_limits<Scalar>;
  if (!finite(x))
    return ConfigStatus::error(ConfigCode::NotFinite, field, "%s is %g; it must be a finite number", what, x);
  const Scalar v = static_cast<Scalar>(x);
  if (!std::isfinite(v))
    return ConfigStatus::error(ConfigCode::NotFinite, field,
                               "%s = %g overflows the controller's %s (largest finite %g); rescale it or use "
                               "precision double",
                               what, x, scalar_name<Scalar>(), static_cast<double>(L::max()));
  if (nonzero_required && x != 0.0 && !(std::abs(v) >= L::min()))
    return ConfigStatus::error(ConfigCode::InvalidRange, field,
                               "%s = %g is nonzero but below the controller's %s smallest normal number %g (it "
                               "would become 0 or subnormal); rescale it or use precision double",
                               what, x, scalar_name<Scalar>(), static_cast<double>(L::min()));
  return ConfigStatus::success();
}

// Every entry of m, as check_in_precision; `what` is e.g. "k_d" and the message names the entry.
template <typename Scalar, typename Derived>
ConfigStatus check_all_in_precision(const char* field, const Eigen::DenseBase<Derived>& m, const char* what,
                                    bool nonzero_required) {
  char entry[96];
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      const double x = static_cast<double>(m.derived().coeff(i, j));
      if (m.cols() == 1)
        std::snprintf(entry, sizeof entry, "%s[%d]", what, static_cast<int>(i));
      else
        std::snprintf(entry, sizeof entry, "%s entry (%d, %d)", what, static_cast<int>(i), static_cast<int>(j));
      ConfigStatus s = check_in_precision<Scalar>(field, x, entry, nonzero_required);
      if (!s) return s;
    }
  return ConfigStatus::success();
}

inline ConfigStatus check_positive(const char* field, double v, const char* what = "value") {
  if (!finite(v))
    return ConfigStatus::error(ConfigCode::NotFinite, field, "%s must be a finite number, got %g", what, v);
  if (!(v > 0.0)) return ConfigStatus::error(ConfigCode::NotPositive, field, "%s must be > 0, got %g", what, v);
  return ConfigStatus::success();
}

template <typename Derived>
ConfigStatus check_positive_entries(const char* field, const Eigen::DenseBase<Derived>& v, const char* what) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const double x = static_cast<double>(v.derived().coeff(i));
    if (!finite(x))
      return ConfigStatus::error(ConfigCode::NotFinite, field, "%s[%d] must be a finite number, got %g", what,
                                 static_cast<int>(i), x);
    if (!(x > 0.0))
      return ConfigStatus::error(ConfigCode::NotPositive, field, "%s[%d] must be > 0, got %g", what,
                                 static_cast<int>(i), x);
  }
  return ConfigStatus::success();
}

template <typename Derived>
ConfigStatus check_finite(const char* field, const Eigen::DenseBase<Derived>& m) {
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      if (!finite(static_cast<double>(m.derived().coeff(i, j))))
        return ConfigStatus::error(ConfigCode::NotFinite, field, "entry (%d, %d) is %g; every entry must be finite",
                                   static_cast<int>(i), static_cast<int>(j),
                                   static_cast<double>(m.derived().coeff(i, j)));
  return ConfigStatus::success();
}

template <typename Derived>
ConfigStatus check_shape(const char* field, const Eigen::DenseBase<Derived>& m, Eigen::Index rows, Eigen::Index cols) {
  if (m.rows() != rows || m.cols() != cols)
    return ConfigStatus::error(ConfigCode::SizeMismatch, field, "expected shape (%d, %d), got (%d, %d)",
                               static_cast<int>(rows), static_cast<int>(cols), static_cast<int>(m.rows()),
                               static_cast<int>(m.cols()));
  return ConfigStatus::success();
}

// Symmetric: asymmetry is judged against each entry's natural scale sqrt(|A_ii A_jj|), so a badly
// scaled gain such as diag(1e14, ..., 1e3) is judged fairly.
template <typename Derived>
ConfigStatus check_symmetric(const char* field, const Eigen::MatrixBase<Derived>& m, const char* what) {
  if (m.rows() != m.cols())
    return ConfigStatus::error(ConfigCode::SizeMismatch, field, "%s must be square, got (%d, %d)", what,
                               static_cast<int>(m.rows()), static_cast<int>(m.cols()));
  ConfigStatus s = check_finite(field, m);
  if (!s) return s;
  const DoubleOf<Derived> a = m.template cast<double>();
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    for (Eigen::Index j = i + 1; j < a.cols(); ++j)
      if (!(std::abs(a(i, j) - a(j, i)) <= 1e-12 * std::sqrt(std::abs(a(i, i) * a(j, j)))))
        return ConfigStatus::error(ConfigCode::NotSymmetricPositiveDefinite, field,
                                   "%s must be symmetric, but entry (%d, %d) = %g and (%d, %d) = %g; symmetrise it "
                                   "as (A + A^T)/2",
                                   what, static_cast<int>(i), static_cast<int>(j), a(i, j), static_cast<int>(j),
                                   static_cast<int>(i), a(j, i));
  return ConfigStatus::success();
}

// Symmetric positive definite; Cholesky (LLT) decides definiteness.
template <typename Derived>
ConfigStatus check_spd(const char* field, const Eigen::MatrixBase<Derived>& m, const char* what) {
  ConfigStatus s = check_symmetric(field, m, what);
  if (!s) return s;
  const DoubleOf<Derived> a = m.template cast<double>();
  const double scale = a.cwiseAbs().maxCoeff();
  Eigen::LLT<DoubleOf<Derived>> llt(a);
  if (llt.info() != Eigen::Success || !(scale > 0.0))
    return ConfigStatus::error(ConfigCode::NotSymmetricPositiveDefinite, field,
                               "%s must be positive definite (all eigenvalues > 0); its Cholesky factorisation "
                               "failed",
                               what);
  return ConfigStatus::success();
}

}  // namespace skyreach
