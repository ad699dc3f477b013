// The simulations whose closed-loop records drive the benchmark cases (bench_cases.hpp; record() in
// recording.cpp runs them). Separate from bench_cases.hpp because simulation.hpp is the costliest
// header to compile: only recording.cpp and plant_bench.cpp include it.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdio>

#include <Eigen/Core>

#include <skyreach/sim/simulation.hpp>

#include "bench_cases.hpp"

namespace skyreach_bench {

// The simulation whose record drives the family's controllers (see bench_cases.hpp).
inline skyreach::sim::SimulationConfig simulation_config(Family f) {
  using skyreach::sim::SimulationConfig;
  SimulationConfig c = SimulationConfig::paper_10hz();
  if (f == Family::Sdof) return c;  // paper-10hz unchanged
  const FamilySpec& spec = family_spec(f);
  const Eigen::Index n = spec.n;
  const double two_pi = 2.0 * skyreach::pi;
  if (f == Family::Dof3Diagonal) {
    const double mass[3] = {1.0, 0.8, 1.2}, freq[3] = {12.0, 10.0, 14.0};
    c.plant.M = Eigen::MatrixXd::Zero(n, n);
    c.plant.K = Eigen::MatrixXd::Zero(n, n);
    c.plant.C = Eigen::MatrixXd::Zero(n, n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double k = mass[i] * (two_pi * freq[i]) * (two_pi * freq[i]);
      c.plant.M(i, i) = mass[i];
      c.plant.K(i, i) = k;
      c.plant.C(i, i) = 2.0 * 0.03 * std::sqrt(k * mass[i]);
    }
    c.plant.friction = Eigen::VectorXd::Constant(n, 0.004);
    c.excitation.direction = (Eigen::VectorXd(3) << 1.0, 0.6, -0.4).finished();
  } else {
    const double mass[6] = {1.0, 0.8, 1.2, 1.0, 0.9, 1.1};
    const double stiffness[6] = {6000.0, 5000.0, 7000.0, 5500.0, 6500.0, 6000.0};
    const double damping[6] = {2.0, 1.6, 2.2, 1.8, 2.0, 2.1};
    c.plant.M = Eigen::MatrixXd::Zero(n, n);
    c.plant.K = Eigen::MatrixXd::Zero(n, n);
    c.plant.C = Eigen::MatrixXd::Zero(n, n);
    for (Eigen::Index i = 0; i < n; ++i) {
      c.plant.M(i, i) = mass[i];
      c.plant.K(i, i) = stiffness[i];
      c.plant.C(i, i) = damping[i];
      if (i + 1 < n) {  // nearest-neighbour couplings (diagonally dominant: M, K SPD, C PSD)
        c.plant.M(i, i + 1) = c.plant.M(i + 1, i) = 0.1;
        c.plant.K(i, i + 1) = c.plant.K(i + 1, i) = -700.0;
        c.plant.C(i, i + 1) = c.plant.C(i + 1, i) = -0.2;
      }
    }
    c.plant.friction = (Eigen::VectorXd(6) << 0.02, 0.015, 0.025, 0.02, 0.01, 0.015).finished();
    c.excitation.direction = (Eigen::VectorXd(6) << 1.0, 0.6, -0.4, 0.8, -0.7, 0.5).finished();
  }
  c.plant.B = Eigen::MatrixXd::Identity(n, n);
  c.controller = controller_config<Dynamic, Dynamic, Dynamic>(spec);
  return c;
}

}  // namespace skyreach_bench
