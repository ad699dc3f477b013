// The simulated isolation plant of eq. (1):
//
//     M x'' + C (x' - x0') + K (x - x0) + F phi(x' - x0') = B u
//
// n DOF, r actuators; phi is one of the friction laws of friction.hpp, applied per coordinate with
// Coulomb levels F = diag(friction). u is the actuator command in volts; with the paper's
// normalisation (section III) B carries N/V, so B = 1 for the SDOF rig. The plant is a continuous
// model: Plant::derivative() gives the state derivative for an integrator (rk4.hpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "../filters.hpp"
#include "../status.hpp"
#include "../validation.hpp"
#include "friction.hpp"
#include "linkage.hpp"

namespace skyreach::sim {

namespace detail {

// Symmetric (check_symmetric) positive semi-definite: C and K of a passive plant.
SKYREACH_SIM_LINKAGE ConfigStatus check_symmetric_psd(const char* field, const Eigen::MatrixXd& a, const char* what);

inline ConfigStatus check_nonnegative(const char* field, double v, const char* what) {
  if (!std::isfinite(v)) return ConfigStatus::error(ConfigCode::NotFinite, field, "%s must be finite, got %g", what, v);
  if (v < 0.0) return ConfigStatus::error(ConfigCode::InvalidRange, field, "%s must be >= 0, got %g", what, v);
  return ConfigStatus::success();
}

}  // namespace detail

// The one list of PlantConfig's fields, X(name): each is the scenario key plant.<name> and the bound
// property of that name (the SDOF keys mass, natural_frequency_hz and damping_ratio are a
// convenience that sets M, C and K). The rig FMU's parameters (cpp/fmu/rig_model.hpp) are these;
// tests/python/test_fmu_rig.py checks the list against the bindings and the scenario keys.
#define SKYREACH_PLANT_CONFIG_FIELDS(X) \
  X(M)                                  \
  X(C)                                  \
  X(K)                                  \
  X(friction)                           \
  X(friction_model)                     \
  X(static_friction_ratio)              \
  X(stribeck_velocity)                  \
  X(smoothing_velocity)                 \
  X(bristle_stiffness)                  \
  X(bristle_damping)                    \
  X(B)                                  \
  X(stiffness_drift)                    \
  X(mode_frequency_hz)                  \
  X(mode_damping)                       \
  X(mode_mass)                          \
  X(mode_dof)                           \
  X(ss_A)                               \
  X(ss_B)                               \
  X(ss_C)                               \
  X(ss_D)

struct PlantConfig {
  Eigen::MatrixXd M;         // n x n mass matrix (kg, or kg per N/V after normalising B), SPD
  Eigen::MatrixXd C;         // n x n viscous damping to the base (N s/m), symmetric PSD
  Eigen::MatrixXd K;         // n x n stiffness to the base (N/m), symmetric PSD
  Eigen::VectorXd friction;  // n Coulomb levels F_i >= 0 (N)
  FrictionModel friction_model = FrictionModel::Coulomb;
  double static_friction_ratio = 1.5;  // F_s / F_c (stribeck, lugre)
  double stribeck_velocity = 1e-4;     // v_s, m/s (stribeck, lugre)
  double smoothing_velocity = 1e-6;    // v_eps of the tanh regularisation, m/s (stribeck)
  double bristle_stiffness = 1e5;      // sigma0, N/m per N of F (lugre)
  double bristle_damping = 300.0;      // sigma1, N s/m per N of F (lugre)
  Eigen::MatrixXd B;                   // n x r actuator placement (N/V)
  // Slow drift of the stiffness over a run (temperature, creep of the springs): K becomes
  //     K(t) = K (1 + stiffness_drift t / T)      (t from the run's start, T its length)
  // and ends the run at (1 + stiffness_drift) K. In (-1, max_stiffness_drift]; 0: constant (the
  // default). M, C, K plants only. The rig (rig.hpp) says how each integrator follows it.
  double stiffness_drift = 0.0;
  static constexpr double max_stiffness_drift = 100.0;

