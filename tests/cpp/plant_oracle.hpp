// Eq. (1) written out directly, the plant tests' oracle: a := M^-1 (B u - C (x' - x0') -
// K (x - x0) - F phi), with the friction laws of friction.hpp. The simulator builds the same model
// once, as matrices, in its rig (rig.hpp); these tests check the model's physics (free vibration,
// RK4's order, modes, friction) on this independent formulation, and test_sim_exact.cpp holds the
// rig's integrators to each other and to closed forms.
#pragma once

#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <skyreach/sim/plant.hpp>

namespace skyreach_test {

class PlantOracle : public skyreach::sim::Plant {
 public:
  skyreach::ConfigStatus configure(const skyreach::sim::PlantConfig& c) {
    skyreach::ConfigStatus s = Plant::configure(c);
    if (!s) return s;
    const Eigen::MatrixXd minv = Eigen::LLT<Eigen::MatrixXd>(c.M).solve(Eigen::MatrixXd::Identity(c.dofs(), c.dofs()));
    minv_ = minv;
    minv_c_ = minv * c.C;
    minv_k_ = minv * c.K;
    minv_b_ = minv * c.B;
    friction_ = c.friction;
    return s;
  }

  // M^-1 B u (n) for an actuator command u (r).
  void actuator_acceleration(const double* u, double* out) const {
    for (Eigen::Index i = 0; i < minv_b_.rows(); ++i) {
      double a = 0.0;
      for (Eigen::Index j = 0; j < minv_b_.cols(); ++j) a += minv_b_(i, j) * u[j];
      out[i] = a;
    }
  }

  // x'' for state (x, v) and, for LuGre, bristle deflections z (their rates into z_rate).
  void derivative(const double* x, const double* v, const double* z, const double* x0, const double* v0,
                  const double* au, double* a, double* z_rate) const {
    const Eigen::Index n = minv_.rows();
    std::vector<double> rx(static_cast<std::size_t>(n)), rv(rx), f(rx);
    for (Eigen::Index i = 0; i < n; ++i) {
      rx[static_cast<std::size_t>(i)] = x[i] - x0[i];
      rv[static_cast<std::size_t>(i)] = v[i] - v0[i];
      double zr = 0.0;
      f[static_cast<std::size_t>(i)] =
          friction_(i) * friction_law().force(rv[static_cast<std::size_t>(i)], z ? z[i] : 0.0, zr);
      if (z_rate) z_rate[i] = zr;
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      double acc = au[i];
      for (Eigen::Index j = 0; j < n; ++j) {
        const std::size_t jj = static_cast<std::size_t>(j);
        acc -= minv_c_(i, j) * rv[jj] + minv_k_(i, j) * rx[jj] + minv_(i, j) * f[jj];
      }
      a[i] = acc;
    }
  }

  // Friction force (N) on coordinate i at relative velocity v and bristle deflection z.
  double friction_force(Eigen::Index i, double v, double z) const {
    double zr = 0.0;
    return friction_(i) * friction_law().force(v, z, zr);
  }

 private:
  Eigen::MatrixXd minv_, minv_c_, minv_k_, minv_b_;
  Eigen::VectorXd friction_;
};

}  // namespace skyreach_test
