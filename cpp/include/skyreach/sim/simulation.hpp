// Closed-loop simulation of the paper's rig: plant (eq. 1), sensors, converters, computation delay
// and the controller, over a whole base-motion record, in C++. The controller is the model-reaching
// one (controller.hpp) or the model-reference baseline (model_reference.hpp), in double or float.
//
// Per control sample k (t_k = k / fs, fs = controller.sample_rate_hz):
//   1. sample the sensors at t_k: anti-aliasing filter outputs (or the raw sensors plus noise),
//      ADCs, back to SI units through the sensor gains;
//   2. engage the controller if k is the engage sample (the first with t_k >= engage_at);
//   3. controller.step(gap, geophone) -> u (volts, r channels); the model-reference controller also
//      reads the base velocity sensor (base_sensor.hpp);
//   4. delay line: the command applied over [t_k, t_k+1) is the one computed at t_{k - delay};
//      DAC;
//   5. integrate [t_k, t_k+1) with `substeps` RK4 steps, u held: the plant, the geophone (eq. 15),
//      both anti-aliasing filters and the ideal skyhook target (eq. 2) driven by the same base
//      motion, interpolated by cubic Hermite from its samples (hermite.hpp); sensor noise is drawn
//      per RK4 step and held.
// The record's row k holds the values at t_k (measurements, the controller's outputs of step k, the
// true states before the integration of [t_k, t_k+1)).
//
// The plant and the skyhook target start "moving with the base": x = xs = x0(0), x' = xs' = x0'(0),
// with the sensors' analog filters at the steady state of that uniform motion (the geophone reads 0).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SVD>

#include <memory>

#if defined(__unix__) || defined(__APPLE__)
#include <unistd.h>
#endif

#include "../controller.hpp"
#include "../model_reference.hpp"
#include "../sample_count.hpp"
#include "../status.hpp"
#include "analog_filter.hpp"
#include "base_sensor.hpp"
#include "converter.hpp"
#include "excitation.hpp"
#include "friction.hpp"
#include "hermite.hpp"
#include "plant.hpp"
#include "random.hpp"
#include "rk4.hpp"
#include "run_monitor.hpp"
#include "sensors.hpp"

namespace skyreach::sim {

namespace detail {

// The same error with its field prefixed, e.g. "kd" -> "controller.kd".
inline ConfigStatus prefixed(const ConfigStatus& s, const char* prefix) {
  if (s.ok()) return s;
  return ConfigStatus::error(s.code, (std::string(prefix) + s.field).c_str(), "%s", s.message);
}

// Physical memory of this machine (bytes); 16 GB where the platform does not say.
inline double physical_memory_bytes() {
#if defined(_SC_PHYS_PAGES) && defined(_SC_PAGE_SIZE)
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page > 0) return static_cast<double>(pages) * static_cast<double>(page);
#endif
  return 16e9;
}

// The controller drives every actuator of the plant and needs each DOF actuated independently
// (eq. 10's B+): checked on plant.B itself, so the error names the plant's key even where
// controller.B is left to default to it.
inline ConfigStatus check_plant_actuation(const PlantConfig& p) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(p.B);
  const Eigen::VectorXd sv = svd.singularValues();
  if (!(sv.size() == p.dofs() && sv(sv.size() - 1) > 1e-10 * sv(0)))
    return ConfigStatus::error(ConfigCode::NotFullRowRank, "plant.B",
                               "the actuators must move every DOF independently (B of full row rank %d), but its "
                               "smallest singular value is %g of the largest; add or re-place an actuator",
                               static_cast<int>(p.dofs()),
                               sv.size() > 0 && sv(0) > 0 ? sv(sv.size() - 1) / sv(0) : 0.0);
  return ConfigStatus::success();
}

// |largest pole| of w^2 / (s^2 + 2 zeta w s + w^2) (overdamped sections have a pole above w).
inline double section_rate(double omega, double zeta) {
  return zeta > 1.0 ? omega * (zeta + std::sqrt(zeta * zeta - 1.0)) : omega;
}

}  // namespace detail

struct SimulationConfig;
struct SimulationResult;

namespace detail {

// The closed loop sees its controller through this interface. The simulator is not a real-time
// path: one virtual call per control sample (against ~10 RK4 steps of the plant) lets the loop be
// compiled once for every law and precision.
class LoopController {
 public:
  virtual ~LoopController() = default;
  virtual void engage() = 0;
  virtual StepStatus step(const Eigen::VectorXd& relative_displacement, const Eigen::VectorXd& geophone,
                          const Eigen::VectorXd& base_velocity) = 0;
  virtual double output(Eigen::Index j) const = 0;
  // Writes row k of the controller's records (see SimulationResult).
  virtual void record(Eigen::Index k, SimulationResult& out) const = 0;
};

// Builds the controller cfg.law / cfg.precision asks for; errors name "controller.<field>".
ConfigStatus make_loop_controller(const SimulationConfig& cfg, std::unique_ptr<LoopController>& out);

}  // namespace detail

// Which controller closes the loop.
enum class ControlLaw : std::uint8_t {
  ModelReaching = 0,   // the paper's controller (controller.hpp)
  ModelReference = 1,  // the baseline of the paper's refs [14]-[16] (model_reference.hpp): reads the base sensor
};
// The controller's arithmetic (its configuration is always designed in double).
enum class Precision : std::uint8_t { Double = 0, Float = 1 };