  // Flexible modes the sensors see (unmodelled dynamics above the rigid-body ones, e.g. a top
  // plate resonance between the actuator and the sensors): mode m adds eta_m to the gap reading
  // and eta_m' to the geophone's velocity on DOF mode_dof[m], with
  //     eta'' + 2 zeta w eta' + w^2 eta = (B u)_dof / mode_mass    (w = 2 pi mode_frequency_hz).
  // The platform's own motion x is unaffected (the record's platform_* are the rigid body's).
  Eigen::VectorXd mode_frequency_hz, mode_damping, mode_mass;  // Hz, ratio, kg (per N/V)
  std::vector<int> mode_dof;

  // Or the whole plant as an identified continuous state-space model (then M, C, K, friction and
  // the modes are not used; friction must be zero):
  //     q' = A q + Bq [u; x0; x0'],   [gap; velocity] = Cq q + Dq [u; x0; x0']
  // with gap (n) = x - x0 as the gap sensors see it and velocity (n) the absolute velocity the
  // geophones see. B (n x r) is still the actuator placement the controller assumes (controller.B
  // defaults to it). It starts at q = 0.
  Eigen::MatrixXd ss_A, ss_B, ss_C, ss_D;

  bool state_space() const { return ss_A.size() > 0 || ss_B.size() > 0 || ss_C.size() > 0 || ss_D.size() > 0; }
  Eigen::Index flexible_modes() const { return mode_frequency_hz.size(); }

  // One DOF: k = m (2 pi f)^2, c = 2 zeta sqrt(k m), Coulomb friction, B = 1.
  static PlantConfig sdof(double mass, double natural_frequency_hz, double damping_ratio, double friction) {
    PlantConfig p;
    const double k = mass * std::pow(2.0 * pi * natural_frequency_hz, 2);
    p.M = Eigen::MatrixXd::Constant(1, 1, mass);
    p.K = Eigen::MatrixXd::Constant(1, 1, k);
    p.C = Eigen::MatrixXd::Constant(1, 1, 2.0 * damping_ratio * std::sqrt(k * mass));
    p.friction = Eigen::VectorXd::Constant(1, friction);
    p.B = Eigen::MatrixXd::Identity(1, 1);
    return p;
  }

  // sdof() with its arguments checked, the errors named as the scenario's SDOF keys: each argument
  // finite and in range, and the derived k and c finite (m = 1e308 kg would give k = inf, which
  // validate() could only report as plant.K).
  static ConfigStatus sdof_checked(double mass, double natural_frequency_hz, double damping_ratio, double friction,
                                   PlantConfig& out) {
    ConfigStatus s = check_positive("plant.mass", mass, "the mass (kg)");
    if (!s) return s;
    s = check_positive("plant.natural_frequency_hz", natural_frequency_hz, "the natural frequency (Hz)");
    if (!s) return s;
    if (!std::isfinite(damping_ratio) || damping_ratio < 0.0)
      return ConfigStatus::error(std::isfinite(damping_ratio) ? ConfigCode::InvalidRange : ConfigCode::NotFinite,
                                 "plant.damping_ratio", "must be a finite damping ratio >= 0, got %g", damping_ratio);
    if (!std::isfinite(friction) || friction < 0.0)
      return ConfigStatus::error(std::isfinite(friction) ? ConfigCode::InvalidRange : ConfigCode::NotFinite,
                                 "plant.friction", "must be a finite Coulomb level >= 0 (N), got %g", friction);
    const PlantConfig p = sdof(mass, natural_frequency_hz, damping_ratio, friction);
    if (!std::isfinite(p.K(0, 0)) || !std::isfinite(p.C(0, 0))) {
      const bool heavy = mass >= natural_frequency_hz;  // the factor that overflowed
      return ConfigStatus::error(ConfigCode::NotFinite, heavy ? "plant.mass" : "plant.natural_frequency_hz",
                                 "m = %g kg at %g Hz gives k = m (2 pi f)^2 = %g N/m and c = 2 zeta sqrt(k m) = %g "
                                 "N s/m, beyond the range of a double; give SI values of a real plant (kg, Hz)",
                                 mass, natural_frequency_hz, p.K(0, 0), p.C(0, 0));
    }
    out = p;
    return ConfigStatus::success();
  }

  Eigen::Index dofs() const { return state_space() ? ss_C.rows() / 2 : M.rows(); }
  Eigen::Index actuators() const { return B.cols(); }

