// plant.hpp's definitions (see linkage.hpp): the eigenvalue checks and rates.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "plant.hpp"

namespace skyreach::sim {

namespace detail {

// Symmetric (check_symmetric) positive semi-definite: C and K of a passive plant.
SKYREACH_SIM_LINKAGE ConfigStatus check_symmetric_psd(const char* field, const Eigen::MatrixXd& a, const char* what) {
  ConfigStatus s = check_symmetric(field, a, what);
  if (!s) return s;
  const double scale = a.size() ? a.cwiseAbs().maxCoeff() : 0.0;
  if (scale == 0.0) return ConfigStatus::success();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(a, Eigen::EigenvaluesOnly);
  const double lmin = es.eigenvalues().minCoeff();
  if (lmin < -1e-12 * scale)
    return ConfigStatus::error(ConfigCode::NotSymmetricPositiveDefinite, field,
                               "%s must be positive semi-definite (a passive element); its smallest eigenvalue is "
                               "%g",
                               what, lmin);
  return ConfigStatus::success();
}

}  // namespace detail

SKYREACH_SIM_LINKAGE ConfigStatus Plant::configure(const PlantConfig& c) {
  ConfigStatus s = c.validate();
  if (!s) return s;
  n_ = c.dofs();
  r_ = c.actuators();
  law_ = c.friction_law();
  const Eigen::LLT<Eigen::MatrixXd> llt(c.M);

  // Characteristic rates, for the integrator's step-size check: undamped modes from the
  // generalised problem K v = w^2 M v (symmetrised with M = L L^T), damping rates from C.
  const Eigen::MatrixXd L = llt.matrixL();
  const Eigen::MatrixXd Linv = L.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(n_, n_));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ek(Linv * c.K * Linv.transpose(), Eigen::EigenvaluesOnly);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ec(Linv * c.C * Linv.transpose(), Eigen::EigenvaluesOnly);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> em(c.M, Eigen::EigenvaluesOnly);
  natural_frequencies_hz_ = ek.eigenvalues().cwiseMax(0.0).cwiseSqrt() / (2.0 * pi);
  max_damping_rate_ = std::max(0.0, ec.eigenvalues().maxCoeff());
  min_mass_ = em.eigenvalues().minCoeff();
  max_friction_ = c.friction.size() ? c.friction.maxCoeff() : 0.0;
  drift_peak_ = std::sqrt(std::max(1.0, 1.0 + c.stiffness_drift));
  return ConfigStatus::success();
}

}  // namespace skyreach::sim