inline const char* to_string(ControlLaw l) {
  return l == ControlLaw::ModelReaching ? "model_reaching" : "model_reference";
}
inline const char* to_string(Precision p) { return p == Precision::Double ? "double" : "float"; }
inline bool parse_control_law(const char* s, ControlLaw& out) {
  if (std::string(s) == "model_reaching") {
    out = ControlLaw::ModelReaching;
  } else if (std::string(s) == "model_reference") {
    out = ControlLaw::ModelReference;
  } else {
    return false;
  }
  return true;
}
inline bool parse_precision(const char* s, Precision& out) {
  if (std::string(s) == "double") {
    out = Precision::Double;
  } else if (std::string(s) == "float") {
    out = Precision::Float;
  } else {
    return false;
  }
  return true;
}

struct SimulationConfig {
  PlantConfig plant;
  SensorConfig sensors;
  ExcitationConfig excitation;
  DynamicConfig controller;  // controller.sample_rate_hz is the control rate
  ControlLaw law = ControlLaw::ModelReaching;
  Precision precision = Precision::Double;
  // Model-reference law only: Lambda / (2 pi) of its composite error s = e' + Lambda e, per DOF.
  Eigen::VectorXd tracking_bandwidth_hz = DynamicModelReferenceConfig::paper(1).tracking_bandwidth_hz;
  int substeps = 10;         // RK4 steps per control sample: 100 kHz at the paper's 10 kHz
  double duration = 25.0;    // s (ignored for a recorded excitation: the record sets the length)
  double engage_at = 5.0;    // s; < 0 or > duration: never engaged
  std::uint64_t seed = 1;

  // Upper bound on h w for the fastest analog dynamics: RK4 then damps a mode by less than
  // (h w)^6 / 144 ~ 1e-4 per step and shifts its phase by less than (h w)^5 / 120 ~ 3e-4 rad.
  static constexpr double max_step_rate_product = 0.5;
  static constexpr int max_substeps = 100000;
  // A guard against unit slips (e.g. a duration in ms): 1e8 samples of one DOF are ~15 GB of results.
  static constexpr double max_samples = 1e8;
  // What one run may cost, checked before anything is allocated: the integration work (control
  // samples x substeps x DOF; one such step costs ~0.12 us here, so 1e10 is ~20 minutes) ...
  static constexpr double max_integration_steps = 1e10;
  static constexpr double seconds_per_integration_step = 0.12e-6;  // for the estimate in the message
  // ... and the memory of the records (record_bytes()). 0: half of this machine's physical memory.
  double memory_limit_gb = 0.0;

  // The paper-10hz scenario (section III): SDOF, m = 1, 12 Hz, zeta 0.03, Coulomb 0.004 N, B = 1;
  // 10 Hz sine of 5 um plus ambient; 1.2 Hz / 0.7 skyhook, 5 Hz geophone corrected to 0.5 Hz,
  // k_d = 3000, P = diag(1e14, 1e10, 3e8, 1e3), a-hat(0) = 0; 16-bit ADCs behind 3 kHz filters,
  // 14-bit DAC, one sample of delay at 10 kHz; engaged at 5 s of 25 s.
  static SimulationConfig paper_10hz() {
    SimulationConfig c;
    c.plant = PlantConfig::sdof(1.0, 12.0, 0.03, 0.004);
    c.controller = DynamicConfig::paper(1);
    // Gains: the uncontrolled platform moves at ~1e-3 m/s at 10 Hz (3 x the base), which a 5e3
    // V/(m/s) geophone channel puts at ~5 V, half the ADC range; the gap sensor (+/-0.5 mm over
    // +/-10 V) keeps the engage transient (~0.1 mm) in range. Noise: an eddy-current gap sensor of
    // 1e-10 m/sqrt(Hz) and a geophone channel of 3e-10 (m/s)/sqrt(Hz), each comparable to its ADC's
    // quantisation noise (lsb / sqrt(6 fs)).
    c.sensors.geophone_gain = 5e3;
    c.sensors.gap_gain = 2e4;
    c.sensors.geophone_noise_density = 3e-10;
    c.sensors.gap_noise_density = 1e-10;
    c.sensors.delay_samples = 1;
    // The band-limited base sensor's noise (read only by the model-reference baseline): ten times
    // the geophone channel's.
    c.sensors.base_sensor_noise_density = 3e-9;
    c.excitation = ExcitationConfig{};  // 10 Hz, 5 um sine + 2e-8 m rms ambient (1-200 Hz)
    c.substeps = 10;
    c.duration = 25.0;
    c.engage_at = 5.0;
    c.seed = 1;
    return c;
  }

  double control_rate_hz() const { return controller.sample_rate_hz; }
  double integration_rate_hz() const { return controller.sample_rate_hz * substeps; }

  // Control samples of a generated record, t_k = k / fs < duration, in double: NaN, inf or any size
  // for unchecked numbers. validate() bounds it before samples() casts it.
  double sample_count() const { return first_sample_at_or_after(duration, controller.sample_rate_hz, 1e-6); }
  Eigen::Index samples() const {
    Eigen::Index n = 0;
    to_index(sample_count(), max_samples, n);  // 0 when out of range: validate() refuses those
    return n;
  }

  // Index of the engage sample (first k with t_k >= engage_at) in a record of total_samples lasting
  // record_duration seconds, or -1 if never engaged.
  Eigen::Index engage_sample(Eigen::Index total_samples, double record_duration) const {
    if (!(engage_at >= 0.0) || engage_at > record_duration) return -1;
    const Eigen::Index k =
        clamped_index(first_sample_at_or_after(engage_at, controller.sample_rate_hz, 1e-6), total_samples);
    return k < total_samples ? k : -1;
  }

