// What of the simulator is expensive to compile: SimulationConfig::validate(), run() and its closed
// loop (the controllers it drives behind detail::LoopController are loop_controller_impl.hpp's, the
// rig's physics rig_impl.hpp's). simulation.hpp includes it for header-only use; the skyreach_sim
// library compiles each of the three once, in its own translation unit (cpp/src/sim/).
#pragma once

#include <type_traits>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "simulation.hpp"
// Header-only use compiles the controllers here too; the library has them in their own
// translation units (cpp/src/sim/), compiled in parallel.
#if !defined(SKYREACH_SIM_COMPILED)
#include "loop_controller_impl.hpp"
#endif

namespace skyreach::sim {

namespace detail {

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

}  // namespace detail

SKYREACH_SIM_LINKAGE ConfigStatus SimulationConfig::validate_fields() const {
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
  // A recorded motion sets the run's length: run() checks the faults' starts against it.
  s = validate_faults(
      faults, n, r, fs,
      excitation.kind == ExcitationKind::Recorded ? std::numeric_limits<double>::quiet_NaN() : sample_count());
  if (!s) return s;

  if (record_every < 1 || static_cast<double>(record_every) > max_samples)
    return ConfigStatus::error(ConfigCode::InvalidRange, "record_every",
                               "must be a whole number of samples >= 1 (1: every sample, 100: every 100th), got %lld",
                               record_every);
  for (const std::string& name : record) {
    const int c = find_channel(name.c_str());
    if (c < 0) {
      std::string known;
      for (int k = 0; k < channel_count; ++k) known += std::string(k ? ", " : "") + record_channels[k].name;
      return ConfigStatus::error(ConfigCode::InvalidOption, "record", "unknown channel '%s'; the channels are %s",
                                 name.c_str(), known.c_str());
    }
    if (record_channels[c].model_reference_only && law != ControlLaw::ModelReference)
      return ConfigStatus::error(ConfigCode::InvalidOption, "record",
                                 "'%s' exists only with controller.law = 'model_reference'", name.c_str());
  }
  if (record_dtype != RecordDtype::Float64 && record_dtype != RecordDtype::Float32)
    return ConfigStatus::error(ConfigCode::InvalidOption, "record_dtype", "must be 'float64' or 'float32'");
  if (integrator != Integrator::Exact && integrator != Integrator::Rk4)
    return ConfigStatus::error(ConfigCode::InvalidOption, "integrator", "must be 'exact' or 'rk4'");
  // The RK4 steps must resolve the fastest analog dynamics; the exponentials resolve any linear
  // dynamics, but a rate beyond max_rate_per_sample x fs is no real rig's (a unit slip: kHz for
  // Hz, a damping ratio of 1e6), and would overflow the exponential.
  const double h = 1.0 / (fs * substeps);
  const char* what = nullptr;
  double rate = 0.0, drift_peak = 1.0;
  if (plant.state_space()) {
    const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(plant.ss_A, false).eigenvalues();
    rate = ev.cwiseAbs().maxCoeff();
    what = "the state-space plant's fastest eigenvalue (plant.ss_A)";
  } else {
    Plant p;
    p.configure(plant);
    rate = p.fastest_rate(&what);
    drift_peak = p.drift_peak();
  }
  auto consider = [&](double w, const char* why) {
    if (w > rate) {
      rate = w;
      what = why;
    }
  };
  if (sensors.anti_aliasing)
    consider(detail::section_rate(2.0 * pi * sensors.anti_aliasing_hz, sensors.anti_aliasing_damping),
             "the anti-aliasing filter (sensors.anti_aliasing_hz)");
  for (Eigen::Index m = 0; m < plant.flexible_modes(); ++m)
    consider(detail::section_rate(2.0 * pi * plant.mode_frequency_hz(m), plant.mode_damping(m)),
             "a flexible mode (plant.mode_frequency_hz)");
  consider(detail::section_rate(2.0 * pi * sensors.geophone_frequency_hz, sensors.geophone_damping),
           "the geophone (sensors.geophone_frequency_hz)");
  for (Eigen::Index i = 0; i < n; ++i)
    consider(detail::section_rate(2.0 * pi * controller.target_frequency_hz(i), controller.target_damping(i)),
             "the skyhook target (controller.target_frequency_hz)");
  // The key a refusal of `rate` names: the first in `what`'s parentheses, "... (plant.K, plant.M)";
  // the drift only if the plant without it stays within `limit`, else its K.
  const auto culprit = [&](double limit, const char* fallback) {
    const std::string text(what);
    const std::size_t open = text.find('('), close = text.find_first_of(",)", open);
    std::string key = open == std::string::npos ? fallback : text.substr(open + 1, close - open - 1);
    if (key == "plant.stiffness_drift" && !(rate / drift_peak <= limit)) key = "plant.K";
    return key;
  };
  if (!uses_rk4()) {
    if (!(rate <= max_rate_per_sample * fs)) {
      const std::string key = culprit(max_rate_per_sample * fs, "plant");
      return ConfigStatus::error(ConfigCode::InvalidRange, key.c_str(),
                                 "%s is %g 1/s, %.3g times the control rate (%g Hz): not a physical rig; check its "
                                 "value and units",
                                 what, rate, rate / fs, fs);
    }
    return ConfigStatus::success();
  }
  if (rate * h > max_step_rate_product) {
    const double need = std::ceil(rate / (max_step_rate_product * fs));
    if (need <= max_substeps)
      return ConfigStatus::error(ConfigCode::SampleRateTooLow, "substeps",
                                 "the RK4 step h = 1/(%g Hz x %d) is too coarse for %s: %g 1/s x h = %.3g > %g; use "
                                 "substeps >= %.0f",
                                 fs, substeps, what, rate, rate * h, max_step_rate_product, need);
    // No substep count resolves it: the value behind it is what to change.
    const std::string key = culprit(max_step_rate_product * fs * max_substeps, "substeps");
    return ConfigStatus::error(ConfigCode::InvalidRange, key.c_str(),
                               "%s is %g 1/s, too fast to integrate at %g Hz even with the most substeps (%d, which "
                               "resolve up to %g 1/s); check its value and units",
                               what, rate, fs, max_substeps, max_step_rate_product * fs * max_substeps);
  }
  return ConfigStatus::success();
}

namespace detail {

// The sample loop of run() (steps 1-5 of simulation.hpp's header) around the rig, the base motion
// generated as it goes; every record_every-th row goes to the sink.
inline void closed_loop(const SimulationConfig& cfg, LoopController& ctl, Rig& rig, BaseMotion& base, Eigen::Index N,
                        Eigen::Index k_engage, RecordSink& sink, RunInfo& info, RunMonitor* monitor) {
  const Eigen::Index n = rig.dofs(), r = rig.actuators();
  const Eigen::Index every = static_cast<Eigen::Index>(cfg.record_every);
  const double T = 1.0 / cfg.controller.sample_rate_hz;
  const RecordLayout layout = cfg.record_layout();
  const std::size_t nn = static_cast<std::size_t>(n);
  std::vector<double> x0(nn), v0(nn), x1(nn), v1(nn), u(static_cast<std::size_t>(r)),
      row(static_cast<std::size_t>(layout.width), 0.0);
  auto put = [&](int c, Eigen::Index i, double v) { row[static_cast<std::size_t>(layout.offset[c] + i)] = v; };
  base.next(x0.data(), v0.data());
  rig.start(x0.data(), v0.data());
  Eigen::Index next_row = 0;
  for (Eigen::Index k = 0; k < N; ++k) {
    if (stop_requested(monitor, k, N)) {
      info.interrupted = true;
      break;
    }
    // 1. Sensors at t_k.
    rig.sense(x0.data(), v0.data());
    // 2-3. Engage, control.
    if (k == k_engage) ctl.engage();
    const StepStatus st = ctl.step(rig.gap(), rig.geophone(), rig.base_velocity_reading());
    // 4. Delay line and DAC.
    for (Eigen::Index j = 0; j < r; ++j) u[static_cast<std::size_t>(j)] = ctl.output(j);
    rig.actuate(u.data());
    info.completed_samples = k + 1;
    if (k % every == 0) {
      put(channel::t, 0, static_cast<double>(k) * T);
      for (Eigen::Index i = 0; i < n; ++i) {
        const std::size_t ii = static_cast<std::size_t>(i);
        put(channel::base_displacement, i, x0[ii]);
        put(channel::base_velocity, i, v0[ii]);
        put(channel::platform_displacement, i, rig.platform_displacement(i));
        put(channel::platform_velocity, i, rig.platform_velocity(i));
        put(channel::measured_velocity, i, rig.geophone()(i));
        put(channel::relative_displacement, i, rig.relative_displacement(i));
        put(channel::measured_relative_displacement, i, rig.gap()(i));
        put(channel::target_displacement, i, rig.target_displacement(i));
        put(channel::target_velocity, i, rig.target_velocity(i));
        put(channel::measured_base_velocity, i, rig.base_velocity_reading()(i));
      }
      for (Eigen::Index j = 0; j < r; ++j) put(channel::applied_control, j, rig.applied()(j));
      ctl.record(layout, row.data());
      put(channel::status, 0, static_cast<double>(static_cast<std::uint8_t>(st)));
      put(channel::fault, 0, static_cast<double>(rig.active_fault()));
      if (!sink.write(next_row, row.data())) {
        info.sink_failed = true;
        break;
      }
      info.rows_written = ++next_row;
    }
    if (k + 1 == N) break;
    // 5. Integrate [t_k, t_k+1).
    base.next(x1.data(), v1.data());
    rig.advance(x0.data(), v0.data(), x1.data(), v1.data());
    std::swap(x0, x1);
    std::swap(v0, v1);
  }
  info.friction_events = rig.friction_events();
  info.substepped_samples = rig.substepped_samples();
}

// Stores the recorded rows into a SimulationResult (double, column-major Eigen arrays). Rows are
// gathered in a block of block_rows and then written out column by column: one row at a time
// would write one value into each of the ~30 column arrays, a store stream per column that the
// memory system serves poorly; a block writes each column's stretch contiguously.
class ResultSink final : public RecordSink {
 public:
  static constexpr Eigen::Index block_rows = 256;

