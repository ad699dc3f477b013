// The rig FMU's model: the paper's rig without its controller (sim::Rig: plant with friction, the
// geophone and gap sensor with their noise, anti-aliasing filters, ADCs, the DAC and the delay line,
// and the skyhook target beside it), driven by the DAC command, the base moving as the scenario's
// excitation (sim::BaseMotion) or as two inputs. Value references (python/skyreach/fmu.py numbers
// the modelDescription.xml the same way, from the same list: sim::visit_rig_field):
//   0                       time (s)
//   1                       base_input (Boolean parameter): the base is the inputs below, not the excitation
//   100 + j                 u_j (V) of actuator j (Real input): the DAC command
//   200 + i, 300 + i        base displacement x0_i (m) and velocity x0'_i (m/s) of DOF i (Real inputs,
//                           read when base_input)
//   400 + i, 500 + i        gap d_i (m) and geophone g_i (m/s) as the ADCs deliver them (Real outputs)
//   600 + i                 the base-velocity sensor's reading (m/s; the model-reference law's input)
//   700 + i, 800 + i        the true platform displacement x_i (m) and velocity x'_i (m/s)
//   900 + i                 the true relative displacement x_i - x0_i (m)
//   1000 + i, 1100 + i      the base displacement x0_i (m) and velocity x0'_i (m/s) the rig moved with
//   1200 + i, 1300 + i      the ideal skyhook target's displacement and velocity (m, m/s), eq. (2)
//   1400 + j                the DAC output applied now (V): the command of `delay_samples` samples ago
//   1000000 + 10000 f + e   element e of the f-th entry of sim::visit_rig_field (fmu_model.hpp)
//
// A communication step of h = m / fs runs m samples with the command held, each as simulate() runs
// its sample k (simulation_impl.hpp): actuate(u), advance over [t_k, t_k+1), sense at t_k+1. The
// outputs after a step are therefore the sensors at its end, and those after initialization the
// sensors at the start. With base_input the base over a step moves from the given displacement at
// the given velocity (the inputs are held: x0(t) = x0 + x0' (t - t_c)); it starts at the inputs'
// values when initialization ends.
#pragma once

#include <algorithm>
#include <cstring>

#include <skyreach/sim/base_motion.hpp>
#include <skyreach/sim/rig.hpp>
#include <skyreach/sim/rig_fields.hpp>
#include <skyreach/sim/simulation.hpp>

#include "fmu_model.hpp"

namespace skyreach_fmu {

namespace sim = skyreach::sim;

constexpr unsigned vr_base_input = 1, vr_rig_u = 100, vr_base_x = 200, vr_base_v = 300, vr_rig_gap = 400,
                   vr_rig_geophone = 500, vr_base_reading = 600, vr_platform_x = 700, vr_platform_v = 800,
                   vr_relative = 900, vr_moved_x = 1000, vr_moved_v = 1100, vr_target_x = 1200, vr_target_v = 1300,
                   vr_applied = 1400;

struct RigFields {
  template <class F>
  static bool visit(sim::SimulationConfig& c, unsigned index, F&& f) {
    return sim::visit_rig_field(c, index, f);
  }
};

class RigModel final : public Model {
  using Fields = FieldTable<sim::SimulationConfig, RigFields>;

 public:
  static constexpr const char* magic = "skyreach-rig-fmu 1";

  // A model of this scenario configuration (n DOF, r actuators), as load_lines() would leave it:
  // tests use it.
  void assign(const sim::SimulationConfig& cfg, int n, int r) {
    cfg_ = cfg;
    n_ = n;
    r_ = r;
    finish_load();
  }

  std::unique_ptr<Model> clone() const override { return std::make_unique<RigModel>(*this); }
  void copy_from(const Model& other) override { *this = static_cast<const RigModel&>(other); }
  void finish_load() {
    const std::size_t n = static_cast<std::size_t>(n_);
    u_.assign(static_cast<std::size_t>(r_), 0.0);
    x0_in_.assign(n, 0.0);
    v0_in_.assign(n, 0.0);
    x0_.assign(n, 0.0);
    v0_.assign(n, 0.0);
    x1_.assign(n, 0.0);
    v1_.assign(n, 0.0);
  }

