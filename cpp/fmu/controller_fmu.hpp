// The controller FMU's model, independent of the FMI version: the model-reaching controller
// (DynamicController) with its inputs, outputs and parameters addressed by value reference.
//
// Value references (the exporter, python/skyreach/fmu.py, numbers the modelDescription.xml the same
// way, from the same list: SKYREACH_CONTROLLER_CONFIG_FIELDS):
//   0                       time (s): the independent variable of FMI 3.0, the end of the last step
//   1                       engage (Boolean input): engage() on its rising edge, disengage() on falling
//   2                       status (Integer output): the StepStatus of the last sample
//   100 + i, 200 + i        gap d_i (m) and geophone g_i (m/s) of DOF i (Real inputs)
//   300 + j                 u_j (V) of actuator j (Real output)
//   400 + i                 sigma-hat_i (m/s) of DOF i (Real output), eq. (16)
//   10000 + k               a-hat_k (Real output), eq. (18) order
//   1000000 + 10000 f + e   element e (row-major) of the f-th configuration field: Real, Integer,
//                           Boolean or String (a choice, by its name) as the field is
// Parameters are set while instantiated or initializing; exiting initialization configures the
// controller, whose error names the field. Nothing here allocates after configure(): doStep() runs
// step() on preallocated vectors.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <new>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <skyreach/controller.hpp>

