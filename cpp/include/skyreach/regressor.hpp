// The regressor of eq. (5): Y a = K d + C d' - M (sI + C-bar)^-1 K-bar s d + F sgn(d'), d = x - x0.
//
// The unknown matrices enter linearly; each is parameterised as diagonal, symmetric or full (F is
// diagonal: one Coulomb level per coordinate). The parameter vector is the blocks in the order of
// eq. (18), a = [K, C, M, F], each block's entries in row-major order of its upper triangle
// (symmetric), diagonal, or whole matrix (full). SDOF gives exactly a = [k, c, m, f] and
// Y = [d, d', -kbar s/(s + cbar) d, sgn(d')] of eq. (19).
//
// Y is never formed on the real-time path: Y a and Y^T sigma are evaluated block by block in O(p).
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>

#include <Eigen/Core>

#include "status.hpp"
#include "types.hpp"

namespace skyreach {

enum class Structure : std::uint8_t { Diagonal = 0, Symmetric = 1, Full = 2 };

inline const char* to_string(Structure s) {
  switch (s) {
    case Structure::Diagonal: return "diagonal";
    case Structure::Symmetric: return "symmetric";
    case Structure::Full: return "full";
  }
  return "unknown";
}

// The one spelling of each structure, for configuration files and the bindings: true and `out`
// set for "diagonal", "symmetric" or "full"; false (out unchanged) for anything else.
inline bool parse_structure(const char* text, Structure& out) {
  for (Structure s : {Structure::Diagonal, Structure::Symmetric, Structure::Full})
    if (std::strcmp(text, to_string(s)) == 0) {
      out = s;
      return true;
    }
  return false;
}

constexpr int block_size(int n, Structure s) {
  return s == Structure::Diagonal ? n : s == Structure::Symmetric ? n * (n + 1) / 2 : n * n;
}

// Which unknowns the regressor carries.
struct RegressorLayout {
  Structure stiffness = Structure::Diagonal;  // K
  Structure damping = Structure::Diagonal;    // C
  Structure mass = Structure::Diagonal;       // M
  bool friction = true;                       // F (diagonal), switchable as in the paper's Fig. 5/6

  constexpr int parameter_count(int n) const {
    return block_size(n, stiffness) + block_size(n, damping) + block_size(n, mass) + (friction ? n : 0);
  }
};

// Diagonal of an adaptation gain P with one gain per block of eq. (18), in the order K, C, M, F
// (e.g. the paper's 1e14, 1e10, 3e8, 1e3), for any layout: every entry of a block gets its gain.
template <typename Out>
void block_gains(Eigen::Index n, const RegressorLayout& layout, const double (&gains)[4],
                 Eigen::MatrixBase<Out> const& diagonal_) {
  auto& diagonal = const_cast<Eigen::MatrixBase<Out>&>(diagonal_);
  const int ni = static_cast<int>(n);
  const Eigen::Index sizes[4] = {block_size(ni, layout.stiffness), block_size(ni, layout.damping),
                                 block_size(ni, layout.mass), layout.friction ? n : 0};
  Eigen::Index j = 0;
  for (int b = 0; b < 4; ++b)
    for (Eigen::Index e = 0; e < sizes[b]; ++e) diagonal(j++) = gains[b];
}

// Number of parameters for n DOF: use it to size a fixed controller, e.g.
//   Controller<float, 6, 8, parameter_count(6, sym, sym, sym, true)>.
constexpr int parameter_count(int n, Structure k, Structure c, Structure m, bool friction) {
  return RegressorLayout{k, c, m, friction}.parameter_count(n);
}

// The four signals the regressor is built from, one entry per DOF.
template <typename Scalar, int N>
struct RegressorSignals {
  Vector<Scalar, N> displacement;       // d = x - x0 (gap sensor)                       -> K
  Vector<Scalar, N> relative_velocity;  // d', estimated by s/(1 + tau s) on d           -> C
  Vector<Scalar, N> mass_signal;        // -K-bar s/(s + C-bar) d = C-bar z - K-bar d   -> M
  Vector<Scalar, N> friction_signal;    // sgn(d')                                       -> F

  void resize(Eigen::Index n) {
    fit_size(displacement, n, 1);
    fit_size(relative_velocity, n, 1);
    fit_size(mass_signal, n, 1);
    fit_size(friction_signal, n, 1);
    displacement.setZero();
    relative_velocity.setZero();
    mass_signal.setZero();
    friction_signal.setZero();
  }

