// linear_block.hpp's definitions (see linkage.hpp): the exponentials and noise covariances.
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Eigenvalues>

#include "linear_block.hpp"
#include "matrix_exponential.hpp"

namespace skyreach::sim {

// The exact steps of h / 2^l for l = 0..levels (with the noise roots if `noise`).
SKYREACH_SIM_LINKAGE void LinearBlock::discretise(double h, int levels, bool noise) {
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
    L.M = expm(aug * hl).topRows(ny_);  // column-major: step() sums its columns
    if (!noise) continue;
    L.noise.clear();
    for (Eigen::Index s = 0; s < Bn_.cols(); ++s) {
      NoiseRoot root;
      if (densities_(s) > 0.0) {
        // The states the source reaches (closed under A: the filters it drives and what they
        // drive), on which alone its covariance lives; Van Loan on that sub-block only, so that
        // fast states it never reaches (a stiff plant) cannot overflow its exponential.
        std::vector<bool> reached(static_cast<std::size_t>(ny_), false);
        mark_reached(s, reached);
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

}  // namespace skyreach::sim