  explicit ResultSink(SimulationResult& out) : out_(out) {}
  bool begin(const RecordLayout& layout, Eigen::Index rows) override {
    layout_ = layout;
    out_.for_each_channel([&](int c, auto& a) { resize(a, layout.recorded[c] ? rows : 0, layout.columns[c]); });
    width_ = layout.width;
    block_.assign(static_cast<std::size_t>(block_rows * width_), 0.0);
    first_ = 0;
    filled_ = 0;
    return true;
  }
  bool write(Eigen::Index k, const double* v) override {
    if (k != first_ + filled_) flush();  // rows arrive in order; anything else starts a new block
    if (filled_ == 0) first_ = k;
    std::copy(v, v + width_, block_.data() + filled_ * width_);
    if (++filled_ == block_rows) flush();
    return true;
  }
  void end(Eigen::Index rows) override {
    flush();
    out_.for_each_channel([&](int c, auto& a) {
      if (layout_.recorded[c]) a.conservativeResize(rows, a.cols());
    });
  }

 private:
  template <class A>
  static void resize(A& a, Eigen::Index rows, Eigen::Index cols) {
    if constexpr (A::ColsAtCompileTime == 1)
      a.resize(rows);
    else
      a.resize(rows, cols);
  }
  // The block's rows first_ .. first_ + filled_ - 1 into the arrays, a column at a time.
  void flush() {
    const Eigen::Index n = filled_, w = width_;
    const double* b = block_.data();
    out_.for_each_channel([&](int c, auto& a) {
      if (!layout_.recorded[c]) return;
      using T = typename std::decay_t<decltype(a)>::Scalar;
      const Eigen::Index rows = a.rows();
      for (Eigen::Index j = 0; j < a.cols(); ++j) {
        T* dst = a.data() + j * rows + first_;
        const double* src = b + layout_.offset[c] + j;
        if constexpr (std::is_same_v<T, bool>)
          for (Eigen::Index q = 0; q < n; ++q) dst[q] = src[q * w] != 0.0;
        else
          for (Eigen::Index q = 0; q < n; ++q) dst[q] = static_cast<T>(src[q * w]);
      }
    });
    first_ += n;
    filled_ = 0;
  }

