// Configuration checks shared by every configurable object. Each returns a ConfigStatus that names
// the field and says how to fix it. Design-time only: these may use double and Eigen decompositions.
#pragma once

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "status.hpp"

namespace skyreach {

// A double matrix with Derived's compile-time sizes: fixed sizes stay on the stack (no heap in configure()).
template <typename Derived>
using DoubleOf = Eigen::Matrix<double, Derived::RowsAtCompileTime, Derived::ColsAtCompileTime, 0,
                               Derived::MaxRowsAtCompileTime, Derived::MaxColsAtCompileTime>;

inline bool finite(double v) { return std::isfinite(v); }

template <typename Derived>
bool all_finite(const Eigen::DenseBase<Derived>& m) {
  return m.allFinite();
}

inline ConfigStatus check_positive(const char* field, double v, const char* what = "value") {
  if (!finite(v)) return ConfigStatus::error(ConfigCode::NotFinite, field, "%s must be a finite number, got %g", what, v);
  if (!(v > 0.0))
    return ConfigStatus::error(ConfigCode::NotPositive, field, "%s must be > 0, got %g", what, v);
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
