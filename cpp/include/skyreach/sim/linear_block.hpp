// One linear time-invariant part of the rig, driven by the base motion, held inputs and white noise:
//
//     y' = A y + E j + G w + Bn n(t)
//
//   y   the block's states (ny)
//   j   the base motion's jet over the current control interval, per DOF [x0, x0', x0'', x0''']
//       (4 n): the cubic Hermite segment between two samples (hermite.hpp) is exactly the solution
//       of the chain j' = N j (x0'''' = 0), so the base motion enters an augmented exponential
//   w   inputs held over the step (actuator command after the DAC, friction forces)
//   n   white noise sources, one-sided densities rho (intensity rho^2 / 2), each from its own stream
//
// discretise(h, levels) computes, for h_l = h / 2^l, l = 0..levels, the exact step
//     y(t + h_l) = M_l [y; j; w] + noise_l,   noise_l ~ N(0, Q_l) exactly,
// M_l being the top rows of exp([[A, E, G], [0, N, 0], [0, 0, 0]] h_l) and Q_l the Van Loan
// covariance (matrix_exponential.hpp). Level 0 is the whole control interval; the finer levels are
// the binary ladder on which friction events are located (rig.hpp). derivative() is the same model
// for the RK4 reference, with the noise as held inputs.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "linkage.hpp"
#include "matrix_exponential.hpp"
#include "random.hpp"

namespace skyreach::sim {

// Advances a base-motion jet (4 entries per DOF, [x0, x0', x0'', x0''']) by h, exactly for a cubic.
inline void advance_jet(double* j, std::size_t dofs, double h) {
  const double h2 = 0.5 * h * h, h3 = h2 * h / 3.0;
  for (std::size_t i = 0; i < dofs; ++i) {
    double* q = j + 4 * i;
    q[0] += h * q[1] + h2 * q[2] + h3 * q[3];
    q[1] += h * q[2] + h2 * q[3];
    q[2] += h * q[3];
  }
}

class LinearBlock {
 public:
  // A (ny x ny), E (ny x 4n), G (ny x nw), Bn (ny x ns) with densities (ns).
  void set_model(const Eigen::MatrixXd& A, const Eigen::MatrixXd& E, const Eigen::MatrixXd& G,
                 const Eigen::MatrixXd& Bn, const Eigen::VectorXd& densities) {
    A_ = A;
    E_ = E;
    G_ = G;
    Bn_ = Bn;
    densities_ = densities;
    ny_ = A.rows();
    nj_ = E.cols();
    nw_ = G.cols();
    levels_.clear();
  }

  Eigen::Index states() const { return ny_; }
  Eigen::Index jet_size() const { return nj_; }
  Eigen::Index inputs() const { return nw_; }
  Eigen::Index noise_sources() const { return Bn_.cols(); }
  const Eigen::MatrixXd& A() const { return A_; }
  const Eigen::MatrixXd& noise_input() const { return Bn_; }
  const Eigen::VectorXd& noise_densities() const { return densities_; }

  // The exact steps of h / 2^l for l = 0..levels (with the noise roots if `noise`).
  SKYREACH_SIM_LINKAGE void discretise(double h, int levels, bool noise);
  int levels() const { return static_cast<int>(levels_.size()) - 1; }
  double step_length(int level) const { return levels_[static_cast<std::size_t>(level)].h; }

  // out = M_l [y; j; w] (no noise); out (ny) may not alias the inputs. M_l is stored column by
  // column, so the product is a sum of columns scaled by the inputs: it vectorises across the rows
  // and needs no packing of [y; j; w] into one vector.
  void step(int level, const double* y, const double* j, const double* w, double* out) const {
    const double* M = levels_[static_cast<std::size_t>(level)].M.data();
    // The rig's common block sizes at compile time (SDOF plant with anti-aliasing and its noise,
    // SDOF target and base sensor): the compiler then unrolls the columns.
    if (ny_ == 8 && nj_ == 4 && nw_ == 2) return columns<8, 8, 4, 2>(M, y, j, w, out);
    if (ny_ == 2 && nj_ == 4 && nw_ == 0) return columns<2, 2, 4, 0>(M, y, j, w, out);
    if (ny_ == 4 && nj_ == 0 && nw_ == 0) return columns<4, 4, 0, 0>(M, y, j, w, out);
    const Eigen::Index R = ny_;
    for (Eigen::Index r = 0; r < R; ++r) out[r] = 0.0;
    auto add = [&](const double* x, Eigen::Index count) {
      for (Eigen::Index c = 0; c < count; ++c, M += R) {
        const double xc = x[c];
        for (Eigen::Index r = 0; r < R; ++r) out[r] += M[r] * xc;
      }
    };
    add(y, ny_);
    add(j, nj_);
    add(w, nw_);
  }

