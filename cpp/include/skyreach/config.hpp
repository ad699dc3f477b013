// The adaptive controllers' configuration (ControllerConfig) and its paper factory (section III):
// what the model-reaching (controller.hpp) and model-reference (model_reference.hpp) controllers
// take. Design precision (double), SI units; configure() checks every field and names it.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "adaptation.hpp"
#include "regressor.hpp"
#include "types.hpp"

namespace skyreach {

// What step() outputs while a sample is faulted.
enum class FaultOutput : std::uint8_t {
  Zero = 0,      // u = 0: the actuator goes passive (default)
  HoldLast = 1,  // u = last output computed from finite samples
};

inline const char* to_string(FaultOutput f) {
  switch (f) {
    case FaultOutput::Zero: return "zero";
    case FaultOutput::HoldLast: return "hold_last";
  }
  return "unknown";
}

// Default plausible range of the inputs, per DOF (ControllerConfig::max_relative_displacement etc.).
// The bound that fits a rig is its ADC range over the sensor's gain (the paper's gap sensor: +/-10 V
// at 2e4 V/m, +/-0.5 mm), but the controller does not know its front end: whoever does should set
// it (the simulator derives it from sensors.adc_range and the gains). The defaults are what no
// isolation stage can exceed: 1 m of stroke, and 10 m/s (30x the ~0.3 m/s at which a geophone's coil
// hits its stops). No real reading is refused, while 1e100 or 1e308 is; and within them every state
// stays below ~1e5 x the bound (the relative-velocity estimator's gain 2/tau, 2e4 at 1.5 kHz), far
// from float's overflow, so step() cannot overflow on in-range samples with sane gains.
inline constexpr double default_max_relative_displacement = 1.0;  // m (rad for a rotational DOF)
inline constexpr double default_max_geophone_velocity = 10.0;     // m/s (rad/s)
inline constexpr double default_max_base_velocity = 10.0;         // m/s (rad/s), model-reference law

// A per-DOF bound's default: the value on every DOF for fixed sizes; empty for Dynamic (an empty
// bound means the default on every DOF, whatever n turns out to be).
template <int NDof>
Vector<double, NDof> default_per_dof(double value) {
  if constexpr (NDof == Dynamic)
    return Vector<double, NDof>();
  else
    return Vector<double, NDof>::Constant(value);
}

// Everything the controller needs, in SI units and design precision (double). Sizes: NDof degrees
// of freedom n, NAct actuators r >= n, NPar parameters p (see parameter_count()). Every value must
// also be representable in the controller's Scalar: configure() refuses one that overflows it (or a
// nonzero coefficient that underflows), naming the field and the limit.
template <int NDof, int NAct, int NPar>
struct ControllerConfig {
  double sample_rate_hz = 10000.0;

  // Skyhook target per DOF (eq. 2): K-bar = diag(omega_s^2), C-bar = diag(2 zeta_s omega_s).
  Vector<double, NDof> target_frequency_hz;
  Vector<double, NDof> target_damping;

  // The raw geophone (eq. 15) as the correction network assumes it, and the corner the network
  // moves it to. With the correction off, v-hat is the raw reading and eq. (17) is checked against
  // the raw corner.
  bool geophone_correction = true;
  Vector<double, NDof> geophone_frequency_hz;
  Vector<double, NDof> geophone_damping;
  Vector<double, NDof> corrected_frequency_hz;
  Vector<double, NDof> corrected_damping;
  // Eq. (17) violations are refused unless this is set (for studying the unstable loop). The
  // model-reference law has its own geophone condition instead (model_reference.hpp).
  bool allow_unstable_geophone = false;

  // Relative-velocity estimator s/(1 + tau s): its pole, 1/(2 pi tau), in Hz.
  double relative_velocity_pole_hz = 1500.0;

  // Unknowns carried by the regressor (eq. 5); SDOF diagonal with friction is eq. (18).
  RegressorLayout structure{};

  Matrix<double, NDof, NDof> kd;           // k_d of eq. (10), n x n, SPD
  Matrix<double, NDof, NAct> B;            // actuator placement, n x r, full row rank (normalised: identity)
  Matrix<double, NPar, NPar> P;            // adaptation gain of eq. (12), p x p, SPD (diagonal is cheapest)
  Vector<double, NPar> initial_estimates;  // a-hat(0), in the order of eq. (18)