  // Bytes of the records of a run of `samples` control samples (SimulationResult, every array).
  double record_bytes(double samples) const {
    const double n = static_cast<double>(plant.dofs()), r = static_cast<double>(plant.actuators());
    const double p = static_cast<double>(controller.structure.parameter_count(static_cast<int>(plant.dofs())));
    const double per_dof_arrays = 16.0 + (law == ControlLaw::ModelReference ? 2.0 : 0.0);  // N x n arrays
    const double per_sample = 8.0 * (1.0 + per_dof_arrays * n + 2.0 * r + p) + 2.0;   // + t, engaged, status
    return samples * per_sample;
  }

  // The memory a run's records may take (memory_limit_gb, or half the physical memory), in bytes.
  double memory_limit_bytes() const {
    if (memory_limit_gb > 0.0) return memory_limit_gb * 1e9;
    return 0.5 * detail::physical_memory_bytes();
  }

  // The control rate and the length of a generated record, in double before any cast: duration x fs
  // may be far beyond any integer (1e15 s, 1e308 Hz) or below one sample.
  ConfigStatus check_length() const {
    const double fs = controller.sample_rate_hz;
    ConfigStatus s = check_positive("controller.sample_rate_hz", fs, "the control rate (Hz)");
    if (!s) return s;
    if (fs > max_samples)
      return ConfigStatus::error(ConfigCode::InvalidRange, "controller.sample_rate_hz",
                                 "%g Hz would make even a 1 s run more than %g samples; the control rate is in Hz "
                                 "(the paper's is 10000)",
                                 fs, max_samples);
    s = check_positive("duration", duration, "the simulated time (s)");
    if (!s || excitation.kind == ExcitationKind::Recorded) return s;  // a record sets its own length
    const double count = sample_count();
    if (!(count <= max_samples))
      return ConfigStatus::error(ConfigCode::InvalidRange, "duration",
                                 "%g s at %g Hz (controller.sample_rate_hz) is %.3g samples, more than %g; shorten it or split the run", duration,
                                 fs, duration * fs, max_samples);
    if (!(count >= 2.0))
      return ConfigStatus::error(ConfigCode::InvalidRange, "duration",
                                 "%g s at %g Hz (controller.sample_rate_hz) is %.0f control samples; a run needs at least 2 (duration "
                                 ">= %g s)",
                                 duration, fs, std::fmax(count, 0.0), 2.0 / fs);
    return ConfigStatus::success();
  }

  // The work and memory bounds for a run of `samples` control samples (generated or recorded): the
  // error names the key to change and says by how much.
  ConfigStatus check_cost(double samples) const {
    const double fs = controller.sample_rate_hz, n = static_cast<double>(plant.dofs());
    const double steps = samples * static_cast<double>(substeps) * n;
    if (!(steps <= max_integration_steps)) {
      const bool blame_substeps = samples * 10.0 * n <= max_integration_steps && substeps > 10;
      return ConfigStatus::error(
          ConfigCode::InvalidRange, blame_substeps ? "substeps" : "duration",
          "%.6g samples at %g Hz x %d substeps x %g DOF is %.3g integration steps (about %.0f min), more than "
          "the %.0e one run may take; %s",
          samples, fs, substeps, n, steps, steps * seconds_per_integration_step / 60.0, max_integration_steps,
          blame_substeps ? "lower simulation.substeps (10 gives 100 kHz at 10 kHz)"
                         : "shorten simulation.duration (or the recorded motion), or split the run");
    }
    const double bytes = record_bytes(samples), limit = memory_limit_bytes();
    if (!(bytes <= limit))
      return ConfigStatus::error(
          ConfigCode::InvalidRange, "duration",
          "the records of %.6g samples (%.0f bytes a sample for %d DOF, %d actuators) need %.3g GB, more than the "
          "%.3g GB limit (%s); shorten simulation.duration or split the run%s",
          samples, record_bytes(1.0), static_cast<int>(plant.dofs()), static_cast<int>(plant.actuators()),
          bytes / 1e9, limit / 1e9,
          memory_limit_gb > 0.0 ? "simulation.memory_limit_gb" : "half this machine's memory",
          memory_limit_gb > 0.0 ? "" : ", or raise simulation.memory_limit_gb if the machine has room");
    return ConfigStatus::success();
  }

