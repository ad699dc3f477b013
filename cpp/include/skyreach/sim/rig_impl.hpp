// Rig's member functions (rig.hpp): compiled into every translation unit that includes rig.hpp in
// header-only use, or once into the skyreach_sim library (SKYREACH_SIM_COMPILED).
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "hermite.hpp"
#include "rig.hpp"
#include "rk4.hpp"

namespace skyreach::sim {

namespace detail {

inline double dot(const double* a, const double* b, Eigen::Index n) {
  double s = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) s += a[i] * b[i];
  return s;
}

}  // namespace detail

// The continuous model of the plant and its sensors as rows over xi = [y; jet; w], w = [u; f]:
//   y = [x (n), x' (n), (eta, eta') per flexible mode | geophone cores (p, p') per DOF |
//        anti-aliasing of the gap (p, p') per DOF | anti-aliasing of the geophone (p, p') per DOF]
// A stuck coordinate S moves with the base (x_S'' = x0_S''); the others then follow eq. (1) with the
// holding forces eliminated, and the holding forces are read out as `holding`.
SKYREACH_SIM_LINKAGE void Rig::build_main(unsigned stuck_mask, LinearBlock& block, Eigen::MatrixXd& holding) const {
  const Eigen::Index n = n_, r = r_;
  const Eigen::Index ny = static_cast<Eigen::Index>(y_.size()), nj = 4 * n, nw = r + n;
  const Eigen::Index nx = ny + nj + nw;
  const PlantConfig& p = plant_cfg_;
  auto col_x = [&](Eigen::Index i) { return i; };
  auto col_v = [&](Eigen::Index i) { return n + i; };
  auto col_x0 = [&](Eigen::Index i) { return ny + 4 * i; };
  auto col_v0 = [&](Eigen::Index i) { return ny + 4 * i + 1; };
  auto col_a0 = [&](Eigen::Index i) { return ny + 4 * i + 2; };
  auto col_u = [&](Eigen::Index j) { return ny + nj + j; };
  auto col_f = [&](Eigen::Index i) { return ny + nj + r + i; };

  // Eq. (1) without friction: rhs = B u - C (x' - x0') - K (x - x0), K scaled by a drift (1 without).
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, nx), fr = Eigen::MatrixXd::Zero(n, nx),
                  a0 = Eigen::MatrixXd::Zero(n, nx);
  for (Eigen::Index i = 0; i < n && !p.state_space(); ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      rhs(i, col_x(j)) -= p.K(i, j) * stiffness_scale_;
      rhs(i, col_x0(j)) += p.K(i, j) * stiffness_scale_;
      rhs(i, col_v(j)) -= p.C(i, j);
      rhs(i, col_v0(j)) += p.C(i, j);
    }
    for (Eigen::Index j = 0; j < r; ++j) rhs(i, col_u(j)) = p.B(i, j);
    fr(i, col_f(i)) = 1.0;
    a0(i, col_a0(i)) = 1.0;
  }
  std::vector<Eigen::Index> S, R;
  for (Eigen::Index i = 0; i < n; ++i) ((stuck_mask >> i) & 1u ? S : R).push_back(i);
  const Eigen::Index ns = static_cast<Eigen::Index>(S.size()), nr = static_cast<Eigen::Index>(R.size());
  auto rows = [&](const Eigen::MatrixXd& m, const std::vector<Eigen::Index>& idx) {
    Eigen::MatrixXd out(static_cast<Eigen::Index>(idx.size()), m.cols());
    for (std::size_t a = 0; a < idx.size(); ++a) out.row(static_cast<Eigen::Index>(a)) = m.row(idx[a]);
    return out;
  };
  auto sub = [&](const std::vector<Eigen::Index>& a, const std::vector<Eigen::Index>& b) {
    Eigen::MatrixXd out(static_cast<Eigen::Index>(a.size()), static_cast<Eigen::Index>(b.size()));
    for (std::size_t i = 0; i < a.size(); ++i)
      for (std::size_t j = 0; j < b.size(); ++j)
        out(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = p.M(a[i], b[j]);
    return out;
  };
  Eigen::MatrixXd acc = Eigen::MatrixXd::Zero(n, nx);
  holding = Eigen::MatrixXd::Zero(n, nx);
  if (!p.state_space()) {
    // M_RR x_R'' = rhs_R - f_R - M_RS x0_S''
    const Eigen::MatrixXd aS = rows(a0, S);
    Eigen::MatrixXd accR;
    if (nr > 0) {
      Eigen::MatrixXd b = rows(rhs, R) - rows(fr, R);
      if (ns > 0) b -= sub(R, S) * aS;
      accR = sub(R, R).llt().solve(b);
      for (Eigen::Index a = 0; a < nr; ++a) acc.row(R[static_cast<std::size_t>(a)]) = accR.row(a);
    }
    if (ns > 0) {
      // holding force f_S = rhs_S - M_SR x_R'' - M_SS x0_S''
      Eigen::MatrixXd hS = rows(rhs, S) - sub(S, S) * aS;
      if (nr > 0) hS -= sub(S, R) * accR;
      for (Eigen::Index a = 0; a < ns; ++a) {
        acc.row(S[static_cast<std::size_t>(a)]) = aS.row(a);
        holding.row(S[static_cast<std::size_t>(a)]) = hS.row(a);
      }
    }
  }

  Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(ny, nx);
  if (p.state_space()) {
    const Eigen::Index nq = p.ss_A.rows();
    Z.block(0, 0, nq, nq) = p.ss_A;
    for (Eigen::Index j = 0; j < r; ++j) Z.col(col_u(j)).head(nq) = p.ss_B.col(j);
    for (Eigen::Index i = 0; i < n; ++i) {
      Z.col(col_x0(i)).head(nq) = p.ss_B.col(r + i);
      Z.col(col_v0(i)).head(nq) = p.ss_B.col(r + n + i);
    }
  } else {
    for (Eigen::Index i = 0; i < n; ++i) {
      Z(col_x(i), col_v(i)) = 1.0;
      Z.row(col_v(i)) = acc.row(i);
    }
    for (Eigen::Index m = 0; m < p.flexible_modes(); ++m) {
      const Eigen::Index e = 2 * n + 2 * m, de = e + 1;
      const double w = 2.0 * pi * p.mode_frequency_hz(m), z = p.mode_damping(m);
      const Eigen::Index dof = p.mode_dof[static_cast<std::size_t>(m)];
      Z(e, de) = 1.0;
      Z(de, e) = -w * w;
      Z(de, de) = -2.0 * z * w;
      for (Eigen::Index j = 0; j < r; ++j) Z(de, col_u(j)) = p.B(dof, j) / p.mode_mass(m);
    }
  }
  // Sensors, per DOF: the geophone core driven by x', the gap x - x0, the geophone's reading.
  const double wg = geo_model_.core.omega, zg = geo_model_.core.zeta;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index gp = static_cast<Eigen::Index>(geo0_) + 2 * i, gq = gp + 1;
    const Eigen::RowVectorXd seen_v = velocity_rows_.row(i);
    Z(gp, gq) = 1.0;
    Z.row(gq) = wg * wg * seen_v;
    Z(gq, gp) -= wg * wg;
    Z(gq, gq) -= 2.0 * zg * wg;
    if (aa_) {
      const double wa = aa_omega_, za = aa_zeta_;
      const Eigen::RowVectorXd gap = gap_rows_.row(i);
      Eigen::RowVectorXd reading = seen_v;
      reading(gp) -= 1.0;
      reading(gq) -= 2.0 * zg / wg;
      const Eigen::Index ap = static_cast<Eigen::Index>(aag0_) + 2 * i, aq = ap + 1;
      const Eigen::Index vp = static_cast<Eigen::Index>(aav0_) + 2 * i, vq = vp + 1;
      Z(ap, aq) = 1.0;
      Z.row(aq) = wa * wa * gap;
      Z(aq, ap) -= wa * wa;
      Z(aq, aq) -= 2.0 * za * wa;
      Z(vp, vq) = 1.0;
      Z.row(vq) = wa * wa * reading;
      Z(vq, vp) -= wa * wa;
      Z(vq, vq) -= 2.0 * za * wa;
    }
  }
  // Noise: gap source i and geophone source i, added before the anti-aliasing filters.
  Eigen::MatrixXd Bn = Eigen::MatrixXd::Zero(ny, aa_ ? 2 * n : 0);
  Eigen::VectorXd dens(aa_ ? 2 * n : 0);
  if (aa_) {
    for (Eigen::Index i = 0; i < n; ++i) {
      Bn(static_cast<Eigen::Index>(aag0_) + 2 * i + 1, i) = aa_omega_ * aa_omega_;
      Bn(static_cast<Eigen::Index>(aav0_) + 2 * i + 1, n + i) = aa_omega_ * aa_omega_;
      dens(i) = gap_density_;
      dens(n + i) = geo_density_;
    }
  }
  block.set_model(Z.leftCols(ny), Z.middleCols(ny, nj), Z.rightCols(nw), Bn, dens);
}