  double sample_rate_hz() const override { return cfg_.controller.sample_rate_hz; }

  // Builds the rig and the base motion from the parameters; the error names the scenario key.
  bool configure(std::string& error) override {
    configured_ = false;
    const Eigen::Index n = cfg_.plant.dofs();
    skyreach::ConfigStatus s;
    if (n != n_ || cfg_.plant.actuators() != r_) {
      error = "plant.M: the FMU was exported for " + std::to_string(n_) + " DOF and " + std::to_string(r_) +
              " actuators; its plant now has " + std::to_string(n) + " and " + std::to_string(cfg_.plant.actuators());
      return false;
    }
    const Eigen::VectorXd& tf = cfg_.controller.target_frequency_hz;
    const Eigen::VectorXd& tz = cfg_.controller.target_damping;
    if (tf.size() != n || tz.size() != n) {
      error = std::string("controller.") + (tf.size() != n ? "target_frequency_hz" : "target_damping") +
              ": one value per DOF (" + std::to_string(n) + ")";
      return false;
    }
    if (cfg_.substeps > sim::SimulationConfig::max_substeps) {
      error = "simulation.substeps: must be <= " + std::to_string(sim::SimulationConfig::max_substeps) + ", got " +
              std::to_string(cfg_.substeps);
      return false;
    }
    sim::RigConfig rc = cfg_.rig();
    s = rig_.configure(rc);
    if (s.ok() && !base_input_) {
      if (cfg_.excitation.kind == sim::ExcitationKind::Recorded) {
        error =
            "excitation.kind: 'recorded' needs the record, which the FMU does not carry; feed it through the inputs "
            "base_displacement_input and base_velocity_input with base_input = true";
        return false;
      }
      s = cfg_.excitation.validate(n, cfg_.controller.sample_rate_hz);
      if (s.ok()) s = base_.configure(cfg_.excitation, n, cfg_.controller.sample_rate_hz, cfg_.seed);
    }
    if (!s.ok()) {
      // The rig names its own fields bare ("substeps"): they are the scenario's simulation.* keys.
      error = (std::strchr(s.field, '.') ? "" : "simulation.") + std::string(s.field) + ": " + s.message;
      return false;
    }
    T_ = 1.0 / cfg_.controller.sample_rate_hz;
    if (base_input_) {
      x0_ = x0_in_;
      v0_ = v0_in_;
    } else {
      base_.next(x0_.data(), v0_.data());
    }
    rig_.start(x0_.data(), v0_.data());
    rig_.sense(x0_.data(), v0_.data());
    configured_ = true;
    return true;
  }

  // Each sample as simulate()'s sample loop: the command into the delay line, [t_k, t_k+1), the
  // sensors at t_k+1. No allocation (the rig's stuck modes of a plant of up to 3 DOF are built by
  // configure(); a larger one builds a mode the first time it reaches it).
  void run(long samples) noexcept override {
    if (base_input_) {
      x0_ = x0_in_;
      v0_ = v0_in_;
    }
    for (long k = 0; k < samples; ++k) {
      rig_.actuate(u_.data());
      if (base_input_) {
        for (std::size_t i = 0; i < x0_.size(); ++i) {
          x1_[i] = x0_in_[i] + v0_in_[i] * (static_cast<double>(k + 1) * T_);
          v1_[i] = v0_in_[i];
        }
      } else {
        base_.next(x1_.data(), v1_.data());
      }
      rig_.advance(x0_.data(), v0_.data(), x1_.data(), v1_.data());
      std::swap(x0_, x1_);
      std::swap(v0_, v1_);
      rig_.sense(x0_.data(), v0_.data());
    }
  }

  // ---- variables ----
  VarKind kind(unsigned vr) const override {
    if (vr == vr_time) return VarKind::Real;
    if (vr == vr_base_input) return VarKind::Boolean;
    if (in_range(vr, vr_rig_u, r_) || in_range(vr, vr_applied, r_)) return VarKind::Real;
    for (unsigned base = vr_base_x; base <= vr_target_v; base += 100)
      if (in_range(vr, base, n_)) return VarKind::Real;
    return Fields::kind(cfg_, vr);
  }