  // Every field, named with its dotted path ("plant.M", "sensors.adc_bits", "controller.kd",
  // "substeps", ...). Recorded base-motion arrays are checked by run().
  ConfigStatus validate() const {
    ConfigStatus s = plant.validate();
    if (!s) return s;
    const Eigen::Index n = plant.dofs(), r = plant.actuators();
    s = detail::check_plant_actuation(plant);
    if (!s) return s;
    if (controller.target_frequency_hz.size() != n)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "controller.target_frequency_hz",
                                 "has %d entries but the plant has %d DOF; the controller needs one target per DOF "
                                 "(DynamicConfig::paper(n))",
                                 static_cast<int>(controller.target_frequency_hz.size()), static_cast<int>(n));
    if (controller.B.rows() != n || controller.B.cols() != r)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "controller.B",
                                 "is (%d, %d) but the plant is %d DOF x %d actuators (plant.B); the controller "
                                 "drives every actuator of the plant",
                                 static_cast<int>(controller.B.rows()), static_cast<int>(controller.B.cols()),
                                 static_cast<int>(n), static_cast<int>(r));
    if (law != ControlLaw::ModelReaching && law != ControlLaw::ModelReference)
      return ConfigStatus::error(ConfigCode::InvalidOption, "law", "must be 'model_reaching' or 'model_reference'");
    if (precision != Precision::Double && precision != Precision::Float)
      return ConfigStatus::error(ConfigCode::InvalidOption, "precision", "must be 'double' or 'float'");
    if (law == ControlLaw::ModelReference && tracking_bandwidth_hz.size() != n)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "controller.tracking_bandwidth_hz",
                                 "has %d entries but the plant has %d DOF; the model-reference law needs one per DOF",
                                 static_cast<int>(tracking_bandwidth_hz.size()), static_cast<int>(n));
    s = check_length();  // before anything is designed at the control rate
    if (!s) return s;
    s = sensors.validate();  // before the controller: its input ranges come from the sensors
    if (!s) return s;
    {
      std::unique_ptr<detail::LoopController> probe;
      s = detail::make_loop_controller(*this, probe);
      if (!s) return s;
    }
    const double fs = controller.sample_rate_hz;
    s = excitation.validate(n, fs);
    if (!s) return s;
    if (substeps < 1 || substeps > max_substeps)
      return ConfigStatus::error(ConfigCode::InvalidRange, "substeps",
                                 "RK4 steps per control sample must be 1..%d (10 gives 100 kHz at 10 kHz), got %d",
                                 max_substeps, substeps);
    if (std::isnan(memory_limit_gb) || memory_limit_gb < 0.0)
      return ConfigStatus::error(ConfigCode::InvalidRange, "memory_limit_gb",
                                 "must be a number of GB > 0, or 0 for half this machine's memory; got %g",
                                 memory_limit_gb);
    if (excitation.kind != ExcitationKind::Recorded) {
      s = check_cost(sample_count());
      if (!s) return s;
    }
    if (std::isnan(engage_at))
      return ConfigStatus::error(ConfigCode::NotFinite, "engage_at",
                                 "must be a number (s); use a negative value to never engage");

    // The integrator must resolve the fastest analog dynamics.
    const double h = 1.0 / (fs * substeps);
    Plant p;
    p.configure(plant);
    const char* what = nullptr;
    double rate = p.fastest_rate(&what);
    auto consider = [&](double w, const char* why) {
      if (w > rate) {
        rate = w;
        what = why;
      }
    };
    if (sensors.anti_aliasing)
      consider(detail::section_rate(2.0 * pi * sensors.anti_aliasing_hz, sensors.anti_aliasing_damping),
               "the anti-aliasing filter (sensors.anti_aliasing_hz)");
    consider(detail::section_rate(2.0 * pi * sensors.geophone_frequency_hz, sensors.geophone_damping),
             "the geophone (sensors.geophone_frequency_hz)");
    for (Eigen::Index i = 0; i < n; ++i)
      consider(detail::section_rate(2.0 * pi * controller.target_frequency_hz(i), controller.target_damping(i)),
               "the skyhook target (controller.target_frequency_hz)");
    if (rate * h > max_step_rate_product) {
      const double need = std::ceil(rate / (max_step_rate_product * fs));
      if (need <= max_substeps)
        return ConfigStatus::error(ConfigCode::SampleRateTooLow, "substeps",
                                   "the RK4 step h = 1/(%g Hz x %d) is too coarse for %s: %g 1/s x h = %.3g > %g; use "
                                   "substeps >= %.0f",
                                   fs, substeps, what, rate, rate * h, max_step_rate_product, need);
      // No substep count resolves it: the value behind it is what to change. `what` names its key
      // in parentheses, "... (plant.K, plant.M)".
      const std::string text(what);
      const std::size_t open = text.find('('), close = text.find_first_of(",)", open);
      const std::string key = open == std::string::npos ? "substeps" : text.substr(open + 1, close - open - 1);
      return ConfigStatus::error(ConfigCode::InvalidRange, key.c_str(),
                                 "%s is %g 1/s, too fast to integrate at %g Hz even with the most substeps (%d, which "
                                 "resolve up to %g 1/s); check its value and units",
                                 what, rate, fs, max_substeps, max_step_rate_product * fs * max_substeps);
    }
    return ConfigStatus::success();
  }
};

// Everything recorded, one row per control sample k at t_k = k / fs.
struct SimulationResult {
  Eigen::VectorXd t;                               // N, s
  Eigen::MatrixXd base_displacement;               // N x n, x0 (m)
  Eigen::MatrixXd base_velocity;                   // N x n, x0' (m/s)
  Eigen::MatrixXd platform_displacement;           // N x n, x (m), true
  Eigen::MatrixXd platform_velocity;               // N x n, x' (m/s), true
  Eigen::MatrixXd measured_velocity;               // N x n, raw geophone after the ADC (m/s)
  Eigen::MatrixXd corrected_velocity;              // N x n, v-hat (m/s)
  Eigen::MatrixXd relative_displacement;           // N x n, x - x0 (m), true
  Eigen::MatrixXd measured_relative_displacement;  // N x n, gap sensor after the ADC (m)
  Eigen::MatrixXd sigma;                           // N x n, sigma-hat (eq. 16)
  Eigen::MatrixXd control;                         // N x r, controller output u (V), before the delay
  Eigen::MatrixXd applied_control;                 // N x r, DAC output applied over [t_k, t_k+1) (V)
  Eigen::MatrixXd params;                          // N x p, a-hat after step k
  std::vector<std::string> param_names;            // p
  Eigen::VectorXd true_params;                     // p, the plant's K, C, M, F in the controller's layout
  Eigen::MatrixXd target_displacement;             // N x n, ideal skyhook xs (m)
  Eigen::MatrixXd target_velocity;                 // N x n, ideal skyhook xs' (m/s)
  Eigen::MatrixXd measured_base_velocity;          // N x n, the base sensor's reading (m/s)
  // The regressor's signals of eq. (5) after step k (regressor.hpp), updated while engaged: d, d',
  // the mass signal (model-reaching: C-bar z - K-bar d; model-reference: x_r'') and sgn(d').
  Eigen::MatrixXd regressor_displacement;          // N x n
  Eigen::MatrixXd regressor_relative_velocity;     // N x n
  Eigen::MatrixXd regressor_mass_signal;           // N x n
  Eigen::MatrixXd regressor_friction_signal;       // N x n
  // Model-reference law only (0 x n otherwise): its reference model, d_m = x_m - x0 and x_m'.
  Eigen::MatrixXd reference_displacement;          // N x n
  Eigen::MatrixXd reference_velocity;              // N x n
  Eigen::Matrix<bool, Eigen::Dynamic, 1> engaged;  // N
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> status;  // N, StepStatus
  Eigen::Index engage_index = -1;                  // first engaged sample, -1 if never
  // Rows [0, completed_samples) are simulated: all of them unless a RunMonitor stopped the run.
  Eigen::Index completed_samples = 0;
  bool interrupted = false;
};