SKYREACH_SIM_LINKAGE void Rig::build_mode(unsigned stuck_mask, Mode& m) const {
  Eigen::MatrixXd holding;
  build_main(stuck_mask, m.block, holding);
  m.holding = holding;
  // The ladder is needed only where friction events are located; the noise has its own block.
  const bool ladder = integrator_ == Integrator::Exact && law_.model == FrictionModel::Coulomb && any_friction_;
  m.block.discretise(T_, ladder ? ladder_levels : 0, false);
}

SKYREACH_SIM_LINKAGE const Rig::Mode& Rig::mode(unsigned stuck_mask) {
  std::unique_ptr<Mode>& m = modes_by_mask_[stuck_mask];
  if (!m) {
    m = std::make_unique<Mode>();
    build_mode(stuck_mask, *m);
  }
  return *m;
}

// plant.stiffness_drift on the exact integrator: K for the interval holding sample k (its mean
// there), and the plant's blocks re-discretised if that is a new interval. Beyond the run K stops
// drifting (at (1 + d) K, or the last interval's mean when the run is not a whole number of them).
SKYREACH_SIM_LINKAGE void Rig::drift_to(std::uint64_t k) {
  drift_t_ = static_cast<double>(k) * T_;
  if (drift_interval_ == 0) return;  // rk4: the drift is added per stage (rk4_main)
  const std::uint64_t j = std::min(k, drift_samples_) / drift_interval_;
  if (j == drift_index_) return;
  drift_index_ = j;
  const std::uint64_t first = j * drift_interval_, last = std::min(first + drift_interval_, drift_samples_);
  const double mid = first < drift_samples_ ? 0.5 * static_cast<double>(first + last) : static_cast<double>(last);
  stiffness_scale_ = 1.0 + drift_ * mid / static_cast<double>(drift_samples_);
  for (unsigned mask = 0; mask < modes_by_mask_.size(); ++mask)
    if (modes_by_mask_[mask]) build_mode(mask, *modes_by_mask_[mask]);
  ++stiffness_updates_;
}

