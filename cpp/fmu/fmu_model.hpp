// What the skyreach FMUs' models share, independent of the FMI version: a model's variables by value
// reference (Model), its parameters as a list of configuration fields (FieldTable) and the resource
// file the exporter writes (Model::load_lines). The two models are the controller
// (controller_model.hpp) and the rig (rig_model.hpp); session.hpp holds an instance's life cycle
// and FMU state, and fmi2.cpp and fmi3.cpp are the FMI functions over it: one binary per version
// for both models (the resource file says which model an FMU is).
//
// Parameters: value reference 1000000 + 10000 f + e is element e (row-major) of the f-th field of
// the model's list; Real, Integer, Boolean or String (a choice, by its name) as the field is.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

namespace skyreach_fmu {

enum class VarKind { Real, Integer, Boolean, String, None };

constexpr unsigned vr_time = 0, vr_fields = 1000000, field_stride = 10000;
constexpr int max_dofs = 100;

template <class T>
struct IsEigen : std::false_type {};
template <class S, int R, int C, int O, int MR, int MC>
struct IsEigen<Eigen::Matrix<S, R, C, O, MR, MC>> : std::true_type {};
template <class T>
struct IsIntVector : std::false_type {};
template <>
struct IsIntVector<std::vector<int>> : std::true_type {};

// The FMI type of a field's elements.
template <class T>
constexpr VarKind kind_of() {
  if constexpr (IsEigen<T>::value || std::is_same_v<T, double>)
    return VarKind::Real;
  else if constexpr (std::is_same_v<T, bool>)
    return VarKind::Boolean;
  else if constexpr (std::is_enum_v<T>)
    return VarKind::String;
  else if constexpr (std::is_integral_v<T> || IsIntVector<T>::value)
    return VarKind::Integer;
  else
    return VarKind::None;
}

// An enum field's choice by name: the core's to_string (the one spelling), found by argument lookup.
template <class E>
bool parse_choice(const char* text, E& out) {
  for (int v = 0; v < 8; ++v) {
    const E e = static_cast<E>(v);
    const char* name = to_string(e);
    if (std::strcmp(name, "unknown") != 0 && std::strcmp(name, text) == 0) {
      out = e;
      return true;
    }
  }
  return false;
}

// The parameters of a configuration `Config` whose fields `Fields::visit(c, index, f)` lists, calling
// f(key, member) ("plant.M", c.plant.M) for field `index` (false past the end).
template <class Config, class Fields>
class FieldTable {
 public:
  static VarKind kind(const Config& c, unsigned vr) {
    VarKind k = VarKind::None;
    element(c, vr, [&](auto& m, long) { k = kind_of<std::decay_t<decltype(m)>>(); });
    return k;
  }
  static bool get_real(const Config& c, unsigned vr, double& v) {
    bool ok = false;
    element(c, vr, [&](auto& m, long e) {
      using T = std::decay_t<decltype(m)>;
      if constexpr (IsEigen<T>::value)
        v = m.data()[storage_index(m, e)], ok = true;
      else if constexpr (std::is_same_v<T, double>)
        v = m, ok = true;
    });
    return ok;
  }
  static bool get_integer(const Config& c, unsigned vr, int& v) {
    bool ok = false;
    element(c, vr, [&](auto& m, long e) {
      using T = std::decay_t<decltype(m)>;
      if constexpr (IsIntVector<T>::value)
        v = m[static_cast<std::size_t>(e)], ok = true;
      else if constexpr (kind_of<T>() == VarKind::Integer)
        v = static_cast<int>(m), ok = true;
    });
    return ok;
  }
  static bool get_boolean(const Config& c, unsigned vr, bool& v) {
    bool ok = false;
    element(c, vr, [&](auto& m, long) {
      if constexpr (std::is_same_v<std::decay_t<decltype(m)>, bool>) v = m, ok = true;
    });
    return ok;
  }
  static bool get_string(const Config& c, unsigned vr, const char*& v) {
    bool ok = false;
    element(c, vr, [&](auto& m, long) {
      if constexpr (std::is_enum_v<std::decay_t<decltype(m)>>) v = to_string(m), ok = true;
    });
    return ok;
  }

