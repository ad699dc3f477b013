// Closed-loop simulation of the paper's rig: the rig (rig.hpp: plant of eq. 1, sensors,
// converters, computation delay, ideal skyhook target, base sensor) and the controller, over a
// base motion generated as the loop runs (base_motion.hpp), in C++. The controller is the
// model-reaching one (controller.hpp) or the model-reference baseline (model_reference.hpp), in
// double or float.
//
// Per control sample k (t_k = k / fs, fs = controller.sample_rate_hz):
//   1. the rig samples its sensors at t_k (Rig::sense);
//   2. engage the controller if k is the engage sample (the first with t_k >= engage_at);
//   3. controller.step(gap, geophone) -> u (volts, r channels); the model-reference controller also
//      reads the base velocity sensor;
//   4. the delay line and the DAC (Rig::actuate): the command applied over [t_k, t_k+1) is the one
//      computed at t_{k - delay};
//   5. the rig integrates [t_k, t_k+1) with u held (Rig::advance): exactly by default, or with
//      `substeps` RK4 steps (integrator = rk4).
// Row k of the record holds the values at t_k (measurements, the controller's outputs of step k,
// the true states before the integration of [t_k, t_k+1)); with record_every = m only rows
// k = 0, m, 2m, ... are kept, and `record` selects the channels (record.hpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include <memory>

#if defined(__unix__) || defined(__APPLE__)
#include <unistd.h>
#endif

#include "../controller.hpp"
#include "../model_reference.hpp"
#include "../sample_count.hpp"
#include "../status.hpp"
#include "analog_filter.hpp"
#include "converter.hpp"
#include "excitation.hpp"
#include "faults.hpp"
#include "friction.hpp"
#include "hermite.hpp"
#include "linkage.hpp"
#include "plant.hpp"
#include "random.hpp"
#include "base_motion.hpp"
#include "record.hpp"
#include "rig.hpp"
#include "rk4.hpp"
#include "run_monitor.hpp"
#include "sensors.hpp"

namespace skyreach::sim {

namespace detail {

// The fields SimulationConfig holds itself are named bare where they are checked ("substeps"); a
// scenario keeps them in its [simulation] section, law and precision in [controller]. This names
// them as the scenario does, through the one prefixing rule (status.hpp), so that C++ and Python
// report the same key; every other field is already named by its section ("plant.M").
inline ConfigStatus scenario_named(const ConfigStatus& s) noexcept {
  static constexpr const char* simulation_section[] = {"duration",     "engage_at",  "substeps",
                                                       "seed",         "integrator", "memory_limit_gb",
                                                       "record_every", "record",     "record_dtype"};
  static constexpr const char* controller_section[] = {"law", "precision"};
  if (s.ok()) return s;
  for (const char* f : simulation_section)
    if (std::strcmp(s.field, f) == 0) return with_field_prefix(s, "simulation.");
  for (const char* f : controller_section)
    if (std::strcmp(s.field, f) == 0) return with_field_prefix(s, "controller.");
  return s;
}

// Physical memory of this machine (bytes); 16 GB where the platform does not say.
inline double physical_memory_bytes() {
#if defined(_SC_PHYS_PAGES) && defined(_SC_PAGE_SIZE)
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page > 0) return static_cast<double>(pages) * static_cast<double>(page);
#endif
  return 16e9;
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
  // Writes the controller's channels of a recorded row (record.hpp).
  virtual void record(const RecordLayout& layout, double* row) const = 0;
};

// Builds the controller cfg.law / cfg.precision asks for; errors name "controller.<field>".
SKYREACH_SIM_LINKAGE ConfigStatus make_loop_controller(const SimulationConfig& cfg,
                                                       std::unique_ptr<LoopController>& out);
// The same for each precision (loop_controller_impl.hpp).
SKYREACH_SIM_LINKAGE ConfigStatus make_loop_controller_double(const SimulationConfig& cfg,
                                                              std::unique_ptr<LoopController>& out);
SKYREACH_SIM_LINKAGE ConfigStatus make_loop_controller_float(const SimulationConfig& cfg,
                                                             std::unique_ptr<LoopController>& out);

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
  Integrator integrator = Integrator::Exact;  // rig.hpp: "exact" (default) or the "rk4" reference
  int substeps = 10;                          // RK4 steps per control sample (rk4; exact: the samples it sub-steps)
  double duration = 25.0;                     // s (ignored for a recorded excitation: the record sets the length)
  double engage_at = 5.0;                     // s; < 0 or > duration: never engaged
  std::uint64_t seed = 1;