namespace detail {

// The sample loop of run() (steps 1-5 of the header comment) for NC DOF (NC = -1: any) and a plant
// with (Lugre) or without bristle states. The result arrays are already sized; the base motion is in
// out.base_displacement / out.base_velocity.
template <int NC, bool Lugre>
void closed_loop(const SimulationConfig& cfg, LoopController& ctl, const Plant& plant, Eigen::Index k_engage,
                 SimulationResult& out, RunMonitor* monitor) {
  const Eigen::Index n = plant.dofs(), r = plant.actuators(), N = out.base_displacement.rows();
  const double fs = cfg.controller.sample_rate_hz;
  const int S = cfg.substeps;
  const double T = 1.0 / fs, h = T / S;
  const SensorConfig& sc = cfg.sensors;
  const AnalogGeophone geophone = sc.geophone();
  const AnalogLowpass2 aa = sc.anti_aliasing_filter();
  const bool use_aa = sc.anti_aliasing;
  const Converter adc = sc.adc(), dac = sc.dac();
  const Eigen::MatrixXd& X0 = out.base_displacement;
  const Eigen::MatrixXd& V0 = out.base_velocity;

  // ---- continuous state: plant, geophone, anti-aliasing (gap, geophone), target, bristles ----
  const std::size_t nn = NC > 0 ? static_cast<std::size_t>(NC) : static_cast<std::size_t>(n);
  enum Block : std::size_t { X = 0, V, GP, GQ, AGP, AGQ, AVP, AVQ, TX, TV, Z, Blocks };
  constexpr std::size_t blocks = Lugre ? Blocks : Z;
  constexpr int state_size = NC > 0 ? static_cast<int>(blocks) * NC : -1;
  auto off = [nn](Block b) { return static_cast<std::size_t>(b) * nn; };
  std::vector<double> y(blocks * nn, 0.0);
  for (std::size_t i = 0; i < nn; ++i) {
    const Eigen::Index ii = static_cast<Eigen::Index>(i);
    y[off(X) + i] = y[off(TX) + i] = X0(0, ii);
    y[off(V) + i] = y[off(TV) + i] = V0(0, ii);
    y[off(GP) + i] = V0(0, ii);  // geophone core at the steady state of a constant velocity: reads 0
  }
  Rk4Workspace ws;
  ws.resize(y.size());

  std::vector<double> kbar(nn), cbar(nn);
  for (std::size_t i = 0; i < nn; ++i) {
    const SkyhookTarget tg = SkyhookTarget::from_hz(cfg.controller.target_frequency_hz(static_cast<Eigen::Index>(i)),
                                                    cfg.controller.target_damping(static_cast<Eigen::Index>(i)));
    kbar[i] = tg.kbar();
    cbar[i] = tg.cbar();
  }

  // Sensor noise, one stream per channel, drawn per RK4 step and held (see sensors.hpp).
  const double gap_sd = sc.gap_noise_density / std::sqrt(2.0 * h);
  const double geo_sd = sc.geophone_noise_density / std::sqrt(2.0 * h);
  std::vector<NormalSource> gap_rng, geo_rng;
  for (std::size_t i = 0; i < nn; ++i) {
    gap_rng.emplace_back(stream_seed(cfg.seed, streams::gap_noise + i));
    geo_rng.emplace_back(stream_seed(cfg.seed, streams::geophone_noise + i));
  }
  std::vector<double> gap_noise(nn, 0.0), geo_noise(nn, 0.0);
  auto draw_noise = [&] {
    if (gap_sd > 0.0)
      for (std::size_t i = 0; i < nn; ++i) gap_noise[i] = gap_sd * gap_rng[i].normal();
    if (geo_sd > 0.0)
      for (std::size_t i = 0; i < nn; ++i) geo_noise[i] = geo_sd * geo_rng[i].normal();
  };

  // Base motion tabulated at the RK4 stage times of one control interval: tau = m / (2 S).
  const std::size_t points = static_cast<std::size_t>(2 * S + 1);
  std::vector<double> bx(points * nn), bv(points * nn);
  std::vector<HermiteSegment> seg(nn);

  // Delay line (ring of delay + 1 commands) and the held, converted command.
  const std::size_t ring = static_cast<std::size_t>(sc.delay_samples) + 1;
  std::vector<double> delay_line(ring * static_cast<std::size_t>(r), 0.0);
  std::vector<double> u_applied(static_cast<std::size_t>(r), 0.0), au(nn, 0.0);

  Eigen::VectorXd d_meas(n), g_meas(n), b_meas(n);
  const double inv_gap_gain = 1.0 / sc.gap_gain, inv_geo_gain = 1.0 / sc.geophone_gain;
  std::size_t base_index = 0;  // tabulated point of the current RK4 stage 0

  auto rhs = [&](int stage, double, const double* yy, double* dy) {
    static constexpr std::size_t stage_offset[4] = {0, 1, 1, 2};
    const std::size_t m = base_index + stage_offset[stage];
    const double* x0 = &bx[m * nn];
    const double* v0 = &bv[m * nn];
    plant.template derivative<NC, Lugre>(yy + off(X), yy + off(V), Lugre ? yy + off(Z) : nullptr, x0, v0, au.data(), dy + off(V),
                                        Lugre ? dy + off(Z) : nullptr);
    for (std::size_t i = 0; i < nn; ++i) {
      const double v = yy[off(V) + i];
      dy[off(X) + i] = v;
      const double gp = yy[off(GP) + i], gq = yy[off(GQ) + i];
      geophone.derivative(gp, gq, v, dy[off(GP) + i], dy[off(GQ) + i]);
      if (use_aa) {
        aa.derivative(yy[off(AGP) + i], yy[off(AGQ) + i], yy[off(X) + i] - x0[i] + gap_noise[i], dy[off(AGP) + i],
                      dy[off(AGQ) + i]);
        aa.derivative(yy[off(AVP) + i], yy[off(AVQ) + i], geophone.output(v, gp, gq) + geo_noise[i],
                      dy[off(AVP) + i], dy[off(AVQ) + i]);
      } else {
        dy[off(AGP) + i] = dy[off(AGQ) + i] = dy[off(AVP) + i] = dy[off(AVQ) + i] = 0.0;
      }
      dy[off(TX) + i] = yy[off(TV) + i];
      dy[off(TV) + i] = -cbar[i] * yy[off(TV) + i] - kbar[i] * (yy[off(TX) + i] - x0[i]);
    }
  };

  for (Eigen::Index k = 0; k < N; ++k) {
    if (stop_requested(monitor, k, N)) {
      out.completed_samples = k;
      out.interrupted = true;
      return;
    }
    draw_noise();  // held over the first RK4 step of [t_k, t_k+1); seen by an unfiltered ADC at t_k

    // 1. Sensors at t_k.
    for (std::size_t i = 0; i < nn; ++i) {
      const Eigen::Index ii = static_cast<Eigen::Index>(i);
      const double x = y[off(X) + i], v = y[off(V) + i];
      const double gap_true = x - X0(k, ii);
      const double gap_analog = use_aa ? y[off(AGP) + i] : gap_true + gap_noise[i];
      const double geo_analog =
          use_aa ? y[off(AVP) + i] : geophone.output(v, y[off(GP) + i], y[off(GQ) + i]) + geo_noise[i];
      d_meas(ii) = adc(sc.gap_gain * gap_analog) * inv_gap_gain;
      g_meas(ii) = adc(sc.geophone_gain * geo_analog) * inv_geo_gain;
      out.platform_displacement(k, ii) = x;
      out.platform_velocity(k, ii) = v;
      out.relative_displacement(k, ii) = gap_true;
      out.target_displacement(k, ii) = y[off(TX) + i];
      out.target_velocity(k, ii) = y[off(TV) + i];
    }

    // 2-3. Engage, control.
    if (k == k_engage) ctl.engage();
    b_meas = out.measured_base_velocity.row(k).transpose();
    const StepStatus st = ctl.step(d_meas, g_meas, b_meas);
    out.t(k) = static_cast<double>(k) * T;
    out.measured_velocity.row(k) = g_meas.transpose();
    out.measured_relative_displacement.row(k) = d_meas.transpose();
    ctl.record(k, out);
    out.status(k) = static_cast<std::uint8_t>(st);

    // 4. Delay line and DAC.
    const std::size_t rr = static_cast<std::size_t>(r);
    const std::size_t slot = static_cast<std::size_t>(k) % ring;
    const std::size_t due = (slot + 1) % ring;  // written delay_samples steps ago (zeros before the start)
    for (std::size_t j = 0; j < rr; ++j) delay_line[slot * rr + j] = ctl.output(static_cast<Eigen::Index>(j));
    for (std::size_t j = 0; j < rr; ++j) {
      u_applied[j] = dac(delay_line[due * rr + j]);
      out.applied_control(k, static_cast<Eigen::Index>(j)) = u_applied[j];
    }
    if (k + 1 == N) {
      out.completed_samples = N;
      break;
    }

    // 5. Integrate [t_k, t_k+1) with u held.
    plant.actuator_acceleration(u_applied.data(), au.data());
    for (std::size_t i = 0; i < nn; ++i) {
      const Eigen::Index ii = static_cast<Eigen::Index>(i);
      seg[i].fit(X0(k, ii), V0(k, ii), X0(k + 1, ii), V0(k + 1, ii), T);
    }
    for (std::size_t m = 0; m < points; ++m) {
      const double tau = static_cast<double>(m) / static_cast<double>(2 * S);
      for (std::size_t i = 0; i < nn; ++i) {
        bx[m * nn + i] = seg[i].position(tau);
        bv[m * nn + i] = seg[i].velocity(tau);
      }
    }
    const double t0 = static_cast<double>(k) * T;
    for (int j = 0; j < S; ++j) {
      if (j > 0) draw_noise();
      base_index = static_cast<std::size_t>(2 * j);
      rk4_step<state_size>(rhs, t0 + j * h, h, y.data(), ws);
    }
  }
}


// A controller of either law and precision behind LoopController. The model-reaching law ignores
// the base sensor.
template <class Ctl, bool ReadsBase>
class LoopControllerOf final : public LoopController {
 public:
  using Scalar = typename std::decay_t<decltype(std::declval<Ctl>().output())>::Scalar;

