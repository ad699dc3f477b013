// Classical fourth-order Runge-Kutta step for the simulator's continuous models.
//
// The plant and the analog sensor chain are integrated together between control samples with the
// actuator command held (a zero-order hold, as a DAC does). RK4's local error is O(h^5) and its
// global error O(h^4) for smooth right-hand sides; Coulomb friction is not smooth at zero relative
// velocity, where the order drops locally (see friction.hpp).
#pragma once

#include <cstddef>
#include <vector>

namespace skyreach::sim {

// Scratch storage for rk4_step, sized once.
struct Rk4Workspace {
  std::vector<double> k1, k2, k3, k4, tmp;
  void resize(std::size_t n) {
    k1.assign(n, 0.0);
    k2.assign(n, 0.0);
    k3.assign(n, 0.0);
    k4.assign(n, 0.0);
    tmp.assign(n, 0.0);
  }
  std::size_t size() const { return k1.size(); }
};

// Advances y (w.size() entries) from t to t + h. f(stage, t, y, dy) writes dy = f(t, y); stage is
// 0 at t, 1 and 2 at t + h/2, 3 at t + h, so a caller can tabulate time-dependent inputs (e.g. the
// base motion) per stage instead of re-evaluating them. Size > 0 fixes the state size at compile
// time (it must equal w.size()) so the vector updates unroll.
template <int Size = -1, typename F>
void rk4_step(F&& f, double t, double h, double* y, Rk4Workspace& w) {
  const std::size_t n = Size > 0 ? static_cast<std::size_t>(Size) : w.size();
  double* k1 = w.k1.data();
  double* k2 = w.k2.data();
  double* k3 = w.k3.data();
  double* k4 = w.k4.data();
  double* tmp = w.tmp.data();
  const double h2 = 0.5 * h;
  f(0, t, static_cast<const double*>(y), k1);
  for (std::size_t i = 0; i < n; ++i) tmp[i] = y[i] + h2 * k1[i];
  f(1, t + h2, static_cast<const double*>(tmp), k2);
  for (std::size_t i = 0; i < n; ++i) tmp[i] = y[i] + h2 * k2[i];
  f(2, t + h2, static_cast<const double*>(tmp), k3);
  for (std::size_t i = 0; i < n; ++i) tmp[i] = y[i] + h * k3[i];
  f(3, t + h, static_cast<const double*>(tmp), k4);
  const double h6 = h / 6.0;
  for (std::size_t i = 0; i < n; ++i) y[i] += h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
}

}  // namespace skyreach::sim