  // Upper bound on h w for the fastest analog dynamics: RK4 then damps a mode by less than
  // (h w)^6 / 144 ~ 1e-4 per step and shifts its phase by less than (h w)^5 / 120 ~ 3e-4 rad.
  static constexpr double max_step_rate_product = 0.5;
  static constexpr int max_substeps = 100000;
  // The exact integrator's sanity bound on the fastest analog rate, in units of the control rate.
  static constexpr double max_rate_per_sample = 1e6;
  // A guard against unit slips (e.g. a duration in ms): 1e10 samples are 11.6 days at 10 kHz.
  static constexpr double max_samples = 1e10;
  static constexpr double max_control_rate_hz = 1e8;
  // What one run may cost, checked before anything is allocated: the integration work (control
  // samples x RK4 substeps (1 for an exact step) x DOF; 1e10 is tens of minutes) ...
  static constexpr double max_integration_steps = 1e10;
  static constexpr double seconds_per_integration_step = 0.12e-6;  // for the estimate in the message
  // ... and the memory of the records (record_bytes()). 0: half of this machine's physical memory.
  double memory_limit_gb = 0.0;

  // What is recorded (record.hpp): every record_every-th sample (rows k = 0, m, 2m, ...), the
  // channels named in `record` (empty: all), stored as record_dtype by the sinks that store (the
  // bindings, the .npy directory); SimulationResult always holds double.
  long long record_every = 1;
  std::vector<std::string> record;
  RecordDtype record_dtype = RecordDtype::Float64;

  // Faults injected into the rig's readings and drive (faults.hpp: where each kind acts); errors
  // name "faults[i].<field>". Empty: none (the paper's runs).
  std::vector<FaultConfig> faults;
  // The control samples each fault is active on, in table order (for a table validate() accepts).
  std::vector<FaultSpan> fault_spans() const {
    std::vector<FaultSpan> out;
    for (const FaultConfig& f : faults) out.push_back(fault_span(f, controller.sample_rate_hz));
    return out;
  }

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

  // True if RK4 steps integrate some samples: the rk4 integrator, or the exact one on a plant
  // with Stribeck or LuGre friction (rig.hpp).
  bool uses_rk4() const {
    const bool nonlinear_friction =
        plant.friction_model != FrictionModel::Coulomb && plant.friction.size() > 0 && plant.friction.maxCoeff() > 0.0;
    return integrator == Integrator::Rk4 || nonlinear_friction;
  }
  // Integration steps per control sample and DOF, for the cost bound.
  int steps_per_sample() const { return uses_rk4() ? substeps : 1; }