  template <class Config>
  ConfigStatus configure(const Config& c) {
    return ctl_.configure(c);
  }
  void engage() override { ctl_.engage(); }
  StepStatus step(const Eigen::VectorXd& d, const Eigen::VectorXd& g, const Eigen::VectorXd& b) override {
    if constexpr (ReadsBase)
      return ctl_.step(d, g, b);
    else
      return ctl_.step(d, g);
  }
  double output(Eigen::Index j) const override { return static_cast<double>(ctl_.output()(j)); }
  void record(Eigen::Index k, SimulationResult& out) const override {
    out.corrected_velocity.row(k) = ctl_.corrected_velocity().transpose().template cast<double>();
    out.sigma.row(k) = ctl_.sigma().transpose().template cast<double>();
    out.control.row(k) = ctl_.output().transpose().template cast<double>();
    out.params.row(k) = ctl_.estimates().transpose().template cast<double>();
    out.engaged(k) = ctl_.engaged();
    const auto& y = ctl_.regressor_signals();
    out.regressor_displacement.row(k) = y.displacement.transpose().template cast<double>();
    out.regressor_relative_velocity.row(k) = y.relative_velocity.transpose().template cast<double>();
    out.regressor_mass_signal.row(k) = y.mass_signal.transpose().template cast<double>();
    out.regressor_friction_signal.row(k) = y.friction_signal.transpose().template cast<double>();
    if constexpr (ReadsBase) {
      out.reference_displacement.row(k) = ctl_.reference_displacement().transpose().template cast<double>();
      out.reference_velocity.row(k) = ctl_.reference_velocity().transpose().template cast<double>();
    }
  }