  FrictionLaw friction_law() const {
    FrictionLaw f;
    f.model = friction_model;
    f.static_ratio = static_friction_ratio;
    f.stribeck_velocity = stribeck_velocity;
    f.smoothing_velocity = smoothing_velocity;
    f.bristle_stiffness = bristle_stiffness;
    f.bristle_damping = bristle_damping;
    return f;
  }

  // A state-space plant's matrices, named "plant.ss_A" etc.
  ConfigStatus validate_state_space() const {
    const Eigen::Index nq = ss_A.rows(), r = B.cols();
    if (nq < 1 || ss_A.cols() != nq)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "plant.ss_A",
                                 "the state matrix must be square and non-empty, got (%d, %d)",
                                 static_cast<int>(ss_A.rows()), static_cast<int>(ss_A.cols()));
    if (ss_C.rows() < 2 || ss_C.rows() % 2 != 0 || ss_C.cols() != nq)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "plant.ss_C",
                                 "must be (2 n, %d): the n gap outputs then the n geophone velocities, got (%d, %d)",
                                 static_cast<int>(nq), static_cast<int>(ss_C.rows()), static_cast<int>(ss_C.cols()));
    const Eigen::Index n = ss_C.rows() / 2;
    if (B.rows() != n || r < 1)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "plant.B",
                                 "the actuator placement the controller assumes must be n x r = %d x r (r >= 1), got "
                                 "(%d, %d)",
                                 static_cast<int>(n), static_cast<int>(B.rows()), static_cast<int>(B.cols()));
    const Eigen::Index m = r + 2 * n;
    if (ss_B.rows() != nq || ss_B.cols() != m)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "plant.ss_B",
                                 "must be (%d, %d): the states by the inputs [u (%d); x0 (%d); x0' (%d)], got (%d, %d)",
                                 static_cast<int>(nq), static_cast<int>(m), static_cast<int>(r), static_cast<int>(n),
                                 static_cast<int>(n), static_cast<int>(ss_B.rows()), static_cast<int>(ss_B.cols()));
    if (ss_D.size() != 0 && (ss_D.rows() != 2 * n || ss_D.cols() != m))
      return ConfigStatus::error(ConfigCode::SizeMismatch, "plant.ss_D",
                                 "must be (%d, %d) or empty (no feedthrough), got (%d, %d)", static_cast<int>(2 * n),
                                 static_cast<int>(m), static_cast<int>(ss_D.rows()), static_cast<int>(ss_D.cols()));
    for (const auto& f :
         {std::make_pair("plant.ss_A", &ss_A), std::make_pair("plant.ss_B", &ss_B), std::make_pair("plant.ss_C", &ss_C),
          std::make_pair("plant.ss_D", &ss_D), std::make_pair("plant.B", &B)}) {
      ConfigStatus s = check_finite(f.first, *f.second);
      if (!s) return s;
    }
    if (friction.size() != 0 && friction.cwiseAbs().maxCoeff() != 0.0)
      return ConfigStatus::error(ConfigCode::InvalidOption, "plant.friction",
                                 "a state-space plant has no friction coordinates; set it to zero (or describe the "
                                 "plant by M, C, K)");
    if (flexible_modes() != 0)
      return ConfigStatus::error(
          ConfigCode::InvalidOption, "plant.mode_frequency_hz",
          "flexible modes belong in a state-space plant's own matrices; leave the mode keys empty");
    return ConfigStatus::success();
  }

  // Every field, named "plant.<field>". NaN is refused everywhere; the friction-law parameters are
  // range-checked when the chosen law uses them.
  ConfigStatus validate() const {
    // Above max_stiffness_drift it is a unit slip (a percentage for a fraction), not a plant.
    if (!std::isfinite(stiffness_drift) || !(stiffness_drift > -1.0) || stiffness_drift > max_stiffness_drift)
      return ConfigStatus::error(std::isfinite(stiffness_drift) ? ConfigCode::InvalidRange : ConfigCode::NotFinite,
                                 "plant.stiffness_drift",
                                 "the relative change of K over the run must be a fraction in (-1, %g] (K ends at "
                                 "(1 + drift) K, which must stay positive; -0.1: 10 %% softer at the end), got %g",
                                 max_stiffness_drift, stiffness_drift);
    if (state_space() && stiffness_drift != 0.0)
      return ConfigStatus::error(ConfigCode::InvalidOption, "plant.stiffness_drift",
                                 "a state-space plant has no K to drift; set it to 0 (or describe the plant by M, C, "
                                 "K)");
    if (state_space()) return validate_state_space();
    const Eigen::Index n = M.rows();
    if (n < 1 || M.cols() != n)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "plant.M",
                                 "the mass matrix must be a non-empty square n x n matrix, got (%d, %d)",
                                 static_cast<int>(M.rows()), static_cast<int>(M.cols()));
    ConfigStatus s = check_spd("plant.M", M, "the mass matrix M");
    if (!s) return s;
    s = check_shape("plant.C", C, n, n);
    if (!s) return s;
    s = detail::check_symmetric_psd("plant.C", C, "the damping matrix C");
    if (!s) return s;
    s = check_shape("plant.K", K, n, n);
    if (!s) return s;
    s = detail::check_symmetric_psd("plant.K", K, "the stiffness matrix K");
    if (!s) return s;
    if (friction.size() != n)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "plant.friction",
                                 "needs one Coulomb level per DOF (%d), got %d; use zeros for no friction",
                                 static_cast<int>(n), static_cast<int>(friction.size()));
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!std::isfinite(friction(i)) || friction(i) < 0.0)
        return ConfigStatus::error(std::isfinite(friction(i)) ? ConfigCode::InvalidRange : ConfigCode::NotFinite,
                                   "plant.friction", "friction[%d] must be a finite Coulomb level >= 0 (N), got %g",
                                   static_cast<int>(i), friction(i));
    }
    if (!valid(friction_model))
      return ConfigStatus::error(ConfigCode::InvalidOption, "plant.friction_model",
                                 "unknown friction model %d; use coulomb, stribeck or lugre",
                                 static_cast<int>(friction_model));
    const bool stribeck = friction_model == FrictionModel::Stribeck;
    const bool lugre = friction_model == FrictionModel::LuGre;
    struct Param {
      const char* field;
      double value;
      bool used;
      bool strictly_positive;
      const char* what;
    };
    const Param params[] = {
        {"plant.stribeck_velocity", stribeck_velocity, stribeck || lugre, true, "the Stribeck velocity v_s (m/s)"},
        {"plant.smoothing_velocity", smoothing_velocity, stribeck, true, "the tanh smoothing velocity (m/s)"},
        {"plant.bristle_stiffness", bristle_stiffness, lugre, true, "the LuGre bristle stiffness sigma0 (N/m per N)"},
        {"plant.bristle_damping", bristle_damping, lugre, false, "the LuGre bristle damping sigma1 (N s/m per N)"},
    };
    for (const Param& p : params) {
      if (!std::isfinite(p.value))
        return ConfigStatus::error(ConfigCode::NotFinite, p.field, "%s must be finite, got %g", p.what, p.value);
      if (!p.used) continue;
      s = p.strictly_positive ? check_positive(p.field, p.value, p.what)
                              : detail::check_nonnegative(p.field, p.value, p.what);
      if (!s) return s;
    }
    if (!std::isfinite(static_friction_ratio))
      return ConfigStatus::error(ConfigCode::NotFinite, "plant.static_friction_ratio", "F_s/F_c must be finite, got %g",
                                 static_friction_ratio);
    if ((stribeck || lugre) && !(static_friction_ratio >= 1.0))
      return ConfigStatus::error(ConfigCode::InvalidRange, "plant.static_friction_ratio",
                                 "F_s/F_c must be >= 1 (static friction at least the sliding level), got %g; use 1 "
                                 "for no Stribeck effect",
                                 static_friction_ratio);
    if (B.rows() != n || B.cols() < 1)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "plant.B",
                                 "the actuator placement must be n x r (n = %d DOF, r >= 1 actuators), got (%d, %d)",
                                 static_cast<int>(n), static_cast<int>(B.rows()), static_cast<int>(B.cols()));
    s = check_finite("plant.B", B);
    if (!s) return s;
    const Eigen::Index modes = flexible_modes();
    if (mode_damping.size() != modes || mode_mass.size() != modes ||
        static_cast<Eigen::Index>(mode_dof.size()) != modes)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "plant.mode_frequency_hz",
                                 "the flexible modes need one entry each in mode_frequency_hz, mode_damping, mode_mass "
                                 "and mode_dof; got %d, %d, %d and %d",
                                 static_cast<int>(modes), static_cast<int>(mode_damping.size()),
                                 static_cast<int>(mode_mass.size()), static_cast<int>(mode_dof.size()));
    for (Eigen::Index m = 0; m < modes; ++m) {
      s = check_positive("plant.mode_frequency_hz", mode_frequency_hz(m), "a flexible mode's frequency (Hz)");
      if (!s) return s;
      s = detail::check_nonnegative("plant.mode_damping", mode_damping(m), "a flexible mode's damping ratio");
      if (!s) return s;
      s = check_positive("plant.mode_mass", mode_mass(m), "a flexible mode's modal mass (kg)");
      if (!s) return s;
      const int dof = mode_dof[static_cast<std::size_t>(m)];
      if (dof < 0 || dof >= n)
        return ConfigStatus::error(ConfigCode::InvalidRange, "plant.mode_dof",
                                   "mode %d is on DOF %d, but the plant's DOF are 0..%d", static_cast<int>(m), dof,
                                   static_cast<int>(n) - 1);
    }
    return ConfigStatus::success();
  }
};