  // What the rig (rig.hpp) needs of this scenario: the one place a RigConfig is made from it.
  RigConfig rig() const {
    RigConfig r;
    r.plant = plant;
    r.sensors = sensors;
    r.sample_rate_hz = controller.sample_rate_hz;
    r.substeps = substeps;
    r.integrator = integrator;
    r.target_frequency_hz = controller.target_frequency_hz;
    r.target_damping = controller.target_damping;
    r.base_sensor = true;
    r.seed = seed;
    r.faults = faults;
    r.duration = duration;  // plant.stiffness_drift's time base; run() sets a recorded motion's length
    return r;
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

  // Where each channel sits in a row and which are recorded (the names in `record` are checked
  // by validate(); unknown ones are ignored here).
  RecordLayout record_layout() const {
    RecordLayout L;
    const Eigen::Index n = plant.dofs(), r = plant.actuators();
    const Eigen::Index p = controller.structure.parameter_count(static_cast<int>(n));
    for (int c = 0; c < channel_count; ++c) {
      const ChannelInfo& ch = record_channels[c];
      const bool present = !ch.model_reference_only || law == ControlLaw::ModelReference;
      L.columns[c] = !present                       ? 0
                     : ch.width == Width::One       ? 1
                     : ch.width == Width::Dofs      ? n
                     : ch.width == Width::Actuators ? r
                                                    : p;
      L.offset[c] = L.width;
      L.width += L.columns[c];
      L.recorded[c] = present && record.empty();
    }
    for (const std::string& name : record) {
      const int c = find_channel(name.c_str());
      if (c >= 0 && L.columns[c] > 0) L.recorded[c] = true;
    }
    L.dtype = record_dtype;
    return L;
  }
  // Recorded rows of a run of `samples` control samples: ceil(samples / record_every).
  double record_rows(double samples) const {
    const double every = record_every >= 1 ? static_cast<double>(record_every) : 1.0;
    return std::ceil(samples / every);
  }
  // Bytes of the records of a run of `samples` control samples, as stored.
  double record_bytes(double samples) const { return record_rows(samples) * record_layout().row_bytes(); }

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
    if (fs > max_control_rate_hz)
      return ConfigStatus::error(ConfigCode::InvalidRange, "controller.sample_rate_hz",
                                 "%g Hz is above the %g Hz the simulator accepts; the control rate is in Hz "
                                 "(the paper's is 10000)",
                                 fs, max_control_rate_hz);
    s = check_positive("duration", duration, "the simulated time (s)");
    if (!s || excitation.kind == ExcitationKind::Recorded) return s;  // a record sets its own length
    const double count = sample_count();
    if (!(count <= max_samples))
      return ConfigStatus::error(
          ConfigCode::InvalidRange, "duration",
          "%g s at %g Hz (controller.sample_rate_hz) is %.3g samples, more than %g; shorten it or split the run",
          duration, fs, duration * fs, max_samples);
    if (!(count >= 2.0))
      return ConfigStatus::error(
          ConfigCode::InvalidRange, "duration",
          "%g s at %g Hz (controller.sample_rate_hz) is %.0f control samples; a run needs at least 2 (duration "
          ">= %g s)",
          duration, fs, std::fmax(count, 0.0), 2.0 / fs);
    return ConfigStatus::success();
  }

  // The work and memory bounds for a run of `samples` control samples (generated or recorded): the
  // error names the key to change and says by how much.
  ConfigStatus check_cost(double samples) const {
    const double fs = controller.sample_rate_hz, n = static_cast<double>(plant.dofs());
    const double steps = samples * static_cast<double>(steps_per_sample()) * n;
    if (!(steps <= max_integration_steps)) {
      const bool blame_substeps = uses_rk4() && samples * 10.0 * n <= max_integration_steps && substeps > 10;
      return ConfigStatus::error(
          ConfigCode::InvalidRange, blame_substeps ? "substeps" : "duration",
          "%.6g samples at %g Hz x %d substeps x %g DOF is %.3g integration steps (about %.0f min), more than "
          "the %.0e one run may take; %s",
          samples, fs, steps_per_sample(), n, steps, steps * seconds_per_integration_step / 60.0, max_integration_steps,
          blame_substeps ? "lower simulation.substeps (10 gives 100 kHz at 10 kHz)"
                         : "shorten simulation.duration (or the recorded motion), or split the run");
    }
    return ConfigStatus::success();
  }

  // The memory bound for records of `samples` control samples kept in memory (not for a sink that
  // writes them to disk as the run goes).
  ConfigStatus check_memory(double samples) const {
    const double bytes = record_bytes(samples), limit = memory_limit_bytes();
    if (!(bytes <= limit))
      return ConfigStatus::error(
          ConfigCode::InvalidRange, "duration",
          "the records of %.6g samples (%.0f bytes a recorded row for %d DOF, %d actuators) need %.3g GB, more "
          "than the %.3g GB limit (%s); record less (simulation.record_every, simulation.record, "
          "simulation.record_dtype = 'float32'), write the records to disk as the run goes (record_dir), or "
          "shorten simulation.duration%s",
          samples, record_layout().row_bytes(), static_cast<int>(plant.dofs()), static_cast<int>(plant.actuators()),
          bytes / 1e9, limit / 1e9, memory_limit_gb > 0.0 ? "simulation.memory_limit_gb" : "half this machine's memory",
          memory_limit_gb > 0.0 ? "" : ", or raise simulation.memory_limit_gb if the machine has room");
    return ConfigStatus::success();
  }

  // Every field, named with its dotted path as a scenario spells it ("plant.M", "sensors.adc_bits",
  // "controller.kd", "simulation.substeps", ...). Recorded base-motion arrays are checked by run().
  ConfigStatus validate() const { return detail::scenario_named(validate_fields()); }
  // The same with this struct's own fields named bare ("substeps"); simulation_impl.hpp.
  ConfigStatus validate_fields() const;
};

