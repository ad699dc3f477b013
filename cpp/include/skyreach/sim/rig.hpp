// The paper's rig without its controller: the one implementation of the analog chain that
// simulate(), the benchmarks, the real-time loop and the tests all drive.
//
//   plant (eq. 1) with friction, and optional flexible modes seen by the sensors
//   geophone (eq. 15) on the platform, gap sensor for x - x0, white noise, anti-aliasing filters
//   ADCs and the DAC (converter.hpp), the computation delay line
//   the injected faults (faults.hpp): at the ADCs' inputs and at the DAC
//   the ideal skyhook target (eq. 2) and the base-velocity sensor (sensors.hpp's kinds)
//
// Per control sample, around the controller call (t_k = k / fs):
//   sense(x0_k, v0_k)         sample the sensors at t_k: gap(), geophone(), base_velocity_reading()
//                             in SI units after the ADCs; the true states for the record
//   actuate(u)                the command computed at t_k enters the delay line; the DAC output
//                             due now is applied over [t_k, t_k+1): applied()
//   advance(x0_k, v0_k, x0_k+1, v0_k+1)
//                             integrate [t_k, t_k+1), the base motion the cubic Hermite segment
//                             between the two samples (hermite.hpp)
//
// Integrators (RigConfig::integrator):
//   exact  The linear parts advance once per sample by matrix exponentials computed at configure():
//          zero-order hold on the DAC output, the base motion's cubic as a jet in an augmented
//          exponential, and the sensor noise drawn once per sample with the exact covariance of
//          continuous white noise of the configured density through the analog filters
//          (linear_block.hpp). Coulomb friction is solved exactly between the instants where a
//          relative velocity changes sign or a stuck coordinate breaks away (Karnopp: a coordinate
//          whose relative velocity reaches 0 sticks while the force needed to hold it is within the
//          static level, F for Coulomb; it then slides at the kinetic level), located on a binary
//          ladder of exact steps to T / 2^16. Stribeck friction advances exactly while the sliding
//          speed stays above 5 v_s (where it is the constant F_c sgn to 1e-11) and by `substeps` RK4
//          steps on the other samples; LuGre's bristles are nonlinear, so its plant is RK4 stepped
//          on every sample (the sensors, target and base sensor stay exact).
//   rk4    The reference: `substeps` classical RK4 steps per sample of the same continuous model,
//          friction evaluated as a function (Coulomb's sgn chatters near a stop by ~F h / m), the
//          noise held per RK4 step with variance rho^2 / (2 h).
// Without anti-aliasing filters an ADC samples white noise directly: both integrators then add
// noise of variance rho^2 fs / 2 at the sample (the density over the Nyquist band).
//
// A drifting stiffness (plant.stiffness_drift = d: K(t) = K (1 + d t / T), T = RigConfig::duration,
// t = k / fs from start(); not drifting beyond T):
//   exact  K is piecewise constant: the run is cut into intervals of L = T fs stiffness_drift_step
//          / |d| samples (1 <= L <= T fs), over each of which K drifts by stiffness_drift_step, and
//          each holds the drift's mean over it (so K is within stiffness_drift_step / 2 of the
//          line). Entering an interval re-discretises the plant's blocks (every stuck mask built
//          so far, with its ladder); the sensor noise, target and base sensor do not depend on K.
//   rk4    K(t) at every RK4 stage: the term -(d t / T) M^-1 K (x - x0) added to x''.
//
// The rig starts "moving with the base": x = xs = x0(0), x' = xs' = x0'(0), the filters at the
// steady state of that uniform motion (the geophone reads 0).
#pragma once

#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "../status.hpp"
#include "converter.hpp"
#include "faults.hpp"
#include "friction.hpp"
#include "linear_block.hpp"
#include "linkage.hpp"
#include "plant.hpp"
#include "random.hpp"
#include "rk4.hpp"
#include "sensors.hpp"