  // The signals of the last step (snapshots, snapshot.hpp): each step rewrites them before use,
  // but the controllers' accessors return them, so a restored controller shows the same ones.
  template <class V>
  void visit_state(V&& v) {
    v(displacement);
    v(relative_velocity);
    v(mass_signal);
    v(friction_signal);
  }
};

template <typename Scalar, int N, int P>
class Regressor {
 public:
  using Signals = RegressorSignals<Scalar, N>;
  using ParamVec = Vector<Scalar, P>;
  using DofVec = Vector<Scalar, N>;

  Regressor() = default;

  // Checks the layout against the fixed sizes (if any) and stores it.
  ConfigStatus configure(Eigen::Index n, const RegressorLayout& layout) {
    const int p = layout.parameter_count(static_cast<int>(n));
    if (P != Dynamic && p != P)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "structure",
                                 "the layout (K %s, C %s, M %s, friction %s) has %d parameters but the controller "
                                 "was instantiated for %d; use parameter_count() for the template argument",
                                 to_string(layout.stiffness), to_string(layout.damping), to_string(layout.mass),
                                 layout.friction ? "on" : "off", p, P);
    n_ = n;
    p_ = p;
    layout_ = layout;
    return ConfigStatus::success();
  }

  Eigen::Index dofs() const { return n_; }
  Eigen::Index parameters() const { return p_; }
  const RegressorLayout& layout() const { return layout_; }

  // out = Y a  (n entries).
  template <typename A, typename Out>
  void apply(const Signals& s, const Eigen::MatrixBase<A>& a, Eigen::MatrixBase<Out> const& out_) const noexcept {
    auto& out = const_cast<Eigen::MatrixBase<Out>&>(out_);
    for (Eigen::Index i = 0; i < n_; ++i) out(i) = Scalar(0);  // a loop: setZero() is a memset call for Dynamic
    Eigen::Index k = 0;
    apply_block(layout_.stiffness, s.displacement, a, k, out);
    apply_block(layout_.damping, s.relative_velocity, a, k, out);
    apply_block(layout_.mass, s.mass_signal, a, k, out);
    if (layout_.friction) apply_block(Structure::Diagonal, s.friction_signal, a, k, out);
  }

  // out = Y^T sigma  (p entries): the gradient direction of eq. (12).
  template <typename S, typename Out>
  void transpose_apply(const Signals& s, const Eigen::MatrixBase<S>& sigma,
                       Eigen::MatrixBase<Out> const& out_) const noexcept {
    auto& out = const_cast<Eigen::MatrixBase<Out>&>(out_);
    Eigen::Index k = 0;
    transpose_block(layout_.stiffness, s.displacement, sigma, k, out);
    transpose_block(layout_.damping, s.relative_velocity, sigma, k, out);
    transpose_block(layout_.mass, s.mass_signal, sigma, k, out);
    if (layout_.friction) transpose_block(Structure::Diagonal, s.friction_signal, sigma, k, out);
  }

  // The dense n x p regressor, for analysis (persistent-excitation Gram matrix of eq. 14) and tests.
  template <typename Out>
  void dense(const Signals& s, Eigen::MatrixBase<Out> const& Y_) const noexcept {
    auto& Y = const_cast<Eigen::MatrixBase<Out>&>(Y_);
    Y.setZero();
    Eigen::Index k = 0;
    dense_block(layout_.stiffness, s.displacement, k, Y);
    dense_block(layout_.damping, s.relative_velocity, k, Y);
    dense_block(layout_.mass, s.mass_signal, k, Y);
    if (layout_.friction) dense_block(Structure::Diagonal, s.friction_signal, k, Y);
  }

  // Name of parameter j: "k", "c", "m", "f" for one DOF (eq. 18), else e.g. "K[0,1]", "F[2,2]".
  void parameter_name(Eigen::Index j, char* buf, std::size_t size) const {
    static const char lower[] = {'k', 'c', 'm', 'f'};
    static const char upper[] = {'K', 'C', 'M', 'F'};
    const Structure structures[] = {layout_.stiffness, layout_.damping, layout_.mass, Structure::Diagonal};
    Eigen::Index k = 0;
    for (int b = 0; b < 4; ++b) {
      if (b == 3 && !layout_.friction) break;
      const Structure st = structures[b];
      for (Eigen::Index i = 0; i < n_; ++i)
        for (Eigen::Index c = 0; c < n_; ++c) {
          if (!in_block(st, i, c)) continue;
          if (k++ == j) {
            if (n_ == 1)
              std::snprintf(buf, size, "%c", lower[b]);
            else
              std::snprintf(buf, size, "%c[%d,%d]", upper[b], static_cast<int>(i), static_cast<int>(c));
            return;
          }
        }
    }
    std::snprintf(buf, size, "?");
  }

