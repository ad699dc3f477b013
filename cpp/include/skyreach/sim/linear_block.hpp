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
#include <Eigen/Eigenvalues>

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
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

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
  void discretise(double h, int levels, bool noise) {
    levels_.assign(static_cast<std::size_t>(levels) + 1, Level{});
    const Eigen::Index na = ny_ + nj_ + nw_;
    Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(na, na);
    aug.block(0, 0, ny_, ny_) = A_;
    aug.block(0, ny_, ny_, nj_) = E_;
    aug.block(0, ny_ + nj_, ny_, nw_) = G_;
    for (Eigen::Index i = 0; i < nj_ / 4; ++i)
      for (int c = 0; c < 3; ++c) aug(ny_ + 4 * i + c, ny_ + 4 * i + c + 1) = 1.0;
    for (int l = 0; l <= levels; ++l) {
      const double hl = std::ldexp(h, -l);
      Level& L = levels_[static_cast<std::size_t>(l)];
      L.h = hl;
      L.M = expm(aug * hl).topRows(ny_);
      if (!noise) continue;
      L.noise.clear();
      for (Eigen::Index s = 0; s < Bn_.cols(); ++s) {
        NoiseRoot root;
        if (densities_(s) > 0.0) {
          // The states the source reaches (closed under A: the filters it drives and what they
          // drive), on which alone its covariance lives; Van Loan on that sub-block only, so that
          // fast states it never reaches (a stiff plant) cannot overflow its exponential.
          std::vector<bool> reached(static_cast<std::size_t>(ny_), false);
          std::vector<int> stack;
          for (Eigen::Index r = 0; r < ny_; ++r)
            if (Bn_(r, s) != 0.0) {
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
          for (Eigen::Index r = 0; r < ny_; ++r)
            if (reached[static_cast<std::size_t>(r)]) root.rows.push_back(static_cast<int>(r));
          const Eigen::Index k = static_cast<Eigen::Index>(root.rows.size());
          Eigen::MatrixXd Ar(k, k), Br(k, 1);
          for (Eigen::Index a = 0; a < k; ++a) {
            Br(a, 0) = Bn_(root.rows[static_cast<std::size_t>(a)], s);
            for (Eigen::Index b = 0; b < k; ++b)
              Ar(a, b) = A_(root.rows[static_cast<std::size_t>(a)], root.rows[static_cast<std::size_t>(b)]);
          }
          const Eigen::MatrixXd S = Eigen::MatrixXd::Constant(1, 1, 0.5 * densities_(s) * densities_(s));
          const Eigen::MatrixXd Qr = white_noise_covariance(Ar, Br, S, hl);
          if (k > 0 && Qr.allFinite()) {
            // A square root robust to rank deficiency (a source driving a chain of filters).
            Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Qr);
            root.root = es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
          } else {
            root.rows.clear();
          }
        }
        if (root.rows.size() > xi_.size()) xi_.resize(root.rows.size());
        L.noise.push_back(std::move(root));
      }
    }
  }
  int levels() const { return static_cast<int>(levels_.size()) - 1; }
  double step_length(int level) const { return levels_[static_cast<std::size_t>(level)].h; }

  // out = M_l xi for xi = [y; j; w] contiguous (no noise); out (ny) may not alias xi.
  void step(int level, const double* xi, double* out) const {
    const RowMatrix& M = levels_[static_cast<std::size_t>(level)].M;
    const Eigen::Index cols = M.cols();
    // The rig's common block sizes at compile time (SDOF plant with anti-aliasing, SDOF target):
    // Eigen then unrolls and vectorises the product.
    if (ny_ == 8 && cols == 14) return product<8, 14>(M.data(), xi, out);
    if (ny_ == 2 && cols == 6) return product<2, 6>(M.data(), xi, out);
    if (ny_ == 24 && cols == 42) return product<24, 42>(M.data(), xi, out);
    Eigen::Map<Eigen::VectorXd>(out, ny_).noalias() =
        Eigen::Map<const RowMatrix>(M.data(), ny_, cols) * Eigen::Map<const Eigen::VectorXd>(xi, cols);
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
    RowMatrix M;
    std::vector<NoiseRoot> noise;
  };
  template <int R, int C>
  static void product(const double* M, const double* xi, double* out) {
    // Coefficient-wise (lazy) evaluation: Eigen's GEMV kernel costs more than the product itself here.
    Eigen::Map<Eigen::Matrix<double, R, 1>>(out).noalias() =
        Eigen::Map<const Eigen::Matrix<double, R, C, Eigen::RowMajor>>(M).lazyProduct(
            Eigen::Map<const Eigen::Matrix<double, C, 1>>(xi));
  }

  Eigen::MatrixXd A_, E_, G_, Bn_;
  Eigen::VectorXd densities_;
  Eigen::Index ny_ = 0, nj_ = 0, nw_ = 0;
  std::vector<Level> levels_;
  mutable std::vector<double> xi_;  // the normals of one source's step
};

}  // namespace skyreach::sim