SKYREACH_SIM_LINKAGE ConfigStatus Rig::configure(const RigConfig& c) {
  ConfigStatus s = c.plant.validate();
  if (!s) return s;
  s = c.sensors.validate();
  if (!s) return s;
  if (!(c.sample_rate_hz > 0.0) || !std::isfinite(c.sample_rate_hz))
    return ConfigStatus::error(ConfigCode::InvalidRange, "controller.sample_rate_hz", "must be a rate > 0 (Hz), got %g",
                               c.sample_rate_hz);
  if (c.substeps < 1)
    return ConfigStatus::error(ConfigCode::InvalidRange, "substeps", "must be >= 1, got %d", c.substeps);
  if (c.integrator != Integrator::Exact && c.integrator != Integrator::Rk4)
    return ConfigStatus::error(ConfigCode::InvalidOption, "integrator", "must be 'exact' or 'rk4'");
  n_ = c.plant.dofs();
  r_ = c.plant.actuators();
  if (n_ > 16)
    return ConfigStatus::error(ConfigCode::InvalidRange, "plant.M", "the simulator handles up to 16 DOF, got %d",
                               static_cast<int>(n_));
  plant_cfg_ = c.plant;
  law_ = c.plant.friction_law();
  integrator_ = c.integrator;
  substeps_ = c.substeps;
  T_ = 1.0 / c.sample_rate_hz;
  friction_.assign(static_cast<std::size_t>(n_), 0.0);  // a state-space plant has none
  if (c.plant.friction.size() == n_) friction_.assign(c.plant.friction.data(), c.plant.friction.data() + n_);
  any_friction_ = std::any_of(friction_.begin(), friction_.end(), [](double f) { return f > 0.0; });
  const SensorConfig& sc = c.sensors;
  aa_ = sc.anti_aliasing;
  aa_omega_ = 2.0 * pi * sc.anti_aliasing_hz;
  aa_zeta_ = sc.anti_aliasing_damping;
  geo_model_ = sc.geophone();
  adc_ = sc.adc();
  dac_ = sc.dac();
  gap_gain_ = sc.gap_gain;
  geo_gain_ = sc.geophone_gain;
  base_gain_ = sc.base_sensor_gain;
  gap_density_ = sc.gap_noise_density;
  geo_density_ = sc.geophone_noise_density;
  gap_direct_sd_ = aa_ ? 0.0 : sc.gap_noise_density * std::sqrt(0.5 * c.sample_rate_hz);
  geo_direct_sd_ = aa_ ? 0.0 : sc.geophone_noise_density * std::sqrt(0.5 * c.sample_rate_hz);

  const std::size_t n = static_cast<std::size_t>(n_);
  const std::size_t plant_states = c.plant.state_space()
                                       ? static_cast<std::size_t>(c.plant.ss_A.rows())
                                       : 2 * n + 2 * static_cast<std::size_t>(c.plant.flexible_modes());
  geo0_ = plant_states;
  aag0_ = geo0_ + 2 * n;
  aav0_ = aag0_ + 2 * n;
  y_.assign(aa_ ? aav0_ + 2 * n : aag0_, 0.0);
  main_rng_.clear();
  gap_direct_rngs_.clear();
  geo_direct_rngs_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    gap_direct_rngs_.emplace_back(stream_seed(c.seed, streams::gap_noise + i));
    geo_direct_rngs_.emplace_back(stream_seed(c.seed, streams::geophone_noise + i));
  }
  // The main block's noise sources in its order: gap 0..n-1, geophone 0..n-1 (the same streams).
  if (aa_) {
    for (std::size_t i = 0; i < n; ++i) main_rng_.emplace_back(stream_seed(c.seed, streams::gap_noise + i));
    for (std::size_t i = 0; i < n; ++i) main_rng_.emplace_back(stream_seed(c.seed, streams::geophone_noise + i));
  }
  // What the sensors see, as rows over xi = [y; jet; w]: the gap x - x0 (+ flexible modes) and the
  // geophone's absolute velocity x' (+ the modes' rates), or a state-space plant's outputs.
  {
    const Eigen::Index ny = static_cast<Eigen::Index>(y_.size()), nx = ny + 4 * n_ + r_ + n_;
    gap_rows_ = Eigen::MatrixXd::Zero(n_, nx);
    velocity_rows_ = Eigen::MatrixXd::Zero(n_, nx);
    const PlantConfig& p = c.plant;
    if (p.state_space()) {
      const Eigen::Index nq = p.ss_A.rows();
      gap_rows_.leftCols(nq) = p.ss_C.topRows(n_);
      velocity_rows_.leftCols(nq) = p.ss_C.bottomRows(n_);
      if (p.ss_D.size()) {
        for (Eigen::Index j = 0; j < r_; ++j) {
          gap_rows_.col(ny + 4 * n_ + j) = p.ss_D.col(j).head(n_);
          velocity_rows_.col(ny + 4 * n_ + j) = p.ss_D.col(j).tail(n_);
        }
        for (Eigen::Index i = 0; i < n_; ++i) {
          gap_rows_.col(ny + 4 * i) = p.ss_D.col(r_ + i).head(n_);
          velocity_rows_.col(ny + 4 * i) = p.ss_D.col(r_ + i).tail(n_);
          gap_rows_.col(ny + 4 * i + 1) = p.ss_D.col(r_ + n_ + i).head(n_);
          velocity_rows_.col(ny + 4 * i + 1) = p.ss_D.col(r_ + n_ + i).tail(n_);
        }
      }
    } else {
      for (Eigen::Index i = 0; i < n_; ++i) {
        gap_rows_(i, i) = 1.0;
        gap_rows_(i, ny + 4 * i) = -1.0;
        velocity_rows_(i, n_ + i) = 1.0;
      }
      for (Eigen::Index m = 0; m < p.flexible_modes(); ++m) {
        const Eigen::Index dof = p.mode_dof[static_cast<std::size_t>(m)];
        gap_rows_(dof, 2 * n_ + 2 * m) += 1.0;
        velocity_rows_(dof, 2 * n_ + 2 * m + 1) += 1.0;
      }
    }
  }
  state_space_ = c.plant.state_space();
  rigid_outputs_ = !state_space_ && c.plant.flexible_modes() == 0;
  // plant.stiffness_drift (validated by the plant: in (-1, 100], none on a state-space plant).
  drift_ = c.plant.stiffness_drift;
  drift_duration_ = c.duration;
  stiffness_scale_ = 1.0;
  drift_t_ = 0.0;
  drift_interval_ = drift_samples_ = drift_index_ = stiffness_updates_ = 0;
  drift_minv_k_.resize(0, 0);
  if (drift_ != 0.0) {
    const double samples = c.duration * c.sample_rate_hz;
    if (!std::isfinite(c.duration) || !(samples >= 1.0) || samples > 1e15)
      return ConfigStatus::error(ConfigCode::InvalidRange, "duration",
                                 "plant.stiffness_drift = %g drifts K over the run, which needs the run's length "
                                 "(RigConfig::duration, s; at least one sample), got %g s",
                                 drift_, c.duration);
    drift_samples_ = static_cast<std::uint64_t>(std::llround(samples));
    if (integrator_ == Integrator::Exact) {
      const double interval = std::floor(static_cast<double>(drift_samples_) * stiffness_drift_step / std::abs(drift_));
      drift_interval_ = static_cast<std::uint64_t>(std::clamp(interval, 1.0, static_cast<double>(drift_samples_)));
      const double mid = 0.5 * static_cast<double>(std::min(drift_interval_, drift_samples_));
      stiffness_scale_ = 1.0 + drift_ * mid / static_cast<double>(drift_samples_);
    } else {
      drift_minv_k_ = c.plant.M.llt().solve(c.plant.K);
    }
  }
  modes_by_mask_.clear();
  modes_by_mask_.resize(std::size_t{1} << n);
  mode(0);
  // Every stuck mask of a small plant now (a few exponentials each), so that no sample pays for
  // building one; a larger plant builds those it reaches, when it reaches them.
  if (integrator_ == Integrator::Exact && law_.model == FrictionModel::Coulomb && any_friction_ && n <= 3)
    for (unsigned mask = 1; mask < (1u << n); ++mask) mode(mask);

  // The sensor noise's part of the main block's state, superposed on it (advance()): on the states
  // the noise reaches only (the anti-aliasing filters), a block of its own, stepped once a sample.
  {
    const LinearBlock& main = mode(0).block;
    noise_rows_ = main.noise_reach();
    const Eigen::Index k = static_cast<Eigen::Index>(noise_rows_.size()), ns = main.noise_sources();
    Eigen::MatrixXd A(k, k), Bn(k, ns);
    for (Eigen::Index a = 0; a < k; ++a) {
      const Eigen::Index ra = noise_rows_[static_cast<std::size_t>(a)];
      Bn.row(a) = main.noise_input().row(ra);
      for (Eigen::Index b = 0; b < k; ++b) A(a, b) = main.A()(ra, noise_rows_[static_cast<std::size_t>(b)]);
    }
    noise_.set_model(A, Eigen::MatrixXd::Zero(k, 0), Eigen::MatrixXd::Zero(k, 0), Bn, main.noise_densities());
    if (k > 0) noise_.discretise(T_, 0, true);
    noise_y_.assign(static_cast<std::size_t>(k), 0.0);
    noise_work_.assign(static_cast<std::size_t>(k), 0.0);
    auto slot = [&](std::size_t row) {
      for (std::size_t a = 0; a < noise_rows_.size(); ++a)
        if (static_cast<std::size_t>(noise_rows_[a]) == row) return static_cast<int>(a);
      return -1;
    };
    gap_noise_slot_.assign(n, -1);
    geo_noise_slot_.assign(n, -1);
    if (aa_)
      for (std::size_t i = 0; i < n; ++i) {
        gap_noise_slot_[i] = slot(aag0_ + 2 * i);
        geo_noise_slot_[i] = slot(aav0_ + 2 * i);
      }
  }

  // The ideal skyhook target, per DOF [xs, xs'] driven by x0.
  has_target_ = c.target_frequency_hz.size() == n_ && c.target_damping.size() == n_;
  yt_.assign(has_target_ ? 2 * n : 0, 0.0);
  if (has_target_) {
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * n_, 2 * n_), E = Eigen::MatrixXd::Zero(2 * n_, 4 * n_);
    for (Eigen::Index i = 0; i < n_; ++i) {
      const double w = 2.0 * pi * c.target_frequency_hz(i), z = c.target_damping(i);
      A(2 * i, 2 * i + 1) = 1.0;
      A(2 * i + 1, 2 * i) = -w * w;
      A(2 * i + 1, 2 * i + 1) = -2.0 * z * w;
      E(2 * i + 1, 4 * i) = w * w;
    }
    target_.set_model(A, E, Eigen::MatrixXd::Zero(2 * n_, 0), Eigen::MatrixXd::Zero(2 * n_, 0),
                      Eigen::VectorXd::Zero(0));
    target_.discretise(T_, 0, false);
  }

  // The base-velocity sensor, per DOF: [low-pass p, p' (band_limited)] [anti-aliasing p, p'].
  base_sensor_ = c.base_sensor;
  base_kind_ = sc.base_sensor;
  const bool limited = base_kind_ == BaseSensorKind::BandLimited;
  const Eigen::Index per = (limited ? 2 : 0) + (aa_ ? 2 : 0);
  yb_.assign(base_sensor_ ? static_cast<std::size_t>(per * n_) : 0, 0.0);
  base_rng_.clear();
  if (base_sensor_ && per > 0) {
    const Eigen::Index nb = per * n_;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(nb, nb), E = Eigen::MatrixXd::Zero(nb, 4 * n_);
    Eigen::MatrixXd Bn = Eigen::MatrixXd::Zero(nb, limited ? n_ : 0);
    Eigen::VectorXd dens = Eigen::VectorXd::Constant(limited ? n_ : 0, sc.base_sensor_noise_density);
    const double wb = 2.0 * pi * sc.base_sensor_bandwidth_hz, zb = sc.base_sensor_damping;
    for (Eigen::Index i = 0; i < n_; ++i) {
      const Eigen::Index o = per * i;
      Eigen::Index a = o;
      if (limited) {
        A(o, o + 1) = 1.0;
        A(o + 1, o) = -wb * wb;
        A(o + 1, o + 1) = -2.0 * zb * wb;
        E(o + 1, 4 * i + 1) = wb * wb;
        Bn(o + 1, i) = wb * wb;
        a = o + 2;
      }
      if (aa_) {
        A(a, a + 1) = 1.0;
        A(a + 1, a) -= aa_omega_ * aa_omega_;
        A(a + 1, a + 1) = -2.0 * aa_zeta_ * aa_omega_;
        if (limited)
          A(a + 1, o) += aa_omega_ * aa_omega_;
        else
          E(a + 1, 4 * i + 1) = aa_omega_ * aa_omega_;
      }
      if (limited)
        base_rng_.emplace_back(stream_seed(c.seed, streams::base_sensor_noise + static_cast<std::uint64_t>(i)));
    }
    base_.set_model(A, E, Eigen::MatrixXd::Zero(nb, 0), Bn, dens);
    base_.discretise(T_, 0, true);
  } else {
    base_.set_model(Eigen::MatrixXd::Zero(0, 0), Eigen::MatrixXd::Zero(0, 4 * n_), Eigen::MatrixXd::Zero(0, 0),
                    Eigen::MatrixXd::Zero(0, 0), Eigen::VectorXd::Zero(0));
  }

  z_.assign(law_.has_state() ? n : 0, 0.0);
  sign_.assign(n, 1);
  stuck_gap_.assign(n, 0.0);
  stuck_mask_ = 0;
  settled_ = false;
  ring_ = static_cast<std::size_t>(sc.delay_samples) + 1;
  delay_line_.assign(ring_ * static_cast<std::size_t>(r_), 0.0);
  slot_ = 0;
  gap_.setZero(n_);
  geophone_.setZero(n_);
  base_reading_.setZero(n_);
  applied_.setZero(r_);
  true_gap_.assign(n, 0.0);
  true_x_.assign(n, 0.0);
  true_v_.assign(n, 0.0);
  seen_v_.assign(n, 0.0);
  jet_.assign(4 * n, 0.0);
  jet_b_.assign(4 * n, 0.0);
  work_a_.assign(y_.size(), 0.0);
  work_b_.assign(std::max(y_.size(), std::max(yt_.size(), yb_.size())), 0.0);
  w_.assign(static_cast<std::size_t>(r_) + n, 0.0);
  for (auto& v : rk_) v.assign(y_.size() + 5 * n + 8, 0.0);
  events_ = substepped_ = overflows_ = 0;
  s = faults_.configure(c.faults, n_, r_, c.sample_rate_hz);
  if (!s) return s;
  sample_ = 0;
  return ConfigStatus::success();
}