 private:
  Ctl ctl_;
};

// "law.kd" (the model-reference config's nesting) -> "controller.kd"; "tracking_bandwidth_hz" ->
// "controller.tracking_bandwidth_hz": the scenario's names.
inline ConfigStatus controller_error(const ConfigStatus& s) {
  if (s.ok()) return s;
  const std::string field(s.field);
  const std::string bare = field.rfind("law.", 0) == 0 ? field.substr(4) : field;
  return ConfigStatus::error(s.code, ("controller." + bare).c_str(), "%s", s.message);
}

// The controller's configuration with the plausible input ranges that the scenario leaves unset
// (empty) taken from the rig: what the ADC can deliver through each sensor's gain, range / gain.
// Rounding of the sample's conversion back to SI units is absorbed by a 1e-6 margin, so a clipped
// ADC reading is still in range (the ADC itself clamps there).
inline DynamicConfig with_sensor_ranges(const SimulationConfig& cfg) {
  DynamicConfig c = cfg.controller;
  const Eigen::Index n = cfg.plant.dofs();
  const SensorConfig& sc = cfg.sensors;
  const double margin = 1.0 + 1e-6;
  if (c.max_relative_displacement.size() == 0)
    c.max_relative_displacement = Eigen::VectorXd::Constant(n, margin * sc.adc_range / sc.gap_gain);
  if (c.max_geophone_velocity.size() == 0)
    c.max_geophone_velocity = Eigen::VectorXd::Constant(n, margin * sc.adc_range / sc.geophone_gain);
  if (c.max_base_velocity.size() == 0 && sc.base_sensor == BaseSensorKind::BandLimited)
    c.max_base_velocity = Eigen::VectorXd::Constant(n, margin * sc.adc_range / sc.base_sensor_gain);
  return c;
}

template <class Ctl, bool ReadsBase>
ConfigStatus make_loop_controller_of(const SimulationConfig& cfg, std::unique_ptr<LoopController>& out) {
  auto ctl = std::make_unique<LoopControllerOf<Ctl, ReadsBase>>();
  ConfigStatus s;
  if constexpr (ReadsBase) {
    DynamicModelReferenceConfig mc;
    mc.law = with_sensor_ranges(cfg);
    mc.tracking_bandwidth_hz = cfg.tracking_bandwidth_hz;
    s = ctl->configure(mc);
  } else {
    s = ctl->configure(with_sensor_ranges(cfg));
  }
  if (!s) return controller_error(s);
  out = std::move(ctl);
  return s;
}

inline ConfigStatus make_loop_controller(const SimulationConfig& cfg, std::unique_ptr<LoopController>& out) {
  out.reset();
  const bool f = cfg.precision == Precision::Float;
  if (cfg.law == ControlLaw::ModelReference)
    return f ? make_loop_controller_of<ModelReferenceController<float, Dynamic, Dynamic, Dynamic>, true>(cfg, out)
             : make_loop_controller_of<DynamicModelReferenceController, true>(cfg, out);
  return f ? make_loop_controller_of<Controller<float, Dynamic, Dynamic, Dynamic>, false>(cfg, out)
           : make_loop_controller_of<DynamicController, false>(cfg, out);
}

template <int NC>
void closed_loop_for(bool lugre, const SimulationConfig& cfg, LoopController& ctl, const Plant& plant,
                     Eigen::Index k_engage, SimulationResult& out, RunMonitor* monitor) {
  if (lugre)
    closed_loop<NC, true>(cfg, ctl, plant, k_engage, out, monitor);
  else
    closed_loop<NC, false>(cfg, ctl, plant, k_engage, out, monitor);
}

}  // namespace detail