namespace skyreach::sim {

enum class Integrator : std::uint8_t { Exact = 0, Rk4 = 1 };

inline const char* to_string(Integrator i) { return i == Integrator::Exact ? "exact" : "rk4"; }
inline bool parse_integrator(const char* s, Integrator& out) {
  if (s == nullptr) return false;
  if (std::strcmp(s, "exact") == 0) return out = Integrator::Exact, true;
  if (std::strcmp(s, "rk4") == 0) return out = Integrator::Rk4, true;
  return false;
}

struct RigConfig {
  PlantConfig plant;
  SensorConfig sensors;
  double sample_rate_hz = 10000.0;
  // RK4 steps per control sample: the rk4 integrator's, and the exact one's on the samples it
  // sub-steps (Stribeck near a stop, LuGre).
  int substeps = 10;
  Integrator integrator = Integrator::Exact;
  // The ideal skyhook target (eq. 2) per DOF: xs'' = -cbar xs' - kbar (xs - x0). Empty: none.
  Eigen::VectorXd target_frequency_hz, target_damping;
  bool base_sensor = true;  // simulate the base-velocity sensor (else base_velocity_reading() is 0)
  std::uint64_t seed = 1;
  // Faults injected into the readings and the actuators' drive (faults.hpp); empty: none.
  std::vector<FaultConfig> faults;
  // The run's length T (s), over which plant.stiffness_drift acts (needed only with a drift).
  double duration = 0.0;
};

class Rig {
 public:
  // Builds every block and its exponentials. Errors name the field ("plant.M", "sensors.adc_bits").
  SKYREACH_SIM_LINKAGE ConfigStatus configure(const RigConfig& c);

  // The state at t_0 for a base at x0, v0 (n each), moving uniformly.
  SKYREACH_SIM_LINKAGE void start(const double* x0, const double* v0);

  // Step 1 at t_k (the base motion at t_k given): sensors after the ADCs, in SI units.
  SKYREACH_SIM_LINKAGE void sense(const double* x0, const double* v0);
  const Eigen::VectorXd& gap() const { return gap_; }                             // m
  const Eigen::VectorXd& geophone() const { return geophone_; }                   // m/s, the raw geophone
  const Eigen::VectorXd& base_velocity_reading() const { return base_reading_; }  // m/s

  // The true values at the last sense().
  // The rigid body's x and x' (a state-space plant: the gap output + x0, the velocity output).
  double platform_displacement(Eigen::Index i) const { return true_x_[static_cast<std::size_t>(i)]; }
  double platform_velocity(Eigen::Index i) const { return true_v_[static_cast<std::size_t>(i)]; }
  double relative_displacement(Eigen::Index i) const { return true_gap_[static_cast<std::size_t>(i)]; }
  double target_displacement(Eigen::Index i) const { return has_target_ ? yt_[2 * static_cast<std::size_t>(i)] : 0.0; }
  double target_velocity(Eigen::Index i) const { return has_target_ ? yt_[2 * static_cast<std::size_t>(i) + 1] : 0.0; }

  // Steps 4: the r commands computed at t_k into the delay line; applied() is the DAC output that
  // holds over [t_k, t_k+1) (the command of t_{k - delay}).
  SKYREACH_SIM_LINKAGE void actuate(const double* u);
  const Eigen::VectorXd& applied() const { return applied_; }

  // The control sample k of the last sense() (0 after start(); advance() moves to the next), and
  // 1 + the table index of the injected fault active on it (the lowest if several; 0: none).
  Eigen::Index sample() const { return sample_; }
  int active_fault() const { return faults_.active(); }

  // Step 5: integrate [t_k, t_k+1) from the base samples at t_k and t_k+1.
  SKYREACH_SIM_LINKAGE void advance(const double* x0, const double* v0, const double* x1, const double* v1);