SKYREACH_SIM_LINKAGE void Rig::start(const double* x0, const double* v0) {
  std::fill(y_.begin(), y_.end(), 0.0);
  const std::size_t n = static_cast<std::size_t>(n_);
  std::fill(applied_.data(), applied_.data() + r_, 0.0);
  if (!state_space_)
    for (std::size_t i = 0; i < n; ++i) {
      y_[i] = x0[i];
      y_[n + i] = v0[i];
    }
  // The sensors' filters at the steady state of what they see now (the geophone reads 0).
  observe(x0, v0);
  for (std::size_t i = 0; i < n; ++i) {
    y_[geo0_ + 2 * i] = seen_v_[i];
    if (aa_) y_[aag0_ + 2 * i] = true_gap_[i];
  }
  if (has_target_)
    for (std::size_t i = 0; i < n; ++i) {
      yt_[2 * i] = x0[i];
      yt_[2 * i + 1] = v0[i];
    }
  if (!yb_.empty()) {
    const std::size_t per = yb_.size() / n;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t a = 0; a < per; a += 2) {
        yb_[per * i + a] = v0[i];
        yb_[per * i + a + 1] = 0.0;
      }
  }
  std::fill(z_.begin(), z_.end(), 0.0);
  std::fill(noise_y_.begin(), noise_y_.end(), 0.0);
  std::fill(sign_.begin(), sign_.end(), 1);
  stuck_mask_ = 0;
  settled_ = false;
  std::fill(delay_line_.begin(), delay_line_.end(), 0.0);
  slot_ = 0;
  if (drift_ != 0.0) drift_to(0);  // K back to its first interval's
  sample_ = 0;
  faults_.restart();
}