namespace skyreach_fmu {

using skyreach::DynamicConfig;
using skyreach::DynamicController;

enum class VarKind { Real, Integer, Boolean, String, None };

constexpr unsigned vr_time = 0, vr_engage = 1, vr_status = 2, vr_gap = 100, vr_geophone = 200, vr_u = 300,
                   vr_sigma = 400, vr_estimates = 10000, vr_fields = 1000000, field_stride = 10000;
constexpr int max_dofs = 100;

// One configuration field by its index in SKYREACH_CONTROLLER_CONFIG_FIELDS: f(name, member).
template <class F>
bool visit_field(DynamicConfig& c, unsigned index, F&& f) {
  unsigned k = 0;
#define SKYREACH_FMU_FIELD(name, member) \
  if (index == k++) {                    \
    f(#name, c.member);                  \
    return true;                         \
  }
  SKYREACH_CONTROLLER_CONFIG_FIELDS(SKYREACH_FMU_FIELD)
#undef SKYREACH_FMU_FIELD
  return false;
}

template <class T>
struct IsEigen : std::false_type {};
template <class S, int R, int C, int O, int MR, int MC>
struct IsEigen<Eigen::Matrix<S, R, C, O, MR, MC>> : std::true_type {};

template <class T>
constexpr VarKind kind_of() {
  if constexpr (IsEigen<T>::value || std::is_same_v<T, double>)
    return VarKind::Real;
  else if constexpr (std::is_same_v<T, bool>)
    return VarKind::Boolean;
  else if constexpr (std::is_enum_v<T>)
    return VarKind::String;
  else if constexpr (std::is_integral_v<T>)
    return VarKind::Integer;
  else
    return VarKind::None;
}

// The names of an enum field's choices, in code order (the core's to_string, the one spelling).
template <class E>
bool parse_choice(const char* text, E& out) {
  for (int v = 0; v < 8; ++v) {
    const E e = static_cast<E>(v);
    const char* name = skyreach::to_string(e);
    if (std::strcmp(name, "unknown") != 0 && std::strcmp(name, text) == 0) {
      out = e;
      return true;
    }
  }
  return false;
}

class ControllerModel {
 public:
  // Builds the configuration from the exporter's resource file (start values): sizes, shapes, values.
  // On failure returns false with the reason in `error`.
  bool load(const std::string& path, std::string& error) {
    std::ifstream in(path);
    if (!in) {
      error = "cannot read " + path + " (the FMU's resources/controller.txt)";
      return false;
    }
    std::string line, word;
    std::getline(in, line);
    if (line.rfind("skyreach-controller-fmu 1", 0) != 0) {
      error = path + ": not a skyreach controller FMU resource (format 1)";
      return false;
    }
    while (std::getline(in, line)) {
      std::istringstream s(line);
      s >> word;
      if (word == "dofs")
        s >> n_;
      else if (word == "actuators")
        s >> r_;
      else if (word == "shape") {
        unsigned f = 0;
        long rows = 0, cols = 0;
        s >> f >> rows >> cols;
        visit_field(cfg_, f, [&](const char*, auto& m) {
          using T = std::decay_t<decltype(m)>;
          if constexpr (IsEigen<T>::value) m.setZero(rows, T::ColsAtCompileTime == 1 ? 1 : cols);
        });
      } else if (word == "real" || word == "integer" || word == "boolean" || word == "string") {
        unsigned vr = 0;
        s >> vr;
        std::string value;
        std::getline(s >> std::ws, value);
        std::string why;
        if (!set_text(vr, value, why)) {
          error = path + ": " + why;
          return false;
        }
      }
    }
    if (n_ < 1 || n_ > max_dofs || r_ < 1 || r_ > max_dofs) {
      error = path + ": dofs and actuators must be 1.." + std::to_string(max_dofs);
      return false;
    }
    gap_.setZero(n_);
    geophone_.setZero(n_);
    return true;
  }

  // A model of this configuration (n DOF, r actuators), as load() would leave it: tests use it.
  void assign(const DynamicConfig& cfg, int n, int r) {
    cfg_ = cfg;
    n_ = n;
    r_ = r;
    gap_.setZero(n_);
    geophone_.setZero(n_);
  }

  int dofs() const { return n_; }
  int actuators() const { return r_; }
  int parameters() const { return static_cast<int>(ctl_.parameters()); }
  double sample_rate_hz() const { return cfg_.sample_rate_hz; }
  bool configured() const { return configured_; }

  // Configures the controller from the parameters as set; the error names the field (controller.<f>).
  bool configure(std::string& error) {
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

  // Runs `samples` control samples with the inputs held. No allocation.
  void run(long samples) noexcept {
    for (long k = 0; k < samples; ++k) {
      if (engage_ && !engaged_input_) ctl_.engage();
      if (!engage_ && engaged_input_) ctl_.disengage();
      engaged_input_ = engage_;
      last_ = ctl_.step(gap_, geophone_);
    }
  }

  // A communication step of h seconds: round(h fs) samples; false (why in `error`) unless h is a
  // whole number >= 1 of control periods. `function` names the FMI call for the message.
  bool do_step(double h, const char* function, std::string& error) noexcept {
    const double fs = cfg_.sample_rate_hz, samples = h * fs, whole = std::round(samples);
    if (!(whole >= 1.0) || std::fabs(samples - whole) > 1e-6 * whole) {
      char text[320];
      std::snprintf(text, sizeof text,
                    "%s: the communication step %.17g s is not a multiple of the control period 1/fs = %.17g s "
                    "(controller.sample_rate_hz = %g Hz); use a step of k/fs, k >= 1",
                    function, h, 1.0 / fs, fs);
      error = text;  // (a refused step may allocate its message; a taken one does not)
      return false;
    }
    run(static_cast<long>(whole));
    time_ += whole / fs;
    return true;
  }
  void set_time(double t) noexcept { time_ = t; }
  double time() const { return time_; }

  // ---- variables ----
  VarKind kind(unsigned vr) const {
    if (vr == vr_time) return VarKind::Real;
    if (vr == vr_engage) return VarKind::Boolean;
    if (vr == vr_status) return VarKind::Integer;
    if (in_range(vr, vr_gap, n_) || in_range(vr, vr_geophone, n_) || in_range(vr, vr_u, r_) ||
        in_range(vr, vr_sigma, n_) || in_range(vr, vr_estimates, parameters()))
      return VarKind::Real;
    VarKind k = VarKind::None;
    field_element(vr, [&](auto& m, long) {
      using T = std::decay_t<decltype(m)>;
      k = kind_of<T>();
    });
    return k;
  }

  bool get_real(unsigned vr, double& v) const {
    if (vr == vr_time) return v = time_, true;
    if (in_range(vr, vr_gap, n_)) return v = gap_(vr - vr_gap), true;
    if (in_range(vr, vr_geophone, n_)) return v = geophone_(vr - vr_geophone), true;
    if (configured_ && in_range(vr, vr_u, r_)) return v = ctl_.output()(vr - vr_u), true;
    if (configured_ && in_range(vr, vr_sigma, n_)) return v = ctl_.sigma()(vr - vr_sigma), true;
    if (configured_ && in_range(vr, vr_estimates, parameters())) return v = ctl_.estimates()(vr - vr_estimates), true;
    if (!configured_ && (in_range(vr, vr_u, r_) || in_range(vr, vr_sigma, n_))) return v = 0.0, true;
    bool ok = false;
    field_element(vr, [&](auto& m, long e) {
      using T = std::decay_t<decltype(m)>;
      if constexpr (IsEigen<T>::value)
        v = m.data()[storage_index(m, e)], ok = true;
      else if constexpr (std::is_same_v<T, double>)
        v = m, ok = true;
    });
    return ok;
  }
  bool get_integer(unsigned vr, int& v) const {
    if (vr == vr_status) return v = static_cast<int>(last_), true;
    bool ok = false;
    field_element(vr, [&](auto& m, long) {
      using T = std::decay_t<decltype(m)>;
      if constexpr (kind_of<T>() == VarKind::Integer) v = static_cast<int>(m), ok = true;
    });
    return ok;
  }
  bool get_boolean(unsigned vr, bool& v) const {
    if (vr == vr_engage) return v = engage_, true;
    bool ok = false;
    field_element(vr, [&](auto& m, long) {
      using T = std::decay_t<decltype(m)>;
      if constexpr (std::is_same_v<T, bool>) v = m, ok = true;
    });
    return ok;
  }
  bool get_string(unsigned vr, const char*& v) const {
    bool ok = false;
    field_element(vr, [&](auto& m, long) {
      using T = std::decay_t<decltype(m)>;
      if constexpr (std::is_enum_v<T>) v = skyreach::to_string(m), ok = true;
    });
    return ok;
  }

  // Inputs at any time; parameters (why says which and why not) only before configure().
  bool set_real(unsigned vr, double v, std::string& why) {
    if (in_range(vr, vr_gap, n_)) return gap_(vr - vr_gap) = v, true;
    if (in_range(vr, vr_geophone, n_)) return geophone_(vr - vr_geophone) = v, true;
    return set_parameter(vr, why, [&](auto& m, long e) {
      using T = std::decay_t<decltype(m)>;
      if constexpr (IsEigen<T>::value)
        return m.data()[storage_index(m, e)] = v, true;
      else if constexpr (std::is_same_v<T, double>)
        return m = v, true;
      else
        return false;
    });
  }
  bool set_integer(unsigned vr, int v, std::string& why) {
    return set_parameter(vr, why, [&](auto& m, long) {
      using T = std::decay_t<decltype(m)>;
      if constexpr (kind_of<T>() == VarKind::Integer)
        return m = static_cast<T>(v), true;
      else
        return false;
    });
  }
  bool set_boolean(unsigned vr, bool v, std::string& why) {
    if (vr == vr_engage) return engage_ = v, true;
    return set_parameter(vr, why, [&](auto& m, long) {
      using T = std::decay_t<decltype(m)>;
      if constexpr (std::is_same_v<T, bool>)
        return m = v, true;
      else
        return false;
    });
  }
  bool set_string(unsigned vr, const char* v, std::string& why) {
    return set_parameter(vr, why, [&](auto& m, long) {
      using T = std::decay_t<decltype(m)>;
      if constexpr (std::is_enum_v<T>) {
        if (parse_choice(v, m)) return true;
        why = std::string("'") + v + "' is not one of its choices";
        return false;
      } else {
        return false;
      }
    });
  }

  // The field's dotted name for messages ("controller.P[3]").
  std::string name_of(unsigned vr) const {
    std::string out = "value reference " + std::to_string(vr);
    if (vr < vr_fields) return out;
    const unsigned f = (vr - vr_fields) / field_stride;
    visit_field(const_cast<DynamicConfig&>(cfg_), f, [&](const char* name, auto&) {
      out = std::string("controller.") + name + "[" + std::to_string((vr - vr_fields) % field_stride) + "]";
    });
    return out;
  }

 private:
  static bool in_range(unsigned vr, unsigned base, long count) { return vr >= base && vr < base + count; }

  // Row-major element e of a matrix (the exporter's order) in Eigen's column-major storage.
  template <class M>
  static long storage_index(const M& m, long e) {
    const long cols = m.cols(), row = e / cols, col = e % cols;
    return col * m.rows() + row;
  }

  template <class F>
  void field_element(unsigned vr, F&& f) const {
    if (vr < vr_fields) return;
    const unsigned field = (vr - vr_fields) / field_stride;
    const long e = static_cast<long>((vr - vr_fields) % field_stride);
    visit_field(const_cast<DynamicConfig&>(cfg_), field, [&](const char*, auto& m) {
      using T = std::decay_t<decltype(m)>;
      if constexpr (IsEigen<T>::value) {
        if (e < m.size()) f(m, e);
      } else if (e == 0) {
        f(m, e);
      }
    });
  }

  template <class F>
  bool set_parameter(unsigned vr, std::string& why, F&& f) {
    if (configured_) {
      why = name_of(vr) + " is a parameter: it is set before initialization ends (or after fmi2Reset)";
      return false;
    }
    bool ok = false, found = false;
    field_element(vr, [&](auto& m, long e) {
      found = true;
      ok = f(m, e);
    });
    if (!found)
      why = "no variable has " + name_of(vr);
    else if (!ok && why.empty())
      why = name_of(vr) + " is not of this type";
    return ok;
  }

  bool set_text(unsigned vr, const std::string& value, std::string& why) {
    switch (kind(vr)) {
      case VarKind::Real: return set_real(vr, std::strtod(value.c_str(), nullptr), why);
      case VarKind::Integer: return set_integer(vr, std::atoi(value.c_str()), why);
      case VarKind::Boolean: return set_boolean(vr, value == "1" || value == "true", why);
      case VarKind::String: return set_string(vr, value.c_str(), why);
      case VarKind::None: break;
    }
    why = "no variable has " + name_of(vr);
    return false;
  }

  DynamicConfig cfg_;
  DynamicController ctl_;
  Eigen::VectorXd gap_, geophone_;
  double time_ = 0.0;
  int n_ = 0, r_ = 0;
  bool engage_ = false, engaged_input_ = false, configured_ = false;
  skyreach::StepStatus last_ = skyreach::StepStatus::NotConfigured;
};

// One FMU instance's model through its life, the same for FMI 2.0 and 3.0: instantiated (parameters
// settable), initializing, stepping; reset returns to the start values. It is also what an FMU state
// holds (the fmi*FMUstate functions copy a Session; the instance's name and callbacks are not part of it).
class Session {
 public:
  enum class Phase { Instantiated, Initializing, Stepping, Terminated, Error };

  bool load(const std::string& path, std::string& error) {
    if (!model.load(path, error)) return false;
    initial_ = model;
    return true;
  }
  void enter_initialization() { phase_ = Phase::Initializing; }
  // Configures the controller from the parameters as set; the error names the field.
  bool exit_initialization(std::string& error) {
    const bool ok = model.configure(error);
    phase_ = ok ? Phase::Stepping : Phase::Error;
    return ok;
  }
  void terminate() { phase_ = Phase::Terminated; }
  void reset() {
    model = initial_;
    phase_ = Phase::Instantiated;
  }
  // A communication step of h seconds from t (`function` names the FMI call in a message). No
  // allocation when it is taken.
  bool step(double t, double h, const char* function, std::string& error) {
    if (phase_ != Phase::Stepping) {
      error = std::string(function) + ": initialize the FMU first (ExitInitializationMode)";
      return false;
    }
    model.set_time(t);
    return model.do_step(h, function, error);
  }

  // The fmi*GetFMUstate / SetFMUstate / FreeFMUstate of both versions: `state` is theirs (a void*).
  bool save_state(void*& state) const {
    if (state)
      *static_cast<Session*>(state) = *this;
    else
      state = new (std::nothrow) Session(*this);
    return state != nullptr;
  }
  void restore_state(const void* state) { *this = *static_cast<const Session*>(state); }
  static void free_state(void*& state) {
    delete static_cast<Session*>(state);
    state = nullptr;
  }

  ControllerModel model;

 private:
  Phase phase_ = Phase::Instantiated;
  ControllerModel initial_;  // as instantiated: what reset() returns to
};

}  // namespace skyreach_fmu