  // False, with the reason in `why`, for a value reference that is not a parameter of this type.
  static bool set_real(Config& c, unsigned vr, double v, std::string& why) {
    return set(c, vr, why, [&](auto& m, long e) {
      using T = std::decay_t<decltype(m)>;
      if constexpr (IsEigen<T>::value)
        return m.data()[storage_index(m, e)] = v, true;
      else if constexpr (std::is_same_v<T, double>)
        return m = v, true;
      else
        return false;
    });
  }
  static bool set_integer(Config& c, unsigned vr, int v, std::string& why) {
    return set(c, vr, why, [&](auto& m, long e) {
      using T = std::decay_t<decltype(m)>;
      if constexpr (IsIntVector<T>::value) {
        return m[static_cast<std::size_t>(e)] = v, true;
      } else if constexpr (kind_of<T>() == VarKind::Integer) {
        if (std::is_unsigned_v<T> && v < 0) {
          why = name_of(c, vr) + " must be >= 0, got " + std::to_string(v);
          return false;
        }
        return m = static_cast<T>(v), true;
      } else {
        return false;
      }
    });
  }
  static bool set_boolean(Config& c, unsigned vr, bool v, std::string& why) {
    return set(c, vr, why, [&](auto& m, long) {
      if constexpr (std::is_same_v<std::decay_t<decltype(m)>, bool>)
        return m = v, true;
      else
        return false;
    });
  }
  static bool set_string(Config& c, unsigned vr, const char* v, std::string& why) {
    return set(c, vr, why, [&](auto& m, long) {
      if constexpr (std::is_enum_v<std::decay_t<decltype(m)>>) {
        if (parse_choice(v, m)) return true;
        why = name_of(c, vr) + ": '" + v + "' is not one of its choices";
        return false;
      } else {
        return false;
      }
    });
  }

  // Gives field f its exporter's shape (a matrix rows x cols, a vector rows); false if f is none.
  static bool resize(Config& c, unsigned f, long rows, long cols) {
    if (rows < 0 || cols < 0 || rows * std::max(cols, 1L) > static_cast<long>(field_stride)) return false;
    return Fields::visit(c, f, [&](const char*, auto& m) {
      using T = std::decay_t<decltype(m)>;
      if constexpr (IsEigen<T>::value)
        m.setZero(rows, T::ColsAtCompileTime == 1 ? 1 : cols);
      else if constexpr (IsIntVector<T>::value)
        m.assign(static_cast<std::size_t>(rows), 0);
    });
  }

  // The parameter's name for messages: "plant.M[3]" (element 3, row-major), or the value reference.
  static std::string name_of(const Config& c, unsigned vr) {
    std::string out = "value reference " + std::to_string(vr);
    if (vr < vr_fields) return out;
    Fields::visit(const_cast<Config&>(c), (vr - vr_fields) / field_stride, [&](const char* key, auto&) {
      out = std::string(key) + "[" + std::to_string((vr - vr_fields) % field_stride) + "]";
    });
    return out;
  }

 private:
  // Row-major element e of a matrix (the exporter's order) in Eigen's column-major storage.
  template <class M>
  static long storage_index(const M& m, long e) {
    const long cols = m.cols(), row = e / cols, col = e % cols;
    return col * m.rows() + row;
  }

  // f(member, e) for the element vr addresses, if it exists (fields are visited through a non-const
  // reference and handed on as const or not as the caller is).
  template <class C, class F>
  static void element(C& c, unsigned vr, F&& f) {
    if (vr < vr_fields) return;
    const unsigned field = (vr - vr_fields) / field_stride;
    const long e = static_cast<long>((vr - vr_fields) % field_stride);
    Fields::visit(const_cast<Config&>(c), field, [&](const char*, auto& m) {
      using T = std::decay_t<decltype(m)>;
      using Ref = std::conditional_t<std::is_const_v<C>, const T&, T&>;
      long size = 1;  // a scalar field is one element; an array field has its elements
      if constexpr (IsEigen<T>::value || IsIntVector<T>::value) size = static_cast<long>(m.size());
      if (e < size) f(static_cast<Ref>(m), e);
    });
  }

  template <class F>
  static bool set(Config& c, unsigned vr, std::string& why, F&& f) {
    bool ok = false, found = false;
    element(c, vr, [&](auto& m, long e) {
      found = true;
      ok = f(m, e);
    });
    if (!found)
      why = "no variable has " + name_of(c, vr);
    else if (!ok && why.empty())
      why = name_of(c, vr) + " is not of this type";
    return ok;
  }
};

// A model's variables by value reference, its configuration and its communication steps: what
// the FMI functions of both versions call. Parameters are set before initialization ends;
// configure() then builds the model, and its error names the field as the core's configure() does.
class Model {
 public:
  virtual ~Model() = default;
  virtual std::unique_ptr<Model> clone() const = 0;
  // `other` is a model of the same kind (an FMU state of this instance): copied without allocating
  // when the sizes agree.
  virtual void copy_from(const Model& other) = 0;