// The true gap, the velocity the geophone sees and the platform's motion at the current state,
// for the base at x0, v0 (the command held over the last interval feeds a state-space plant's D).
SKYREACH_SIM_LINKAGE void Rig::observe(const double* x0, const double* v0) {
  const std::size_t n = static_cast<std::size_t>(n_), ny = y_.size(), rr = static_cast<std::size_t>(r_);
  const Eigen::Index nx = gap_rows_.cols();
  // A row over [y; jet; w] at the jet (x0, v0, 0, 0) and w = [applied; 0].
  auto seen = [&](const double* row) {
    double s = detail::dot(row, y_.data(), static_cast<Eigen::Index>(ny));
    for (std::size_t i = 0; i < n; ++i) s += row[ny + 4 * i] * x0[i] + row[ny + 4 * i + 1] * v0[i];
    for (std::size_t j = 0; j < rr; ++j) s += row[ny + 4 * n + j] * applied_(static_cast<Eigen::Index>(j));
    return s;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Index ii = static_cast<Eigen::Index>(i);
    // Rigid M, C, K: the rows are x_i - x0_i and x_i' (the same sums, without the zero terms).
    true_gap_[i] = rigid_outputs_ ? y_[i] - x0[i] : seen(gap_rows_.data() + ii * nx);
    seen_v_[i] = rigid_outputs_ ? y_[n + i] : seen(velocity_rows_.data() + ii * nx);
    true_x_[i] = state_space_ ? true_gap_[i] + x0[i] : y_[i];
    true_v_[i] = state_space_ ? seen_v_[i] : y_[n + i];
  }
}

SKYREACH_SIM_LINKAGE void Rig::sense(const double* x0, const double* v0) {
  const std::size_t n = static_cast<std::size_t>(n_);
  observe(x0, v0);
  faults_.at(sample_);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Index ii = static_cast<Eigen::Index>(i);
    const double gap_true = true_gap_[i], v = seen_v_[i];
    double gap_analog, geo_analog;
    if (aa_) {
      const int gs = gap_noise_slot_[i], vs = geo_noise_slot_[i];
      gap_analog = y_[aag0_ + 2 * i] + (gs >= 0 ? noise_y_[static_cast<std::size_t>(gs)] : 0.0);
      geo_analog = y_[aav0_ + 2 * i] + (vs >= 0 ? noise_y_[static_cast<std::size_t>(vs)] : 0.0);
    } else {
      gap_analog = gap_true + (gap_direct_sd_ > 0.0 ? gap_direct_sd_ * gap_direct_rngs_[i].normal() : 0.0);
      geo_analog = geo_model_.output(v, y_[geo0_ + 2 * i], y_[geo0_ + 2 * i + 1]) +
                   (geo_direct_sd_ > 0.0 ? geo_direct_sd_ * geo_direct_rngs_[i].normal() : 0.0);
    }
    // The ADC of each, with any injected fault at its input (faults.hpp).
    gap_(ii) = faults_.reading(FaultChannel::Gap, ii, gap_analog, adc_, gap_gain_);
    geophone_(ii) = faults_.reading(FaultChannel::Geophone, ii, geo_analog, adc_, geo_gain_);
    if (!base_sensor_) {
      base_reading_(ii) = 0.0;
    } else if (yb_.empty()) {
      base_reading_(ii) = v0[i];
    } else {
      const std::size_t per = yb_.size() / n;
      const double analog = yb_[per * i + (aa_ && per == 4 ? 2 : 0)];
      base_reading_(ii) = base_kind_ == BaseSensorKind::BandLimited ? adc_(base_gain_ * analog) / base_gain_ : analog;
    }
  }
}