  SimulationResult& out_;
  RecordLayout layout_;
  Eigen::Index width_ = 0, first_ = 0, filled_ = 0;
  std::vector<double> block_;
};

SKYREACH_SIM_LINKAGE ConfigStatus make_loop_controller(const SimulationConfig& cfg,
                                                       std::unique_ptr<LoopController>& out) {
  out.reset();
  return cfg.precision == Precision::Float ? make_loop_controller_float(cfg, out)
                                           : make_loop_controller_double(cfg, out);
}

}  // namespace detail

namespace detail {

// run() with SimulationConfig's own fields named bare (run() names them as the scenario does).
inline ConfigStatus run_fields(const SimulationConfig& cfg, RecordSink& sink, RunInfo& info,
                               const Eigen::MatrixXd* base_displacement, const Eigen::MatrixXd* base_velocity,
                               RunMonitor* monitor) {
  info = RunInfo{};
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
  // The parameter names and the plant's true values in the controller's layout.
  Regressor<double, Dynamic, Dynamic> layout;
  s = with_field_prefix(layout.configure(cfg.plant.dofs(), cfg.controller.structure), "controller.");
  if (!s) return s;
  const Eigen::Index n = cfg.plant.dofs(), p = layout.parameters();
  const double fs = cfg.controller.sample_rate_hz;
  BaseMotion base;
  s = base.configure(cfg.excitation, n, fs, cfg.seed, base_displacement, base_velocity);
  if (!s) return s;
  const Eigen::Index N = base.recorded_samples() >= 0 ? base.recorded_samples() : cfg.samples();
  // A recorded motion sets the length: its cost is checked here (validate() checked a generated one).
  if (cfg.excitation.kind == ExcitationKind::Recorded) {
    s = cfg.check_cost(static_cast<double>(N));
    if (!s) return s;
    s = validate_faults(cfg.faults, n, cfg.plant.actuators(), fs, static_cast<double>(N));
    if (!s) return s;
  }
  Rig rig;
  RigConfig rig_cfg = cfg.rig();
  rig_cfg.duration = static_cast<double>(N) / fs;  // the run's length (plant.stiffness_drift)
  s = rig.configure(rig_cfg);
  if (!s) return s;

  char name[32];
  for (Eigen::Index j = 0; j < p; ++j) {
    layout.parameter_name(j, name, sizeof name);
    info.param_names.emplace_back(name);
  }
  info.true_params.resize(p);
  if (cfg.plant.state_space())  // an identified model has no K, C, M, F to compare the estimates with
    info.true_params.setConstant(std::numeric_limits<double>::quiet_NaN());
  else
    layout.pack(cfg.plant.K, cfg.plant.C, cfg.plant.M, cfg.plant.friction, info.true_params);
  info.samples = N;
  info.record_every = static_cast<Eigen::Index>(cfg.record_every);
  // A record sets the duration: engage_at beyond its end means never.
  info.engage_index = cfg.engage_sample(
      N, cfg.excitation.kind == ExcitationKind::Recorded ? static_cast<double>(N) / fs : cfg.duration);

  const Eigen::Index rows = static_cast<Eigen::Index>(cfg.record_rows(static_cast<double>(N)));
  if (!sink.begin(cfg.record_layout(), rows)) {
    info.sink_failed = true;
    return ConfigStatus::success();
  }
  detail::closed_loop(cfg, *ctl, rig, base, N, info.engage_index, sink, info, monitor);
  sink.end(info.rows_written);
  return ConfigStatus::success();
}

}  // namespace detail

SKYREACH_SIM_LINKAGE ConfigStatus run(const SimulationConfig& cfg, RecordSink& sink, RunInfo& info,
                                      const Eigen::MatrixXd* base_displacement, const Eigen::MatrixXd* base_velocity,
                                      RunMonitor* monitor) {
  return detail::scenario_named(detail::run_fields(cfg, sink, info, base_displacement, base_velocity, monitor));
}

SKYREACH_SIM_LINKAGE ConfigStatus run(const SimulationConfig& cfg, SimulationResult& out,
                                      const Eigen::MatrixXd* base_displacement, const Eigen::MatrixXd* base_velocity,
                                      RunMonitor* monitor) {
  out = SimulationResult{};
  ConfigStatus s = cfg.validate();
  if (!s) return s;
  const double samples = cfg.excitation.kind == ExcitationKind::Recorded && base_displacement != nullptr
                             ? static_cast<double>(base_displacement->rows())
                             : cfg.sample_count();
  s = cfg.check_memory(samples);
  if (!s) return detail::scenario_named(s);
  detail::ResultSink sink(out);
  RunInfo info;
  s = run(cfg, sink, info, base_displacement, base_velocity, monitor);
  if (!s) {
    out = SimulationResult{};
    return s;
  }
  static_cast<RunInfo&>(out) = info;
  return s;
}

}  // namespace skyreach::sim
