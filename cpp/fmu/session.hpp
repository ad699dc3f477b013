// An FMU instance's life cycle and FMU state over either model, the same for FMI 2.0 and 3.0.
#pragma once

#include <fstream>
#include <memory>
#include <new>
#include <string>

#include "controller_model.hpp"
#include "fmu_model.hpp"
#include "rig_model.hpp"

namespace skyreach_fmu {

// The resource file the exporter writes (python/skyreach/fmu.py): its first line names the model.
constexpr const char* resource_file = "model.txt";

template <class M>
std::unique_ptr<Model> read_model(std::istream& in, const std::string& path, std::string& error) {
  auto m = std::make_unique<M>();
  if (!m->load_lines(in, path, error)) return nullptr;
  m->finish_load();
  return m;
}

// The model of an FMU from its resources directory (ending in '/'), or null with the reason.
inline std::unique_ptr<Model> load_model(const std::string& resources, std::string& error) {
  const std::string path = resources + resource_file;
  std::ifstream in(path);
  if (!in) {
    error = "cannot read " + path + " (the FMU's resources/" + resource_file + ")";
    return nullptr;
  }
  std::string first;
  std::getline(in, first);
  if (first == ControllerModel::magic) return read_model<ControllerModel>(in, path, error);
  if (first == RigModel::magic) return read_model<RigModel>(in, path, error);
  error = path + ": not a skyreach FMU resource (its first line is '" + ControllerModel::magic + "' or '" +
          RigModel::magic + "')";
  return nullptr;
}

// One FMU instance's model through its life, the same for FMI 2.0 and 3.0: instantiated (parameters
// settable), initializing, stepping; reset returns to the start values. It is also what an FMU state
// holds (the fmi*FMUstate functions copy a Session; the instance's name and callbacks are not part of it).
class Session {
 public:
  enum class Phase { Instantiated, Initializing, Stepping, Terminated, Error };

  Session() = default;
  Session(const Session& o) : phase_(o.phase_) {
    if (o.model_) model_ = o.model_->clone();
    if (o.initial_) initial_ = o.initial_->clone();
  }
  Session& operator=(const Session& o) {
    if (this == &o) return *this;
    phase_ = o.phase_;
    assign(model_, o.model_);
    assign(initial_, o.initial_);
    return *this;
  }

  // `resources`: the FMU's resources directory (ending in '/').
  bool load(const std::string& resources, std::string& error) {
    model_ = load_model(resources, error);
    if (!model_) return false;
    initial_ = model_->clone();
    return true;
  }
  Model& model() { return *model_; }
  const Model& model() const { return *model_; }

  void enter_initialization() { phase_ = Phase::Initializing; }
  // Configures the model from the parameters as set; the error names the field.
  bool exit_initialization(std::string& error) {
    const bool ok = model_->configure(error);
    phase_ = ok ? Phase::Stepping : Phase::Error;
    return ok;
  }
  void terminate() { phase_ = Phase::Terminated; }
  void reset() {
    model_->copy_from(*initial_);
    phase_ = Phase::Instantiated;
  }
  // A communication step of h seconds from t (`function` names the FMI call in a message). No
  // allocation when it is taken.
  bool step(double t, double h, const char* function, std::string& error) {
    if (phase_ != Phase::Stepping) {
      error = std::string(function) + ": initialize the FMU first (ExitInitializationMode)";
      return false;
    }
    model_->set_time(t);
    return model_->do_step(h, function, error);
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

 private:
  static void assign(std::unique_ptr<Model>& to, const std::unique_ptr<Model>& from) {
    if (!from)
      to.reset();
    else if (to)
      to->copy_from(*from);
    else
      to = from->clone();
  }

  std::unique_ptr<Model> model_, initial_;  // initial_: as instantiated, what reset() returns to
  Phase phase_ = Phase::Instantiated;
};

}  // namespace skyreach_fmu