  // false: a-hat stays at initial_estimates, i.e. the fixed-gain controller designed from those
  // parameters (the baseline "fixed-gain skyhook with a parameter error"). P is then not used: its
  // shape is still checked, its values are not (it need not be SPD).
  bool adaptation = true;

  // Actuator range per channel (e.g. +/-10 V of a DAC); +/-inf disables the clamp. It must hold 0,
  // the safe and disengaged output; in float each end is rounded inward.
  Vector<double, NAct> output_min;
  Vector<double, NAct> output_max;

  FaultOutput fault_output = FaultOutput::Zero;
  // Gradient adaptation on a clamped output would adapt to a force that was not applied.
  bool freeze_adaptation_when_saturated = true;
  // After an input fault, re-seat the manifold (sigma = 0), or the reference model (s = 0), on the
  // first good sample. (After a numeric fault both are always re-seated: their states are suspect.)
  bool reseat_after_fault = true;

  // Plausible range of each input, per DOF: a sample with |d_i| > max_relative_displacement(i) (m),
  // |geophone_i| > max_geophone_velocity(i) (m/s) or, for the model-reference law, |v0m_i| >
  // max_base_velocity(i) (m/s) is an input fault, exactly like NaN. Finite and > 0; empty (Dynamic
  // sizes) means the default on every DOF (see default_max_relative_displacement for why those
  // values). Set them from the ADC range over the sensor gain where it is known.
  Vector<double, NDof> max_relative_displacement = default_per_dof<NDof>(default_max_relative_displacement);
  Vector<double, NDof> max_geophone_velocity = default_per_dof<NDof>(default_max_geophone_velocity);
  Vector<double, NDof> max_base_velocity = default_per_dof<NDof>(default_max_base_velocity);

  // ---- robust adaptation (issue 10; README "Robust adaptation"). All off by default: the paper's
  // pure gradient law (12) exactly. Each is fixed-cost and allocation-free in step(). ----
  // Parameter projection (Lavretsky & Wise, adaptation.hpp): a-hat never leaves the set. Box:
  // projection_min < projection_max per parameter (p entries each). Ellipsoid: semi-axes
  // projection_radius (p entries, > 0) around nominal_estimates. a-hat(0) must lie in the set.
  Projection projection = Projection::None;
  Vector<double, NPar> projection_min = default_per_dof<NPar>(0.0);
  Vector<double, NPar> projection_max = default_per_dof<NPar>(0.0);
  Vector<double, NPar> projection_radius = default_per_dof<NPar>(0.0);
  // eps of the projection: the step's outward part is scaled down over the outer layer
  // 1/(1 + eps) <= q <= 1 of the set (q: the squared normalised distance), to 0 on its surface.
  double projection_tolerance = 0.1;
  // a0: the ellipsoid's centre and the leakage target (p entries; needed by Ellipsoid and leakage).
  Vector<double, NPar> nominal_estimates = default_per_dof<NPar>(0.0);
  // Continuous dead-zone on sigma-hat in the update only (m/s, >= 0; 0: off): eq. (12) adapts on
  // dz(s_i) = s_i - clamp(s_i, -dead_zone, dead_zone), zero inside the noise floor.
  double dead_zone = 0.0;
  // Leakage toward nominal_estimates: Sigma, -leakage_rate (a-hat - a0) with leakage_rate in 1/s;
  // E, -leakage_rate |sigma-hat| (a-hat - a0) with leakage_rate in 1/m.
  Leakage leakage = Leakage::None;
  double leakage_rate = 0.0;
  // Boundary layer of the friction signal (m/s, >= 0): sat(d'/phi) instead of sgn(d') (0: sgn, the
  // paper's), so that gap-sensor noise on d' near zero does not flip the friction term.
  double friction_boundary_layer = 0.0;

