// What of the simulator is expensive to compile: SimulationConfig::validate(), run(), the closed
// loop of run() and the controllers it drives behind detail::LoopController (every law and
// precision, four DOF specialisations, with and without bristle states). simulation.hpp includes it
// for header-only use; the skyreach_sim library (cpp/src/sim/simulation.cpp) compiles it once.
#pragma once

#include <Eigen/SVD>

#include "simulation.hpp"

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

SKYREACH_SIM_LINKAGE ConfigStatus SimulationConfig::validate() const {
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

SKYREACH_SIM_LINKAGE ConfigStatus make_loop_controller(const SimulationConfig& cfg,
                                                      std::unique_ptr<LoopController>& out) {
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

SKYREACH_SIM_LINKAGE void run_loop(bool lugre, const SimulationConfig& cfg, LoopController& ctl, const Plant& plant,
                                   Eigen::Index k_engage, SimulationResult& out, RunMonitor* monitor) {
  switch (plant.dofs()) {  // compile-time DOF counts for the common sizes: the inner loop unrolls
    case 1: closed_loop_for<1>(lugre, cfg, ctl, plant, k_engage, out, monitor); break;
    case 2: closed_loop_for<2>(lugre, cfg, ctl, plant, k_engage, out, monitor); break;
    case 3: closed_loop_for<3>(lugre, cfg, ctl, plant, k_engage, out, monitor); break;
    default: closed_loop_for<-1>(lugre, cfg, ctl, plant, k_engage, out, monitor); break;
  }
}

}  // namespace detail

SKYREACH_SIM_LINKAGE ConfigStatus run(const SimulationConfig& cfg, SimulationResult& out,
                                     const Eigen::MatrixXd* base_displacement, const Eigen::MatrixXd* base_velocity,
                                     RunMonitor* monitor) {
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

  detail::run_loop(lugre, cfg, *ctl, plant, k_engage, out, monitor);
  return ConfigStatus::success();
}

}  // namespace skyreach::sim