  // The states the noise sources reach (closed under A: the filters they drive and what those
  // drive), ascending. The noise's part of the state lives on them alone: the rest stays 0.
  std::vector<int> noise_reach() const {
    std::vector<bool> reached(static_cast<std::size_t>(ny_), false);
    for (Eigen::Index s = 0; s < Bn_.cols(); ++s)
      if (densities_(s) > 0.0) mark_reached(s, reached);
    std::vector<int> rows;
    for (Eigen::Index r = 0; r < ny_; ++r)
      if (reached[static_cast<std::size_t>(r)]) rows.push_back(static_cast<int>(r));
    return rows;
  }

  // Adds the exact noise of a level-l step to y, source s drawing from rng[s].
  void add_noise(int level, double* y, NormalSource* rng) const {
    const Level& L = levels_[static_cast<std::size_t>(level)];
    for (std::size_t s = 0; s < L.noise.size(); ++s) {
      const NoiseRoot& nr = L.noise[s];
      const Eigen::Index k = static_cast<Eigen::Index>(nr.rows.size());
      if (k == 0) continue;
      double* xi = xi_.data();
      for (Eigen::Index c = 0; c < k; ++c) xi[c] = rng[s].normal();
      for (Eigen::Index r = 0; r < k; ++r) {
        double acc = 0.0;
        for (Eigen::Index c = 0; c < k; ++c) acc += nr.root(r, c) * xi[c];
        y[nr.rows[static_cast<std::size_t>(r)]] += acc;
      }
    }
  }

  // dy = A y + E j + G w + Bn n (the RK4 reference's right-hand side; n held noise values).
  void derivative(const double* y, const double* j, const double* w, const double* n, double* dy) const {
    for (Eigen::Index r = 0; r < ny_; ++r) {
      double acc = 0.0;
      for (Eigen::Index c = 0; c < ny_; ++c) acc += A_(r, c) * y[c];
      for (Eigen::Index c = 0; c < nj_; ++c) acc += E_(r, c) * j[c];
      for (Eigen::Index c = 0; c < nw_; ++c) acc += G_(r, c) * w[c];
      if (n != nullptr)
        for (Eigen::Index c = 0; c < Bn_.cols(); ++c) acc += Bn_(r, c) * n[c];
      dy[r] = acc;
    }
  }

 private:
  struct NoiseRoot {
    std::vector<int> rows;  // states the source reaches (a filter's p, p')
    Eigen::MatrixXd root;   // rows x rows, root root^T = Q on those rows
  };
  struct Level {
    double h = 0.0;
    Eigen::MatrixXd M;  // ny x (ny + nj + nw), column-major
    std::vector<NoiseRoot> noise;
  };
  // Marks the states source s reaches: those it drives, and what they drive, transitively.
  void mark_reached(Eigen::Index s, std::vector<bool>& reached) const {
    std::vector<int> stack;
    for (Eigen::Index r = 0; r < ny_; ++r)
      if (Bn_(r, s) != 0.0 && !reached[static_cast<std::size_t>(r)]) {
        reached[static_cast<std::size_t>(r)] = true;
        stack.push_back(static_cast<int>(r));
      }
    while (!stack.empty()) {
      const int c = stack.back();
      stack.pop_back();
      for (Eigen::Index r = 0; r < ny_; ++r)
        if (!reached[static_cast<std::size_t>(r)] && A_(r, c) != 0.0) {
          reached[static_cast<std::size_t>(r)] = true;
          stack.push_back(static_cast<int>(r));
        }
    }
  }

  // out = [M_y M_j M_w] [y; j; w] with the sizes known: Eigen unrolls the columns and vectorises
  // each across the rows (column-major storage).
  template <int R, int NY, int NJ, int NW>
  static void columns(const double* M, const double* y, const double* j, const double* w, double* out) {
    using Out = Eigen::Matrix<double, R, 1>;
    Out acc = Eigen::Map<const Eigen::Matrix<double, R, NY>>(M).lazyProduct(
        Eigen::Map<const Eigen::Matrix<double, NY, 1>>(y));
    if constexpr (NJ > 0)
      acc.noalias() += Eigen::Map<const Eigen::Matrix<double, R, NJ>>(M + R * NY)
                           .lazyProduct(Eigen::Map<const Eigen::Matrix<double, NJ, 1>>(j));
    if constexpr (NW > 0)
      acc.noalias() += Eigen::Map<const Eigen::Matrix<double, R, NW>>(M + R * (NY + NJ))
                           .lazyProduct(Eigen::Map<const Eigen::Matrix<double, NW, 1>>(w));
    Eigen::Map<Out> dst(out);
    dst = acc;
  }

  Eigen::MatrixXd A_, E_, G_, Bn_;
  Eigen::VectorXd densities_;
  Eigen::Index ny_ = 0, nj_ = 0, nw_ = 0;
  std::vector<Level> levels_;
  mutable std::vector<double> xi_;  // the normals of one source's step
};

}  // namespace skyreach::sim

#if !defined(SKYREACH_SIM_COMPILED)
#include "linear_block_impl.hpp"
#endif