  // ---- sensor faults beyond NaN and range (issue 10; sensor_faults.hpp, README "Sensor faults").
  // All off by default. A detected fault is refused like an InputFault (safe output, every state
  // and a-hat held) with its own StepStatus; on recovery (reseat_after_fault) the front end and the
  // manifold or reference model are re-seated on the first good sample. ----
  // Clipping: |reading| >= clip_fraction x its full scale (max_relative_displacement,
  // max_geophone_velocity) for clip_samples samples in a row (0: off).
  int clip_samples = 0;
  double clip_fraction = 0.999;
  // Frozen: a reading bit-identical for frozen_samples samples in a row (0: off).
  int frozen_samples = 0;
  // Spike: a reading that moved from the last accepted one faster than its slew limit, per DOF:
  // |x_k - x_j| > slew (k - j) / fs (gap in m/s, geophone in m/s^2; 0: off for that DOF; empty
  // (Dynamic sizes): off).
  Vector<double, NDof> max_displacement_slew = default_per_dof<NDof>(0.0);
  Vector<double, NDof> max_geophone_slew = default_per_dof<NDof>(0.0);
  // Disconnected geophone: over each window of disconnect_samples samples (0: off), the geophone's
  // range (max - min) below disconnect_geophone_range (m/s) while the gap's range exceeds
  // disconnect_gap_range (m), on any DOF. Cleared by the first window in which the geophone moves.
  int disconnect_samples = 0;
  double disconnect_geophone_range = 0.0;
  double disconnect_gap_range = 0.0;
  // After this many faulted samples in a row (any fault) the law disengages itself (0: never):
  // StepCounters::trips counts it, and engage() arms it again.
  int disengage_after_faults = 0;
  // After a sensor fault, this many good samples (status Recovering) at the safe output with a-hat
  // held while the front end and the manifold settle on the readings again; then the law resumes,
  // seated (sigma = 0). 0: resume on the first good sample. Size it at ~3 time constants of the
  // slowest front-end filter (the corrected geophone: 3 / (2 pi zeta f) ~ 1.4 s at 0.5 Hz, 0.7):
  // a law resumed on filters still carrying the fault's transient can push the readings into
  // another fault at once, and cycle.
  int recovery_samples = 0;

  // The paper's gains per block of eq. (18): K, C, M, F.
  static constexpr double paper_block_gains[4] = {1e14, 1e10, 3e8, 1e3};

  // The paper's SDOF settings (section III) generalised to n DOF with B = I and the given layout:
  // 1.2 Hz / zeta 0.7 target, 5 Hz raw geophone corrected to 0.5 Hz / 0.7, k_d = 3000 I,
  // P = diag of (1e14, 1e10, 3e8, 1e3) per K, C, M, F block, a-hat(0) = 0, +/-10 V. Fixed sizes
  // must agree with n and the layout's parameter count.
  static ControllerConfig paper(Eigen::Index n = NDof == Dynamic ? 1 : NDof, const RegressorLayout& layout = {}) {
    ControllerConfig c;
    c.structure = layout;
    const Eigen::Index p = layout.parameter_count(static_cast<int>(n));
    const auto per_dof = [n](Vector<double, NDof>& v, double value) {
      fit_size(v, n, 1);
      v.setConstant(value);
    };
    per_dof(c.target_frequency_hz, 1.2);
    per_dof(c.target_damping, 0.7);
    per_dof(c.geophone_frequency_hz, 5.0);
    per_dof(c.geophone_damping, 0.7);
    per_dof(c.corrected_frequency_hz, 0.5);
    per_dof(c.corrected_damping, 0.7);
    fit_size(c.kd, n, n);
    c.kd = 3000.0 * Eigen::MatrixXd::Identity(n, n);
    fit_size(c.B, n, n);
    c.B = Eigen::MatrixXd::Identity(n, n);
    fit_size(c.P, p, p);
    c.P.setZero();
    Vector<double, NPar> diagonal;
    fit_size(diagonal, p, 1);
    block_gains(n, layout, paper_block_gains, diagonal);
    c.P.diagonal() = diagonal;
    fit_size(c.initial_estimates, p, 1);
    c.initial_estimates.setZero();
    fit_size(c.nominal_estimates, p, 1);  // a0 = a-hat(0), used only by the robust options
    c.nominal_estimates.setZero();
    fit_size(c.output_min, n, 1);
    c.output_min.setConstant(-10.0);
    fit_size(c.output_max, n, 1);
    c.output_max.setConstant(10.0);
    return c;
  }
};

using SdofConfig = ControllerConfig<1, 1, 4>;
using DynamicConfig = ControllerConfig<Dynamic, Dynamic, Dynamic>;

}  // namespace skyreach