// What a run tells besides its records.
// The scalar facts of a run: X(name, type, default, description). The one list RunInfo's members,
// the bindings' result and Python's Run are expanded from (skyreach._core.run_facts()).
#define SKYREACH_RUN_FACTS(X)                                                                      \
  X(samples, Eigen::Index, 0, "control samples N of the run")                                      \
  X(record_every, Eigen::Index, 1, "every m-th control sample is recorded")                        \
  X(engage_index, Eigen::Index, -1, "first engaged sample, -1 if never")                           \
  X(completed_samples, Eigen::Index, 0,                                                            \
    "samples [0, completed_samples) were simulated: all unless the run was stopped")               \
  X(interrupted, bool, false, "a RunMonitor (Ctrl-C, stop_all_runs) stopped the run")              \
  X(friction_events, std::uint64_t, 0, "stick-slip events the exact integrator located (rig.hpp)") \
  X(substepped_samples, std::uint64_t, 0, "samples the exact integrator RK4-stepped")

struct RunInfo {
  std::vector<std::string> param_names;  // p, the columns of `params`
  Eigen::VectorXd true_params;           // p, the plant's K, C, M, F in the controller's layout (K at t = 0)
#define SKYREACH_RUN_FACT_MEMBER(name, type, init, description) type name = init;
  SKYREACH_RUN_FACTS(SKYREACH_RUN_FACT_MEMBER)
#undef SKYREACH_RUN_FACT_MEMBER
  // Bookkeeping of the run itself, not facts of a run (a record's rows say how many it has):
  Eigen::Index rows_written = 0;  // recorded rows handed to the sink
  bool sink_failed = false;       // the sink refused a row (it holds the reason)
};

// Everything recorded in memory, as double, one row per recorded sample k = 0, m, 2m, ... (m =
// record_every). A channel that is not recorded (SimulationConfig::record) has 0 rows; the
// channels are described in record.hpp.
struct SimulationResult : RunInfo {
#define SKYREACH_RESULT_MEMBER(name, width, kind, unit, description, mr_only) \
  ChannelStorage<ChannelKind::kind>::type name;
  SKYREACH_RECORD_CHANNELS(SKYREACH_RESULT_MEMBER)
#undef SKYREACH_RESULT_MEMBER

  // Calls f(channel index, array) for every channel, in record order.
  template <class F>
  void for_each_channel(F&& f) {
#define SKYREACH_RESULT_VISIT(name, ...) f(channel::name, name);
    SKYREACH_RECORD_CHANNELS(SKYREACH_RESULT_VISIT)
#undef SKYREACH_RESULT_VISIT
  }
};

// Runs the closed loop over the whole record, handing every recorded row to `sink`. For
// excitation.kind = recorded, pass the base displacement (samples x n, or samples x 1 spread by
// excitation.direction) sampled at the control rate, and optionally its velocity (else derived by
// cubic spline). Returns the first refused field. A `monitor` is asked every RunMonitor::interval
// samples whether to go on; when it says stop, run() returns at once with info.interrupted set.
// Only the work bound is checked here: the sink decides where the records go.
SKYREACH_SIM_LINKAGE ConfigStatus run(const SimulationConfig& cfg, RecordSink& sink, RunInfo& info,
                                      const Eigen::MatrixXd* base_displacement = nullptr,
                                      const Eigen::MatrixXd* base_velocity = nullptr, RunMonitor* monitor = nullptr);

// The same into memory (the memory bound checked first); `out` is left empty on an error, and
// holds the rows simulated so far if the run was stopped.
SKYREACH_SIM_LINKAGE ConfigStatus run(const SimulationConfig& cfg, SimulationResult& out,
                                      const Eigen::MatrixXd* base_displacement = nullptr,
                                      const Eigen::MatrixXd* base_velocity = nullptr, RunMonitor* monitor = nullptr);

}  // namespace skyreach::sim

// validate(), run(), the loop and the controllers behind LoopController: compiled here (header-only
// use), or once into the skyreach_sim library, which defines SKYREACH_SIM_COMPILED for what links it.
#if !defined(SKYREACH_SIM_COMPILED)
#include "simulation_impl.hpp"
#endif