  Eigen::Index dofs() const { return n_; }
  Eigen::Index actuators() const { return r_; }
  Integrator integrator() const { return integrator_; }
  // Diagnostics: friction events located (stick, slip, reversal), samples RK4-stepped by the exact
  // integrator, and samples whose events exceeded the per-sample cap (then finished in the mode
  // reached; 0 in every scenario we know of).
  std::uint64_t friction_events() const { return events_; }
  std::uint64_t substepped_samples() const { return substepped_; }
  std::uint64_t event_overflows() const { return overflows_; }
  // plant.stiffness_drift: the factor K is scaled by on the exact integrator's current interval (1
  // without a drift, and with rk4, which adds the drift per stage), and the re-discretisations so far.
  double stiffness_scale() const { return stiffness_scale_; }
  std::uint64_t stiffness_updates() const { return stiffness_updates_; }

  static constexpr int ladder_levels = 16;  // events located to T / 2^16 (1.5 ns at 10 kHz)
  static constexpr int max_events_per_sample = 64;
  static constexpr double stribeck_linear_speed = 5.0;  // in v_s: beyond, g(v) - 1 < e^-25
  static constexpr double stiffness_drift_step = 1e-4;  // drift of K (relative) per exact interval

 private:
  // The plant block for one set of stuck coordinates, its exponentials, and the holding forces:
  // row i gives the friction force that holds stuck coordinate i as a linear function of
  // [y; jet; w] (zero rows for the sliding ones).
  struct Mode {
    LinearBlock block;
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> holding;
  };

  SKYREACH_SIM_LINKAGE const Mode& mode(unsigned stuck_mask);
  SKYREACH_SIM_LINKAGE void build_mode(unsigned stuck_mask, Mode& m) const;
  SKYREACH_SIM_LINKAGE void drift_to(std::uint64_t k);
  SKYREACH_SIM_LINKAGE void observe(const double* x0, const double* v0);
  SKYREACH_SIM_LINKAGE void build_main(unsigned stuck_mask, LinearBlock& block, Eigen::MatrixXd& holding) const;
  SKYREACH_SIM_LINKAGE void advance_coulomb(double* jet);
  SKYREACH_SIM_LINKAGE void settle(const double* jet);
  SKYREACH_SIM_LINKAGE bool holds(const Mode& m, const double* y, const double* jet) const;
  SKYREACH_SIM_LINKAGE void rk4_main(const double* jet);
  SKYREACH_SIM_LINKAGE void friction_forces(const double* y, const double* jet, const double* z, double* f,
                                            double* z_rate) const;
  SKYREACH_SIM_LINKAGE void fill_inputs(double* w) const;
  SKYREACH_SIM_LINKAGE void rk4_block(const LinearBlock& b, double* y, const double* jet, NormalSource* rng);

  // configuration
  Eigen::Index n_ = 0, r_ = 0;
  Integrator integrator_ = Integrator::Exact;
  int substeps_ = 10;
  double T_ = 1e-4;
  PlantConfig plant_cfg_;
  FrictionLaw law_{};
  std::vector<double> friction_;  // F_i (N)
  bool any_friction_ = false, aa_ = true, has_target_ = false, base_sensor_ = true;
  BaseSensorKind base_kind_ = BaseSensorKind::Ideal;
  Converter adc_, dac_;
  double gap_gain_ = 1.0, geo_gain_ = 1.0, base_gain_ = 1.0;
  double gap_direct_sd_ = 0.0, geo_direct_sd_ = 0.0;  // no anti-aliasing: noise at the sample
  double gap_density_ = 0.0, geo_density_ = 0.0, aa_omega_ = 1.0, aa_zeta_ = 0.7;
  AnalogGeophone geo_model_{};
  std::size_t geo0_ = 0, aag0_ = 0, aav0_ = 0;  // offsets of the geophone cores, AA gap, AA geophone

