// The controllers the simulator's closed loop drives, behind detail::LoopController: either law,
// either precision. Header-only use compiles them where simulation.hpp is included; the skyreach_sim
// library compiles the double and the float ones in two translation units of their own
// (cpp/src/sim/loop_controller_*.cpp, which define SKYREACH_SIM_LOOP_DOUBLE / _FLOAT).
#pragma once

#include <cstring>
#include <memory>
#include <string>
#include <type_traits>

#include "simulation.hpp"

namespace skyreach::sim::detail {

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
  void record(const RecordLayout& L, double* row) const override {
    auto put = [&](int c, const auto& v) {
      double* o = row + L.offset[c];
      for (Eigen::Index i = 0; i < L.columns[c]; ++i) o[i] = static_cast<double>(v(i));
    };
    put(channel::corrected_velocity, ctl_.corrected_velocity());
    put(channel::sigma, ctl_.sigma());
    put(channel::control, ctl_.output());
    put(channel::params, ctl_.estimates());
    row[L.offset[channel::engaged]] = ctl_.engaged() ? 1.0 : 0.0;
    const auto& y = ctl_.regressor_signals();
    put(channel::regressor_displacement, y.displacement);
    put(channel::regressor_relative_velocity, y.relative_velocity);
    put(channel::regressor_mass_signal, y.mass_signal);
    put(channel::regressor_friction_signal, y.friction_signal);
    if constexpr (ReadsBase) {
      put(channel::reference_displacement, ctl_.reference_displacement());
      put(channel::reference_velocity, ctl_.reference_velocity());
    }
  }

 private:
  Ctl ctl_;
};

// "law.kd" (the model-reference config's nesting) -> "controller.kd"; "tracking_bandwidth_hz" ->
// "controller.tracking_bandwidth_hz": the scenario's names.
inline ConfigStatus controller_error(const ConfigStatus& s) { return with_field_prefix(s, "controller.", "law."); }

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

// A refusal of a plausible range that with_sensor_ranges() derived names the sensor gain the user
// set, not the controller key the scenario left unset.
inline ConfigStatus loop_controller_error(const ConfigStatus& s, const SimulationConfig& cfg) {
  if (s.ok()) return s;
  const ConfigStatus named = controller_error(s);
  const char* bare = named.field + std::strlen("controller.");
  const DynamicConfig& c = cfg.controller;
  const struct {
    const char* field;
    const char* gain;
    bool derived;
  } ranges[] = {
      {"max_relative_displacement", "sensors.gap_gain", c.max_relative_displacement.size() == 0},
      {"max_geophone_velocity", "sensors.geophone_gain", c.max_geophone_velocity.size() == 0},
      {"max_base_velocity", "sensors.base_sensor_gain", c.max_base_velocity.size() == 0},
  };
  for (const auto& r : ranges)
    if (r.derived && std::strcmp(bare, r.field) == 0)
      return ConfigStatus::error(s.code, r.gain,
                                 "gives the controller's plausible range controller.%s = sensors.adc_range / %s, "
                                 "which it refuses (%s); check the gain and its units, or set controller.%s",
                                 r.field, r.gain, s.message, r.field);
  return named;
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
  if (!s) return loop_controller_error(s, cfg);
  out = std::move(ctl);
  return s;
}

// The law's controller in precision Scalar.
template <typename Scalar>
ConfigStatus make_loop_controller_in(const SimulationConfig& cfg, std::unique_ptr<LoopController>& out) {
  if (cfg.law == ControlLaw::ModelReference)
    return make_loop_controller_of<ModelReferenceController<Scalar, Dynamic, Dynamic, Dynamic>, true>(cfg, out);
  return make_loop_controller_of<Controller<Scalar, Dynamic, Dynamic, Dynamic>, false>(cfg, out);
}

#if !defined(SKYREACH_SIM_COMPILED) || defined(SKYREACH_SIM_LOOP_DOUBLE)
SKYREACH_SIM_LINKAGE ConfigStatus make_loop_controller_double(const SimulationConfig& cfg,
                                                              std::unique_ptr<LoopController>& out) {
  return make_loop_controller_in<double>(cfg, out);
}
#endif

#if !defined(SKYREACH_SIM_COMPILED) || defined(SKYREACH_SIM_LOOP_FLOAT)
SKYREACH_SIM_LINKAGE ConfigStatus make_loop_controller_float(const SimulationConfig& cfg,
                                                             std::unique_ptr<LoopController>& out) {
  return make_loop_controller_in<float>(cfg, out);
}
#endif

}  // namespace skyreach::sim::detail