// Runs the closed loop over the whole record. For excitation.kind = recorded, pass the base
// displacement (samples x n, or samples x 1 spread by excitation.direction) sampled at the control
// rate, and optionally its velocity (else derived by cubic spline). Returns the first refused field;
// `out` is then left empty. A `monitor` is asked every RunMonitor::interval samples whether to go on;
// when it says stop, run() returns at once with out.interrupted set and out.completed_samples the
// rows that were simulated (the rest are unset).
inline ConfigStatus run(const SimulationConfig& cfg, SimulationResult& out,
                        const Eigen::MatrixXd* base_displacement = nullptr,
                        const Eigen::MatrixXd* base_velocity = nullptr, RunMonitor* monitor = nullptr) {
  out = SimulationResult{};
  ConfigStatus s = cfg.validate();
  if (!s) return s;
  if (cfg.excitation.kind != ExcitationKind::Recorded && (base_displacement || base_velocity))
    return ConfigStatus::error(ConfigCode::InvalidOption, base_displacement ? "base_displacement" : "base_velocity",
                               "a recorded base motion was given but excitation.kind is '%s'; set excitation.kind = "
                               "'recorded' to use it",
                               to_string(cfg.excitation.kind));
  if (cfg.excitation.kind == ExcitationKind::Recorded && base_displacement == nullptr && base_velocity != nullptr)
    return ConfigStatus::error(ConfigCode::SizeMismatch, "base_displacement",
                               "base_velocity was given without base_displacement; the displacement is required");

  // ---- components ----
  std::unique_ptr<detail::LoopController> ctl;
  s = detail::make_loop_controller(cfg, ctl);
  if (!s) return s;
  Plant plant;
  s = plant.configure(cfg.plant);
  if (!s) return s;
  // The parameter names and the plant's true values in the controller's layout.
  Regressor<double, Dynamic, Dynamic> layout;
  s = detail::prefixed(layout.configure(plant.dofs(), cfg.controller.structure), "controller.");
  if (!s) return s;
  const Eigen::Index n = plant.dofs(), r = plant.actuators(), p = layout.parameters();
  const double fs = cfg.controller.sample_rate_hz;
  const bool lugre = plant.has_bristle_state();

  // A recorded motion sets the length: its cost is checked here, before anything is sized by it
  // (validate() checked a generated one).
  if (cfg.excitation.kind == ExcitationKind::Recorded && base_displacement != nullptr) {
    s = cfg.check_cost(static_cast<double>(base_displacement->rows()));
    if (!s) return s;
  }

  // ---- base motion, generated straight into the result ----
  s = generate_base_motion(cfg.excitation, n, fs, cfg.samples(), cfg.seed, base_displacement, base_velocity,
                           out.base_displacement, out.base_velocity, monitor);
  if (!s) return s;
  if (monitor != nullptr && monitor->stopped()) {
    out.interrupted = true;
    return ConfigStatus::success();
  }
  const Eigen::Index N = out.base_displacement.rows();

  // ---- result arrays, allocated once ----
  out.t.resize(N);
  for (Eigen::MatrixXd* m : {&out.platform_displacement, &out.platform_velocity, &out.measured_velocity,
                             &out.corrected_velocity, &out.relative_displacement,
                             &out.measured_relative_displacement, &out.sigma, &out.target_displacement,
                             &out.target_velocity, &out.regressor_displacement, &out.regressor_relative_velocity,
                             &out.regressor_mass_signal, &out.regressor_friction_signal})
    m->resize(N, n);
  const Eigen::Index reference_rows = cfg.law == ControlLaw::ModelReference ? N : 0;
  out.reference_displacement.resize(reference_rows, n);
  out.reference_velocity.resize(reference_rows, n);
  if (!measure_base_velocity(cfg.sensors, out.base_displacement, out.base_velocity, fs, cfg.substeps, cfg.seed,
                             out.measured_base_velocity, monitor)) {
    out.interrupted = true;
    return ConfigStatus::success();
  }
  out.control.resize(N, r);
  out.applied_control.resize(N, r);
  out.params.resize(N, p);
  out.engaged.resize(N);
  out.status.resize(N);
  out.param_names.clear();
  char name[32];
  for (Eigen::Index j = 0; j < p; ++j) {
    layout.parameter_name(j, name, sizeof name);
    out.param_names.emplace_back(name);
  }
  out.true_params.resize(p);
  layout.pack(cfg.plant.K, cfg.plant.C, cfg.plant.M, cfg.plant.friction, out.true_params);
  // A record sets the duration: engage_at beyond its end means never.
  const Eigen::Index k_engage = cfg.engage_sample(N, cfg.excitation.kind == ExcitationKind::Recorded
                                                         ? static_cast<double>(N) / fs
                                                         : cfg.duration);
  out.engage_index = k_engage;

  switch (n) {  // compile-time DOF counts for the common sizes: the inner loop unrolls
    case 1: detail::closed_loop_for<1>(lugre, cfg, *ctl, plant, k_engage, out, monitor); break;
    case 2: detail::closed_loop_for<2>(lugre, cfg, *ctl, plant, k_engage, out, monitor); break;
    case 3: detail::closed_loop_for<3>(lugre, cfg, *ctl, plant, k_engage, out, monitor); break;
    default: detail::closed_loop_for<-1>(lugre, cfg, *ctl, plant, k_engage, out, monitor); break;
  }
  return ConfigStatus::success();
}

}  // namespace skyreach::sim