// What the integrators must resolve of a configured plant: its natural frequencies and its fastest
// rates (the RK4 step check of SimulationConfig::validate()). The plant's dynamics themselves are
// built, once, by the rig (rig.hpp).
class Plant {
 public:
  SKYREACH_SIM_LINKAGE ConfigStatus configure(const PlantConfig& c);

  Eigen::Index dofs() const { return n_; }
  Eigen::Index actuators() const { return r_; }
  const FrictionLaw& friction_law() const { return law_; }
  bool has_bristle_state() const { return law_.has_state(); }
  // Undamped natural frequencies (Hz), ascending.
  const Eigen::VectorXd& natural_frequencies_hz() const { return natural_frequencies_hz_; }
  // sqrt(max(1, 1 + stiffness_drift)): the factor a stiffening drift raises the frequencies by.
  double drift_peak() const { return drift_peak_; }

  // Fastest rate (1/s) of the plant's dynamics that an explicit integrator must resolve, and what
  // sets it. The LuGre bristle-rate term sigma0 |v| / g(v) grows with the sliding speed and is not
  // included (at the paper's speeds, ~1e-3 m/s, it is ~1e2 1/s).
  double fastest_rate(const char** what) const {
    // A stiffening drift raises the highest frequency by sqrt(1 + drift) by the run's end.
    double best = 2.0 * pi * (natural_frequencies_hz_.size() ? natural_frequencies_hz_.maxCoeff() : 0.0) * drift_peak_;
    // (The first key named is the one a refusal names: SimulationConfig::validate().)
    *what = drift_peak_ > 1.0 ? "the plant's highest natural frequency at the end of its drift (plant.stiffness_drift, "
                                "plant.K, plant.M)"
                              : "the plant's highest natural frequency (plant.K, plant.M)";
    auto consider = [&](double rate, const char* w) {
      if (rate > best) {
        best = rate;
        *what = w;
      }
    };
    consider(max_damping_rate_, "the plant's damping rate (plant.C, plant.M)");
    const double fm = max_friction_ / min_mass_;  // friction acceleration scale, m/s^2 per unit phi
    if (law_.model == FrictionModel::Stribeck)
      consider(fm * law_.static_ratio / law_.smoothing_velocity,
               "the Stribeck regularisation slope F_s/(v_eps m) (plant.smoothing_velocity)");
    if (law_.model == FrictionModel::LuGre) {
      consider(std::sqrt(fm * law_.bristle_stiffness),
               "the LuGre bristle mode sqrt(sigma0 F/m) (plant.bristle_stiffness)");
      consider(fm * law_.bristle_damping, "the LuGre bristle damping rate sigma1 F/m (plant.bristle_damping)");
    }
    return best;
  }

 private:
  Eigen::Index n_ = 0, r_ = 0;
  FrictionLaw law_{};
  Eigen::VectorXd natural_frequencies_hz_;
  double max_damping_rate_ = 0.0, min_mass_ = 1.0, max_friction_ = 0.0;
  double drift_peak_ = 1.0;  // sqrt(max(1, 1 + stiffness_drift))
};

}  // namespace skyreach::sim

#if !defined(SKYREACH_SIM_COMPILED)
#include "plant_impl.hpp"
#endif