SKYREACH_SIM_LINKAGE void Rig::actuate(const double* u) {
  const std::size_t rr = static_cast<std::size_t>(r_);
  const std::size_t due = (slot_ + 1) % ring_;  // written delay_samples steps ago (zeros before the start)
  for (std::size_t j = 0; j < rr; ++j) delay_line_[slot_ * rr + j] = u[j];
  for (std::size_t j = 0; j < rr; ++j)  // the DAC, with any injected actuator fault (faults.hpp)
    applied_(static_cast<Eigen::Index>(j)) =
        faults_.drive(static_cast<Eigen::Index>(j), delay_line_[due * rr + j], dac_);
  slot_ = due;
}

// w = [u; f] for the sliding coordinates at their kinetic level (Coulomb, exact integrator).
SKYREACH_SIM_LINKAGE void Rig::fill_inputs(double* w) const {
  const std::size_t rr = static_cast<std::size_t>(r_), n = static_cast<std::size_t>(n_);
  for (std::size_t j = 0; j < rr; ++j) w[j] = applied_(static_cast<Eigen::Index>(j));
  for (std::size_t i = 0; i < n; ++i) w[rr + i] = sign_[i] == 0 ? 0.0 : friction_[i] * sign_[i];
}

// True while the current mode is consistent at (y, jet): every sliding coordinate keeps its
// direction, every stuck one needs no more than its static level.
SKYREACH_SIM_LINKAGE bool Rig::holds(const Mode& m, const double* y, const double* jet) const {
  const std::size_t n = static_cast<std::size_t>(n_);
  const Eigen::Index ny = static_cast<Eigen::Index>(y_.size()), nj = 4 * n_;
  for (std::size_t i = 0; i < n; ++i) {
    if (friction_[i] <= 0.0) continue;
    if (sign_[i] != 0) {
      if (sign_[i] * (y[n + i] - jet[4 * i + 1]) < 0.0) return false;
    } else {
      const double* h = m.holding.data() + static_cast<Eigen::Index>(i) * m.holding.cols();
      const double f =
          detail::dot(h, y, ny) + detail::dot(h + ny, jet, nj) + detail::dot(h + ny + nj, w_.data(), r_ + n_);
      if (std::abs(f) > friction_[i]) return false;
    }
  }
  return true;
}

// Stick/slip decisions at an instant where the coordinates with sign 0 have zero relative
// velocity: the one whose holding force most exceeds its static level breaks away in the direction
// of that force, until every stuck coordinate holds (Karnopp).
SKYREACH_SIM_LINKAGE void Rig::settle(const double* jet) {
  const std::size_t n = static_cast<std::size_t>(n_);
  const Eigen::Index ny = static_cast<Eigen::Index>(y_.size()), nj = 4 * n_;
  for (std::size_t pass = 0; pass <= n; ++pass) {
    stuck_mask_ = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (sign_[i] == 0) stuck_mask_ |= 1u << i;
    fill_inputs(w_.data());
    if (stuck_mask_ == 0) return;
    const Mode& m = mode(stuck_mask_);
    double worst = 0.0;
    std::size_t which = n;
    double force = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (sign_[i] != 0) continue;
      const double* h = m.holding.data() + static_cast<Eigen::Index>(i) * m.holding.cols();
      const double f =
          detail::dot(h, y_.data(), ny) + detail::dot(h + ny, jet, nj) + detail::dot(h + ny + nj, w_.data(), r_ + n_);
      const double excess = std::abs(f) - friction_[i];
      if (excess > worst) {
        worst = excess;
        which = i;
        force = f;
      }
    }
    if (which == n) {
      for (std::size_t i = 0; i < n; ++i)
        if (sign_[i] == 0) stuck_gap_[i] = y_[i] - jet[4 * i];
      return;
    }
    sign_[which] = force > 0.0 ? 1 : -1;
  }
}