  bool get_real(unsigned vr, double& v) const override {
    if (vr == vr_time) return v = time_, true;
    if (in_range(vr, vr_rig_u, r_)) return v = u_[vr - vr_rig_u], true;
    if (in_range(vr, vr_base_x, n_)) return v = x0_in_[vr - vr_base_x], true;
    if (in_range(vr, vr_base_v, n_)) return v = v0_in_[vr - vr_base_v], true;
    if (in_range(vr, vr_applied, r_)) return v = configured_ ? rig_.applied()(vr - vr_applied) : 0.0, true;
    for (unsigned base = vr_rig_gap; base <= vr_target_v; base += 100)
      if (in_range(vr, base, n_))
        return v = configured_ ? output(base, static_cast<Eigen::Index>(vr - base)) : 0.0, true;
    return Fields::get_real(cfg_, vr, v);
  }
  bool get_integer(unsigned vr, int& v) const override { return Fields::get_integer(cfg_, vr, v); }
  bool get_boolean(unsigned vr, bool& v) const override {
    if (vr == vr_base_input) return v = base_input_, true;
    return Fields::get_boolean(cfg_, vr, v);
  }
  bool get_string(unsigned vr, const char*& v) const override { return Fields::get_string(cfg_, vr, v); }

  // Inputs at any time; parameters (why says which and why not) only before configure().
  bool set_real(unsigned vr, double v, std::string& why) override {
    if (in_range(vr, vr_rig_u, r_)) return u_[vr - vr_rig_u] = v, true;
    if (in_range(vr, vr_base_x, n_)) return x0_in_[vr - vr_base_x] = v, true;
    if (in_range(vr, vr_base_v, n_)) return v0_in_[vr - vr_base_v] = v, true;
    return parameter_settable(vr, why) && Fields::set_real(cfg_, vr, v, why);
  }
  bool set_integer(unsigned vr, int v, std::string& why) override {
    return parameter_settable(vr, why) && Fields::set_integer(cfg_, vr, v, why);
  }
  bool set_boolean(unsigned vr, bool v, std::string& why) override {
    if (vr == vr_base_input) return parameter_settable(vr, why) && (base_input_ = v, true);
    return parameter_settable(vr, why) && Fields::set_boolean(cfg_, vr, v, why);
  }
  bool set_string(unsigned vr, const char* v, std::string& why) override {
    return parameter_settable(vr, why) && Fields::set_string(cfg_, vr, v, why);
  }
  std::string name_of(unsigned vr) const override {
    return vr == vr_base_input ? std::string("base_input") : Fields::name_of(cfg_, vr);
  }

 protected:
  bool resize_field(unsigned f, long rows, long cols) override { return Fields::resize(cfg_, f, rows, cols); }

 private:
  double output(unsigned base, Eigen::Index i) const {
    const std::size_t ii = static_cast<std::size_t>(i);
    switch (base) {
      case vr_rig_gap: return rig_.gap()(i);
      case vr_rig_geophone: return rig_.geophone()(i);
      case vr_base_reading: return rig_.base_velocity_reading()(i);
      case vr_platform_x: return rig_.platform_displacement(i);
      case vr_platform_v: return rig_.platform_velocity(i);
      case vr_relative: return rig_.relative_displacement(i);
      case vr_moved_x: return x0_[ii];
      case vr_moved_v: return v0_[ii];
      case vr_target_x: return rig_.target_displacement(i);
      case vr_target_v: return rig_.target_velocity(i);
      default: return 0.0;
    }
  }

  sim::SimulationConfig cfg_;
  sim::Rig rig_;
  sim::BaseMotion base_;
  bool base_input_ = false;
  double T_ = 1e-4;
  std::vector<double> u_, x0_in_, v0_in_, x0_, v0_, x1_, v1_;
};

}  // namespace skyreach_fmu