  // The modes built so far, by stuck mask: each on first use, behind a pointer so that a reference
  // to one stays valid while others are built. A copy of the rig copies them (the rig FMU's FMU
  // state is a copy of its Rig); copying onto a rig that has built the same modes allocates nothing.
  class ModeTable {
   public:
    ModeTable() = default;
    ModeTable(const ModeTable& other) { *this = other; }
    ModeTable(ModeTable&&) noexcept = default;
    ModeTable& operator=(ModeTable&&) noexcept = default;
    ModeTable& operator=(const ModeTable& other) {
      if (this == &other) return *this;
      modes_.resize(other.modes_.size());
      for (std::size_t i = 0; i < modes_.size(); ++i) {
        if (!other.modes_[i])
          modes_[i].reset();
        else if (modes_[i])
          *modes_[i] = *other.modes_[i];
        else
          modes_[i] = std::make_unique<Mode>(*other.modes_[i]);
      }
      return *this;
    }
    std::unique_ptr<Mode>& operator[](std::size_t i) { return modes_[i]; }
    const std::unique_ptr<Mode>& operator[](std::size_t i) const { return modes_[i]; }
    std::size_t size() const { return modes_.size(); }
    void clear() { modes_.clear(); }
    void resize(std::size_t n) { modes_.resize(n); }

   private:
    std::vector<std::unique_ptr<Mode>> modes_;
  };
  ModeTable modes_by_mask_;
  // What the sensors see as rows over [y; jet; w] (n each): the gap and the absolute velocity.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> gap_rows_, velocity_rows_;
  bool state_space_ = false;
  bool rigid_outputs_ = true;  // the gap is x - x0 and the geophone sees x' (no modes, no state space)
  std::vector<double> true_x_, true_v_, seen_v_;
  LinearBlock target_, base_;
  LinearBlock noise_;                                 // the main block on the states its noise reaches
  std::vector<int> noise_rows_;                       // those states (rows of y)
  std::vector<int> gap_noise_slot_, geo_noise_slot_;  // per DOF: the AA outputs' place in noise_y_ (-1: none)
  std::vector<NormalSource> main_rng_, base_rng_;
  std::vector<NormalSource> gap_direct_rngs_, geo_direct_rngs_;

  // state
  std::vector<double> y_, yt_, yb_, z_;       // main block, target, base sensor, LuGre bristles
  std::vector<double> noise_y_, noise_work_;  // exact: the sensor noise's part of y on noise_rows_ (superposed)
  std::vector<int> sign_;                     // per coordinate: +1 / -1 sliding, 0 stuck (Coulomb, exact)
  std::vector<double> stuck_gap_;             // x - x0 held by a stuck coordinate
  unsigned stuck_mask_ = 0;
  bool settled_ = false;
  std::vector<double> delay_line_;
  std::size_t ring_ = 1, slot_ = 0;
  Eigen::VectorXd gap_, geophone_, base_reading_, applied_;
  std::vector<double> true_gap_;
  std::vector<double> jet_, work_a_, work_b_, jet_b_, w_, rk_[6];
  Rk4Workspace ws_;
  std::uint64_t events_ = 0, substepped_ = 0, overflows_ = 0;
  FaultInjector faults_;
  Eigen::Index sample_ = 0;
  // plant.stiffness_drift (see the header): d, T, the scale of K in build_main(); exact: the
  // interval length L (samples, 0: no drift), the run's samples, the current interval; rk4: t_k
  // and M^-1 K.
  double drift_ = 0.0, drift_duration_ = 0.0, stiffness_scale_ = 1.0, drift_t_ = 0.0;
  std::uint64_t drift_interval_ = 0, drift_samples_ = 0, drift_index_ = 0, stiffness_updates_ = 0;
  Eigen::MatrixXd drift_minv_k_;
};

}  // namespace skyreach::sim

#if !defined(SKYREACH_SIM_COMPILED)
#include "rig_impl.hpp"
#endif