  // Parameter vector of known matrices in this layout (e.g. a plant's true values). Entries outside
  // the structure (off-diagonal terms of a coupled plant under a diagonal layout) are not represented.
  template <typename MK, typename MC, typename MM, typename VF, typename Out>
  void pack(const Eigen::MatrixBase<MK>& K, const Eigen::MatrixBase<MC>& C, const Eigen::MatrixBase<MM>& M,
            const Eigen::MatrixBase<VF>& F, Eigen::MatrixBase<Out> const& out_) const {
    auto& out = const_cast<Eigen::MatrixBase<Out>&>(out_);
    Eigen::Index k = 0;
    pack_block(layout_.stiffness, K, k, out);
    pack_block(layout_.damping, C, k, out);
    pack_block(layout_.mass, M, k, out);
    if (layout_.friction)
      for (Eigen::Index i = 0; i < n_; ++i) out(k++) = static_cast<Scalar>(F(i));
  }

 private:
  static bool in_block(Structure st, Eigen::Index i, Eigen::Index c) {
    return st == Structure::Full || (st == Structure::Symmetric && c >= i) || (st == Structure::Diagonal && c == i);
  }

  template <typename Q, typename A, typename Out>
  void apply_block(Structure st, const Q& q, const A& a, Eigen::Index& k, Out& out) const noexcept {
    switch (st) {
      case Structure::Diagonal:
        for (Eigen::Index i = 0; i < n_; ++i) out(i) += a(k++) * q(i);
        break;
      case Structure::Symmetric:
        for (Eigen::Index i = 0; i < n_; ++i) {
          out(i) += a(k++) * q(i);
          for (Eigen::Index c = i + 1; c < n_; ++c, ++k) {
            out(i) += a(k) * q(c);
            out(c) += a(k) * q(i);
          }
        }
        break;
      case Structure::Full:
        for (Eigen::Index i = 0; i < n_; ++i)
          for (Eigen::Index c = 0; c < n_; ++c) out(i) += a(k++) * q(c);
        break;
    }
  }

  template <typename Q, typename S, typename Out>
  void transpose_block(Structure st, const Q& q, const S& sigma, Eigen::Index& k, Out& out) const noexcept {
    switch (st) {
      case Structure::Diagonal:
        for (Eigen::Index i = 0; i < n_; ++i) out(k++) = sigma(i) * q(i);
        break;
      case Structure::Symmetric:
        for (Eigen::Index i = 0; i < n_; ++i) {
          out(k++) = sigma(i) * q(i);
          for (Eigen::Index c = i + 1; c < n_; ++c) out(k++) = sigma(i) * q(c) + sigma(c) * q(i);
        }
        break;
      case Structure::Full:
        for (Eigen::Index i = 0; i < n_; ++i)
          for (Eigen::Index c = 0; c < n_; ++c) out(k++) = sigma(i) * q(c);
        break;
    }
  }

  template <typename Q, typename Out>
  void dense_block(Structure st, const Q& q, Eigen::Index& k, Out& Y) const noexcept {
    for (Eigen::Index i = 0; i < n_; ++i)
      for (Eigen::Index c = 0; c < n_; ++c) {
        if (!in_block(st, i, c)) continue;
        Y(i, k) += q(c);
        if (st == Structure::Symmetric && c != i) Y(c, k) += q(i);
        ++k;
      }
  }

  template <typename Mat, typename Out>
  void pack_block(Structure st, const Mat& A, Eigen::Index& k, Out& out) const {
    for (Eigen::Index i = 0; i < n_; ++i)
      for (Eigen::Index c = 0; c < n_; ++c)
        if (in_block(st, i, c)) out(k++) = static_cast<Scalar>(A(i, c));
  }

  Eigen::Index n_ = 0;
  Eigen::Index p_ = 0;
  RegressorLayout layout_{};
};

}  // namespace skyreach