// One control interval under Coulomb friction: exact steps on the binary ladder, each first tried
// without its noise; a step after which the mode no longer holds is halved, down to T / 2^16, where
// the event is taken (the coordinate's relative velocity set to 0 and settle() deciding stick or
// slip). The jet advances with the state.
SKYREACH_SIM_LINKAGE void Rig::advance_coulomb(double* jet) {
  const std::size_t n = static_cast<std::size_t>(n_);
  const std::uint32_t total = 1u << ladder_levels;
  std::uint32_t pos = 0;
  int events = 0;
  // Stuck coordinates move with the base exactly: re-seat them on this interval's jet.
  for (std::size_t i = 0; i < n; ++i)
    if (sign_[i] == 0 && friction_[i] > 0.0) {
      y_[i] = jet[4 * i] + stuck_gap_[i];
      y_[n + i] = jet[4 * i + 1];
    }
  if (!settled_) {
    for (std::size_t i = 0; i < n; ++i)
      if (friction_[i] > 0.0 && y_[n + i] == jet[4 * i + 1]) sign_[i] = 0;
    settle(jet);
    settled_ = true;
  }
  fill_inputs(w_.data());
  while (pos < total) {
    std::uint32_t step = pos == 0 ? total : (pos & (~pos + 1u));
    int level = 0;
    while ((total >> level) != step) ++level;
    for (;;) {
      const Mode& m = mode(stuck_mask_);
      m.block.step(level, y_.data(), jet, w_.data(), work_a_.data());
      std::copy(jet, jet + 4 * n, jet_b_.begin());
      advance_jet(jet_b_.data(), n, m.block.step_length(level));
      const bool ok = events >= max_events_per_sample || holds(m, work_a_.data(), jet_b_.data());
      if (ok || level == ladder_levels) {
        std::swap(y_, work_a_);
        std::copy(jet_b_.begin(), jet_b_.end(), jet);
        pos += step;
        if (!ok) {
          // The event: the coordinates that turned stop (relative velocity 0), the stuck ones that
          // slipped are released, and settle() decides.
          ++events;
          ++events_;
          if (events == max_events_per_sample) ++overflows_;
          const Eigen::Index ny = static_cast<Eigen::Index>(y_.size()), nj = 4 * n_;
          for (std::size_t i = 0; i < n; ++i) {
            if (friction_[i] <= 0.0) continue;
            if (sign_[i] != 0) {
              if (sign_[i] * (y_[n + i] - jet[4 * i + 1]) < 0.0) {
                y_[n + i] = jet[4 * i + 1];
                sign_[i] = 0;
              }
            } else {
              const double* h = m.holding.data() + static_cast<Eigen::Index>(i) * m.holding.cols();
              const double f = detail::dot(h, y_.data(), ny) + detail::dot(h + ny, jet, nj) +
                               detail::dot(h + ny + nj, w_.data(), r_ + n_);
              if (std::abs(f) > friction_[i]) sign_[i] = f > 0.0 ? 1 : -1;
            }
          }
          settle(jet);
          fill_inputs(w_.data());
        }
        break;
      }
      step >>= 1;
      ++level;
    }
  }
}

// Friction forces f (n) at (y, jet) for the RK4 paths, the LuGre bristle rates into z_rate.
SKYREACH_SIM_LINKAGE void Rig::friction_forces(const double* y, const double* jet, const double* z, double* f,
                                               double* z_rate) const {
  const std::size_t n = static_cast<std::size_t>(n_);
  for (std::size_t i = 0; i < n; ++i) {
    if (friction_[i] <= 0.0) {
      f[i] = 0.0;
      if (z_rate) z_rate[i] = 0.0;
      continue;
    }
    const double vr = y[n + i] - jet[4 * i + 1];
    if (law_.has_state()) {
      double zr = 0.0;
      f[i] = friction_[i] * law_.force(vr, z[i], zr);
      z_rate[i] = zr;
    } else {
      f[i] = friction_[i] * law_.memoryless(vr);
    }
  }
}

