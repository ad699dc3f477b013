// The controller FMU's model: the model-reaching controller (DynamicController) with its inputs,
// outputs and parameters addressed by value reference (the exporter, python/skyreach/fmu.py,
// numbers the modelDescription.xml the same way, from the same list:
// SKYREACH_CONTROLLER_CONFIG_FIELDS):
//   0                       time (s): the independent variable of FMI 3.0, the end of the last step
//   1                       engage (Boolean input): engage() on its rising edge, disengage() on falling
//   2                       status (Integer output): the StepStatus of the last sample
//   100 + i, 200 + i        gap d_i (m) and geophone g_i (m/s) of DOF i (Real inputs)
//   300 + j                 u_j (V) of actuator j (Real output)
//   400 + i                 sigma-hat_i (m/s) of DOF i (Real output), eq. (16)
//   10000 + k               a-hat_k (Real output), eq. (18) order
//   1000000 + 10000 f + e   element e of the f-th configuration field (fmu_model.hpp)
// Nothing here allocates after configure(): a step runs step() on preallocated vectors.
#pragma once

#include <skyreach/controller.hpp>

#include "fmu_model.hpp"

namespace skyreach_fmu {

using skyreach::DynamicConfig;
using skyreach::DynamicController;

constexpr unsigned vr_engage = 1, vr_status = 2, vr_gap = 100, vr_geophone = 200, vr_u = 300, vr_sigma = 400,
                   vr_estimates = 10000;

// SKYREACH_CONTROLLER_CONFIG_FIELDS as a field list: "controller.<name>", c.<member>.
struct ControllerFields {
  template <class F>
  static bool visit(DynamicConfig& c, unsigned index, F&& f) {
    unsigned k = 0;
#define SKYREACH_FMU_FIELD(name, member) \
  if (index == k++) {                    \
    f("controller." #name, c.member);    \
    return true;                         \
  }
    SKYREACH_CONTROLLER_CONFIG_FIELDS(SKYREACH_FMU_FIELD)
#undef SKYREACH_FMU_FIELD
    return false;
  }
};

class ControllerModel final : public Model {
  using Fields = FieldTable<DynamicConfig, ControllerFields>;

 public:
  static constexpr const char* magic = "skyreach-controller-fmu 1";

  // A model of this configuration (n DOF, r actuators), as load_lines() would leave it: tests use it.
  void assign(const DynamicConfig& cfg, int n, int r) {
    cfg_ = cfg;
    n_ = n;
    r_ = r;
    finish_load();
  }
  void finish_load() {
    gap_.setZero(n_);
    geophone_.setZero(n_);
  }

  std::unique_ptr<Model> clone() const override { return std::make_unique<ControllerModel>(*this); }
  void copy_from(const Model& other) override { *this = static_cast<const ControllerModel&>(other); }

  int parameters() const { return static_cast<int>(ctl_.parameters()); }
  double sample_rate_hz() const override { return cfg_.sample_rate_hz; }

  // Configures the controller from the parameters as set; the error names the field (controller.<f>).
  bool configure(std::string& error) override {
    const skyreach::ConfigStatus s = ctl_.configure(cfg_);
    configured_ = s.ok();
    if (!configured_) {
      error = std::string("controller.") + s.field + ": " + s.message;
      return false;
    }
    last_ = skyreach::StepStatus::Ok;
    engaged_input_ = false;
    return true;
  }

  void run(long samples) noexcept override {
    for (long k = 0; k < samples; ++k) {
      if (engage_ && !engaged_input_) ctl_.engage();
      if (!engage_ && engaged_input_) ctl_.disengage();
      engaged_input_ = engage_;
      last_ = ctl_.step(gap_, geophone_);
    }
  }

  // ---- variables ----
  VarKind kind(unsigned vr) const override {
    if (vr == vr_time) return VarKind::Real;
    if (vr == vr_engage) return VarKind::Boolean;
    if (vr == vr_status) return VarKind::Integer;
    if (in_range(vr, vr_gap, n_) || in_range(vr, vr_geophone, n_) || in_range(vr, vr_u, r_) ||
        in_range(vr, vr_sigma, n_) || in_range(vr, vr_estimates, parameters()))
      return VarKind::Real;
    return Fields::kind(cfg_, vr);
  }

  bool get_real(unsigned vr, double& v) const override {
    if (vr == vr_time) return v = time_, true;
    if (in_range(vr, vr_gap, n_)) return v = gap_(vr - vr_gap), true;
    if (in_range(vr, vr_geophone, n_)) return v = geophone_(vr - vr_geophone), true;
    if (configured_ && in_range(vr, vr_u, r_)) return v = ctl_.output()(vr - vr_u), true;
    if (configured_ && in_range(vr, vr_sigma, n_)) return v = ctl_.sigma()(vr - vr_sigma), true;
    if (configured_ && in_range(vr, vr_estimates, parameters())) return v = ctl_.estimates()(vr - vr_estimates), true;
    if (!configured_ && (in_range(vr, vr_u, r_) || in_range(vr, vr_sigma, n_))) return v = 0.0, true;
    return Fields::get_real(cfg_, vr, v);
  }
  bool get_integer(unsigned vr, int& v) const override {
    if (vr == vr_status) return v = static_cast<int>(last_), true;
    return Fields::get_integer(cfg_, vr, v);
  }
  bool get_boolean(unsigned vr, bool& v) const override {
    if (vr == vr_engage) return v = engage_, true;
    return Fields::get_boolean(cfg_, vr, v);
  }
  bool get_string(unsigned vr, const char*& v) const override { return Fields::get_string(cfg_, vr, v); }

  // Inputs at any time; parameters (why says which and why not) only before configure().
  bool set_real(unsigned vr, double v, std::string& why) override {
    if (in_range(vr, vr_gap, n_)) return gap_(vr - vr_gap) = v, true;
    if (in_range(vr, vr_geophone, n_)) return geophone_(vr - vr_geophone) = v, true;
    return parameter_settable(vr, why) && Fields::set_real(cfg_, vr, v, why);
  }
  bool set_integer(unsigned vr, int v, std::string& why) override {
    return parameter_settable(vr, why) && Fields::set_integer(cfg_, vr, v, why);
  }
  bool set_boolean(unsigned vr, bool v, std::string& why) override {
    if (vr == vr_engage) return engage_ = v, true;
    return parameter_settable(vr, why) && Fields::set_boolean(cfg_, vr, v, why);
  }
  bool set_string(unsigned vr, const char* v, std::string& why) override {
    return parameter_settable(vr, why) && Fields::set_string(cfg_, vr, v, why);
  }
  std::string name_of(unsigned vr) const override { return Fields::name_of(cfg_, vr); }

 protected:
  bool resize_field(unsigned f, long rows, long cols) override { return Fields::resize(cfg_, f, rows, cols); }

 private:
  DynamicConfig cfg_;
  DynamicController ctl_;
  Eigen::VectorXd gap_, geophone_;
  bool engage_ = false, engaged_input_ = false;
  skyreach::StepStatus last_ = skyreach::StepStatus::NotConfigured;
};

}  // namespace skyreach_fmu