  virtual VarKind kind(unsigned vr) const = 0;
  virtual bool get_real(unsigned vr, double& v) const = 0;
  virtual bool get_integer(unsigned vr, int& v) const = 0;
  virtual bool get_boolean(unsigned vr, bool& v) const = 0;
  virtual bool get_string(unsigned vr, const char*& v) const = 0;
  virtual bool set_real(unsigned vr, double v, std::string& why) = 0;
  virtual bool set_integer(unsigned vr, int v, std::string& why) = 0;
  virtual bool set_boolean(unsigned vr, bool v, std::string& why) = 0;
  virtual bool set_string(unsigned vr, const char* v, std::string& why) = 0;
  virtual std::string name_of(unsigned vr) const = 0;

  virtual double sample_rate_hz() const = 0;
  virtual bool configure(std::string& error) = 0;
  // `samples` samples with the inputs held. No allocation.
  virtual void run(long samples) noexcept = 0;

  bool configured() const { return configured_; }
  void set_time(double t) noexcept { time_ = t; }
  double time() const { return time_; }

  // A communication step of h seconds: round(h fs) samples; false (why in `error`) unless h is a
  // whole number >= 1 of sample periods. `function` names the FMI call for the message.
  bool do_step(double h, const char* function, std::string& error) noexcept {
    const double fs = sample_rate_hz(), samples = h * fs, whole = std::round(samples);
    if (!(whole >= 1.0) || std::fabs(samples - whole) > 1e-6 * whole) {
      char text[320];
      std::snprintf(text, sizeof text,
                    "%s: the communication step %.17g s is not a multiple of the sample period 1/fs = %.17g s "
                    "(controller.sample_rate_hz = %g Hz); use a step of k/fs, k >= 1",
                    function, h, 1.0 / fs, fs);
      error = text;  // (a refused step may allocate its message; a taken one does not)
      return false;
    }
    run(static_cast<long>(whole));
    time_ += whole / fs;
    return true;
  }

  // Reads the exporter's resource file: a first line `magic` ("skyreach-controller-fmu 1"), then
  // "dofs n", "actuators r", "shape f rows cols" (before the field's values) and one line per
  // parameter value, "<real|integer|boolean|string> vr value". Returns false with the reason.
  bool load_lines(std::istream& in, const std::string& path, std::string& error) {
    std::string line, word;
    while (std::getline(in, line)) {
      std::istringstream s(line);
      if (!(s >> word)) continue;
      if (word == "dofs" || word == "actuators") {
        long v = 0;
        s >> v;
        if (v < 1 || v > max_dofs) {
          error = path + ": " + word + " must be 1.." + std::to_string(max_dofs) + ", got " + std::to_string(v);
          return false;
        }
        (word == "dofs" ? n_ : r_) = static_cast<int>(v);
      } else if (word == "shape") {
        unsigned f = 0;
        long rows = 0, cols = 0;
        s >> f >> rows >> cols;
        if (!resize_field(f, rows, cols)) {
          error = path + ": field " + std::to_string(f) + " cannot take the shape " + std::to_string(rows) + " x " +
                  std::to_string(cols);
          return false;
        }
      } else if (word == "real" || word == "integer" || word == "boolean" || word == "string") {
        unsigned vr = 0;
        s >> vr;
        std::string value, why;
        std::getline(s >> std::ws, value);
        if (!set_text(vr, value, why)) {
          error = path + ": " + why;
          return false;
        }
      } else {
        error = path + ": unknown line '" + line + "'";
        return false;
      }
    }
    if (n_ < 1 || r_ < 1) {
      error = path + ": no dofs or actuators line";
      return false;
    }
    return true;
  }

  int dofs() const { return n_; }
  int actuators() const { return r_; }

 protected:
  virtual bool resize_field(unsigned f, long rows, long cols) = 0;

  // A parameter may change only before configure().
  bool parameter_settable(unsigned vr, std::string& why) const {
    if (!configured_) return true;
    why = name_of(vr) + " is a parameter: it is set before initialization ends (or after a reset)";
    return false;
  }
  static bool in_range(unsigned vr, unsigned base, long count) { return vr >= base && vr < base + count; }

  int n_ = 0, r_ = 0;
  bool configured_ = false;
  double time_ = 0.0;

 private:
  bool set_text(unsigned vr, const std::string& value, std::string& why) {
    switch (kind(vr)) {
      case VarKind::Real: return set_real(vr, std::strtod(value.c_str(), nullptr), why);
      case VarKind::Integer: return set_integer(vr, static_cast<int>(std::strtol(value.c_str(), nullptr, 10)), why);
      case VarKind::Boolean: return set_boolean(vr, value == "1" || value == "true", why);
      case VarKind::String: return set_string(vr, value.c_str(), why);
      case VarKind::None: break;
    }
    why = "no variable has " + name_of(vr);
    return false;
  }
};

}  // namespace skyreach_fmu