// `substeps` RK4 steps of the plant block (and LuGre bristles) over the interval, friction as a
// function, the noise held per step with variance rho^2 / (2 h).
SKYREACH_SIM_LINKAGE void Rig::rk4_main(const double* jet_start) {
  const Mode& m0 = mode(0);
  const LinearBlock& b = m0.block;
  const std::size_t n = static_cast<std::size_t>(n_), ny = y_.size(), nj = 4 * n, nz = z_.size();
  const std::size_t rr = static_cast<std::size_t>(r_), ns = static_cast<std::size_t>(b.noise_sources());
  const std::size_t N = ny + nj + nz;  // [y; jet; z]
  const double h = T_ / substeps_;
  std::vector<double>& s0 = rk_[0];
  std::vector<double>& w = rk_[4];
  std::vector<double>& noise = rk_[5];
  if (s0.size() < N) s0.resize(N);
  w.resize(rr + n);
  noise.resize(std::max<std::size_t>(ns, 1));
  std::copy(y_.begin(), y_.end(), s0.begin());
  std::copy(jet_start, jet_start + nj, s0.begin() + static_cast<std::ptrdiff_t>(ny));
  std::copy(z_.begin(), z_.end(), s0.begin() + static_cast<std::ptrdiff_t>(ny + nj));
  const double noise_scale = 1.0 / std::sqrt(2.0 * h);
  auto deriv = [&](double t, const double* s, double* ds) {
    const double* y = s;
    const double* j = s + ny;
    const double* z = s + ny + nj;
    for (std::size_t q = 0; q < rr; ++q) w[q] = applied_(static_cast<Eigen::Index>(q));
    friction_forces(y, j, z, w.data() + rr, nz ? ds + ny + nj : nullptr);
    b.derivative(y, j, w.data(), ns ? noise.data() : nullptr, ds);
    if (drift_minv_k_.size()) {  // rk4 with plant.stiffness_drift: x'' -= (d t / T) M^-1 K (x - x0)
      const double g = drift_ * std::min(t, drift_duration_) / drift_duration_;
      for (std::size_t i = 0; i < n; ++i) {
        double a = 0.0;
        for (std::size_t q = 0; q < n; ++q)
          a += drift_minv_k_(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(q)) * (y[q] - j[4 * q]);
        ds[n + i] -= g * a;
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      ds[ny + 4 * i] = j[4 * i + 1];
      ds[ny + 4 * i + 1] = j[4 * i + 2];
      ds[ny + 4 * i + 2] = j[4 * i + 3];
      ds[ny + 4 * i + 3] = 0.0;
    }
  };
  // The exact integrator's sub-stepped samples carry no noise here: its noise part advances
  // separately (advance()).
  const bool held_noise = integrator_ == Integrator::Rk4;
  ws_.resize(N);
  for (int step = 0; step < substeps_; ++step) {
    for (std::size_t q = 0; q < ns; ++q)
      noise[q] =
          held_noise ? b.noise_densities()(static_cast<Eigen::Index>(q)) * noise_scale * main_rng_[q].normal() : 0.0;
    rk4_step([&](int, double t, const double* st, double* ds) { deriv(t, st, ds); }, drift_t_ + step * h, h, s0.data(),
             ws_);
  }
  std::copy(s0.begin(), s0.begin() + static_cast<std::ptrdiff_t>(ny), y_.begin());
  std::copy(s0.begin() + static_cast<std::ptrdiff_t>(ny + nj), s0.begin() + static_cast<std::ptrdiff_t>(N), z_.begin());
}

// RK4 of a linear block (target, base sensor) over the interval, its noise held per step.
SKYREACH_SIM_LINKAGE void Rig::rk4_block(const LinearBlock& b, double* y, const double* jet_start, NormalSource* rng) {
  const std::size_t ny = static_cast<std::size_t>(b.states()), nj = static_cast<std::size_t>(b.jet_size());
  const std::size_t ns = static_cast<std::size_t>(b.noise_sources()), N = ny + nj;
  const double h = T_ / substeps_;
  std::vector<double> s(N), noise(std::max<std::size_t>(ns, 1));
  std::copy(y, y + ny, s.begin());
  std::copy(jet_start, jet_start + nj, s.begin() + static_cast<std::ptrdiff_t>(ny));
  auto deriv = [&](const double* st, double* ds) {
    b.derivative(st, st + ny, nullptr, ns ? noise.data() : nullptr, ds);
    for (std::size_t i = 0; i < nj / 4; ++i) {
      ds[ny + 4 * i] = st[ny + 4 * i + 1];
      ds[ny + 4 * i + 1] = st[ny + 4 * i + 2];
      ds[ny + 4 * i + 2] = st[ny + 4 * i + 3];
      ds[ny + 4 * i + 3] = 0.0;
    }
  };
  const double noise_scale = 1.0 / std::sqrt(2.0 * h);
  ws_.resize(N);
  for (int step = 0; step < substeps_; ++step) {
    for (std::size_t q = 0; q < ns; ++q)
      noise[q] = b.noise_densities()(static_cast<Eigen::Index>(q)) * noise_scale * rng[q].normal();
    rk4_step([&](int, double, const double* st, double* ds) { deriv(st, ds); }, 0.0, h, s.data(), ws_);
  }
  std::copy(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(ny), y);
}

SKYREACH_SIM_LINKAGE void Rig::advance(const double* x0, const double* v0, const double* x1, const double* v1) {
  const std::size_t n = static_cast<std::size_t>(n_);
  if (drift_ != 0.0) drift_to(static_cast<std::uint64_t>(sample_));  // K over [t_k, t_k+1)
  ++sample_;                                                         // the next sense() is at t_k+1
  // The base motion's jet at t_k from the Hermite segment x0(tau) = a + b tau + c tau^2 + d tau^3.
  for (std::size_t i = 0; i < n; ++i) {
    HermiteSegment seg;
    seg.fit(x0[i], v0[i], x1[i], v1[i], T_);
    jet_[4 * i] = seg.a;
    jet_[4 * i + 1] = seg.b / T_;
    jet_[4 * i + 2] = 2.0 * seg.c / (T_ * T_);
    jet_[4 * i + 3] = 6.0 * seg.d / (T_ * T_ * T_);
  }
  if (integrator_ == Integrator::Rk4) {
    rk4_main(jet_.data());
    if (has_target_) rk4_block(target_, yt_.data(), jet_.data(), nullptr);
    if (!yb_.empty()) rk4_block(base_, yb_.data(), jet_.data(), base_rng_.data());
    return;
  }
  if (has_target_) {
    target_.step(0, yt_.data(), jet_.data(), nullptr, work_b_.data());
    for (std::size_t q = 0; q < yt_.size(); ++q) yt_[q] = work_b_[q];
  }
  if (!yb_.empty()) {
    base_.step(0, yb_.data(), jet_.data(), nullptr, work_b_.data());
    for (std::size_t q = 0; q < yb_.size(); ++q) yb_[q] = work_b_[q];
    base_.add_noise(0, yb_.data(), base_rng_.data());
  }
  const Mode& m0 = *modes_by_mask_[0];
  // The sensor noise's part of the anti-aliasing states, by superposition: it obeys the filters'
  // own dynamics whatever the plant does, so it advances once per sample (exactly, with the exact
  // covariance) however the plant's interval is split by friction events.
  if (!noise_y_.empty()) {
    noise_.step(0, noise_y_.data(), nullptr, nullptr, noise_work_.data());
    std::swap(noise_y_, noise_work_);
    noise_.add_noise(0, noise_y_.data(), main_rng_.data());
  }
  if (!any_friction_) {
    fill_inputs(w_.data());
    for (std::size_t i = 0; i < n; ++i) w_[static_cast<std::size_t>(r_) + i] = 0.0;
    m0.block.step(0, y_.data(), jet_.data(), w_.data(), work_a_.data());
    std::swap(y_, work_a_);
    return;
  }
  switch (law_.model) {
    case FrictionModel::Coulomb: advance_coulomb(jet_.data()); return;
    case FrictionModel::Stribeck: {
      // Exact while every sliding speed stays beyond stribeck_linear_speed v_s in one direction,
      // where phi = sgn(v) to 1e-11; else RK4 sub-steps for this sample.
      const double vmin = stribeck_linear_speed * law_.stribeck_velocity;
      bool linear = true;
      const std::size_t rr = static_cast<std::size_t>(r_);
      for (std::size_t j = 0; j < rr; ++j) w_[j] = applied_(static_cast<Eigen::Index>(j));
      for (std::size_t i = 0; i < n && linear; ++i) {
        const double vr = y_[n + i] - jet_[4 * i + 1];
        if (friction_[i] > 0.0 && std::abs(vr) < vmin) linear = false;
        w_[rr + i] = friction_[i] * law_.memoryless(vr);
      }
      if (linear) {
        m0.block.step(0, y_.data(), jet_.data(), w_.data(), work_a_.data());
        std::copy(jet_.begin(), jet_.end(), jet_b_.begin());
        advance_jet(jet_b_.data(), n, T_);
        for (std::size_t i = 0; i < n && linear; ++i) {
          const double before = y_[n + i] - jet_[4 * i + 1], after = work_a_[n + i] - jet_b_[4 * i + 1];
          if (friction_[i] > 0.0 && (std::abs(after) < vmin || (after > 0.0) != (before > 0.0))) linear = false;
        }
      }
      if (linear) {
        std::swap(y_, work_a_);
      } else {
        ++substepped_;
        rk4_main(jet_.data());
      }
      return;
    }
    case FrictionModel::LuGre:
      ++substepped_;
      rk4_main(jet_.data());
      return;
  }
}

}  // namespace skyreach::sim
