// Python bindings of the simulator (skyreach::sim): plant, sensors, excitation, scenario
// configuration, the record channels, and the closed-loop runner simulate(), which runs the whole
// record in C++ with the GIL released, writing the recorded rows straight into numpy arrays (or,
// for records too big for memory or given a record_dir, into .npy files: npy_sink.hpp).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <skyreach/sim/npy_sink.hpp>
#include <skyreach/sim/rig_fields.hpp>
#include <skyreach/sim/simulation.hpp>

#include "bind_common.hpp"

namespace py = pybind11;
using namespace skyreach;
using namespace skyreach::sim;

namespace {

FrictionModel parse_friction(const std::string& s) {
  FrictionModel m;
  if (!parse_friction_model(s.c_str(), m))
    throw py::value_error("plant.friction_model: must be 'coulomb', 'stribeck' or 'lugre', got '" + s + "'");
  return m;
}

BaseSensorKind parse_base_sensor(const std::string& s) {
  BaseSensorKind k;
  if (!parse_base_sensor_kind(s.c_str(), k))
    throw py::value_error("sensors.base_sensor: must be 'ideal' or 'band_limited', got '" + s + "'");
  return k;
}

ControlLaw parse_law(const std::string& s) {
  ControlLaw l;
  if (!parse_control_law(s.c_str(), l))
    throw py::value_error("law: must be 'model_reaching' or 'model_reference', got '" + s + "'");
  return l;
}

Precision parse_prec(const std::string& s) {
  Precision p;
  if (!parse_precision(s.c_str(), p)) throw py::value_error("precision: must be 'double' or 'float', got '" + s + "'");
  return p;
}

Integrator parse_integrator_name(const std::string& s) {
  Integrator i;
  if (!parse_integrator(s.c_str(), i)) throw py::value_error("integrator: must be 'exact' or 'rk4', got '" + s + "'");
  return i;
}

FaultKind parse_fault_kind_name(const std::string& s) {
  FaultKind k;
  if (!parse_fault_kind(s.c_str(), k))
    throw py::value_error("kind: must be 'dropout', 'stuck', 'spike', 'bias', 'gain' or 'saturation', got '" + s + "'");
  return k;
}

FaultChannel parse_fault_channel_name(const std::string& s) {
  FaultChannel c;
  if (!parse_fault_channel(s.c_str(), c))
    throw py::value_error("channel: must be 'gap', 'geophone' or 'actuator', got '" + s + "'");
  return c;
}

RecordDtype parse_dtype(const std::string& s) {
  RecordDtype d;
  if (!parse_record_dtype(s.c_str(), d))
    throw py::value_error("record_dtype: must be 'float64' or 'float32', got '" + s + "'");
  return d;
}

std::string channel_list() {
  std::string known;
  for (int k = 0; k < channel_count; ++k) known += std::string(k ? ", " : "") + record_channels[k].name;
  return known;
}

// SimulationConfig.record: an iterable of channel names (not a bare string), each one known.
std::vector<std::string> parse_record(const py::object& v) {
  if (py::isinstance<py::str>(v) || py::isinstance<py::bytes>(v) || !py::hasattr(v, "__iter__"))
    throw py::type_error("record: expected a list of channel names, got " +
                         std::string(py::str(py::type::of(v).attr("__name__"))));
  std::vector<std::string> names;
  for (py::handle h : v) {
    if (!py::isinstance<py::str>(h))
      throw py::type_error("record: expected channel names (str), got " +
                           std::string(py::str(py::type::of(h).attr("__name__"))));
    names.push_back(h.cast<std::string>());
    if (find_channel(names.back().c_str()) < 0)
      throw py::value_error("record: unknown channel '" + names.back() + "'; the channels are " + channel_list());
  }
  return names;
}

const char* to_string(Width w) {
  switch (w) {
    case Width::One: return "one";
    case Width::Dofs: return "dofs";
    case Width::Actuators: return "actuators";
    default: return "parameters";
  }
}

const char* to_string(ChannelKind k) {
  switch (k) {
    case ChannelKind::Real: return "real";
    case ChannelKind::Time: return "time";
    case ChannelKind::Bool: return "bool";
    default: return "code";
  }
}

ExcitationKind parse_kind(const std::string& s) {
  ExcitationKind k;
  if (!parse_excitation_kind(s.c_str(), k))
    throw py::value_error("excitation.kind: must be 'sine', 'random', 'none' or 'recorded', got '" + s + "'");
  return k;
}

// A recorded base-motion array: (samples, n) or 1-D (samples,), taken as (samples, 1).
Eigen::MatrixXd to_record(const py::object& obj, const char* field) {
  auto a = py::array_t<double, py::array::f_style | py::array::forcecast>::ensure(obj);
  if (!a) throw py::value_error(std::string(field) + ": expected an array of numbers");
  if (a.ndim() == 1) return Eigen::Map<const Eigen::MatrixXd>(a.data(), a.shape(0), 1);
  if (a.ndim() == 2) return Eigen::Map<const Eigen::MatrixXd>(a.data(), a.shape(0), a.shape(1));
  throw py::value_error(std::string(field) + ": expected a 1-D or 2-D array (samples, n), got " +
                        std::to_string(a.ndim()) + "-D");
}

// ---- simulate(): sinks, the monitor, the result ----

// simulate() calls in progress compare their start generation with this one: stop_all_runs()
// bumps it, and every run then stops as if Ctrl-C had reached it.
std::atomic<unsigned> stop_generation{0};

// The RunMonitor of simulate(): Ctrl-C (the main thread's signal handlers), stop_all_runs() and
// the progress callback. poll() comes every RunMonitor::interval samples, far too often to take
// the GIL each time (up to ~2500 times a second at 1e7 samples/s): it reads a clock first and
// takes the GIL at most every gil_interval, and calls progress at most every progress_interval.
class PythonMonitor final : public RunMonitor {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr std::chrono::milliseconds gil_interval{20}, progress_interval{200};

  // With the GIL. `signals`: this thread runs Python's signal handlers (the main thread).
  PythonMonitor(bool signals, py::object progress)
      : signals_(signals),
        has_progress_(!progress.is_none()),
        progress_(std::move(progress)),
        generation_(stop_generation.load()),
        last_gil_(Clock::now()),
        last_progress_(last_gil_) {}

  // After the run, with the GIL: a Ctrl-C (or stop_all_runs()) stopped it.
  bool interrupted() const { return interrupted_; }
  // After the run, with the GIL: raises what the signal handlers or the callback raised (other
  // than KeyboardInterrupt, which interrupted() reports).
  void raise_if_error() {
    if (error_) {
      error_->restore();
      error_.reset();
      throw py::error_already_set();
    }
  }

 protected:
  bool poll(Eigen::Index done, Eigen::Index total) override {
    if (stop_generation.load(std::memory_order_relaxed) != generation_) {
      interrupted_ = true;
      return false;
    }
    if (!signals_ && !has_progress_) return true;  // nothing to ask Python: never take the GIL
    const Clock::time_point now = Clock::now();
    if (now - last_gil_ < gil_interval) return true;
    const bool report = has_progress_ && now - last_progress_ >= progress_interval;
    if (!signals_ && !report) return true;
    last_gil_ = now;
    py::gil_scoped_acquire gil;
    if (signals_ && PyErr_CheckSignals() != 0) return stop_with_python_error();
    if (report) {
      last_progress_ = now;
      try {
        progress_(static_cast<long long>(done), static_cast<long long>(total));
      } catch (py::error_already_set& e) {
        e.restore();
        return stop_with_python_error();
      }
    }
    return true;
  }

 private:
  // With the GIL and a Python error set: a KeyboardInterrupt interrupts the run (its rows so far
  // are the result); any other error is kept for raise_if_error().
  bool stop_with_python_error() {
    if (PyErr_ExceptionMatches(PyExc_KeyboardInterrupt)) {
      PyErr_Clear();
      interrupted_ = true;
    } else {
      error_ = std::make_unique<py::error_already_set>();
    }
    return false;
  }

  bool signals_, has_progress_;
  py::object progress_;
  unsigned generation_;
  Clock::time_point last_gil_, last_progress_;
  bool interrupted_ = false;
  std::unique_ptr<py::error_already_set> error_;
};

py::dtype numpy_dtype(char type) {
  switch (type) {
    case 'd': return py::dtype("float64");
    case 'f': return py::dtype("float32");
    case 'b': return py::dtype("bool");
    default: return py::dtype("uint8");
  }
}

std::vector<py::ssize_t> channel_shape(const StoredChannel& c, Eigen::Index rows) {
  if (c.one_dimensional) return {static_cast<py::ssize_t>(rows)};
  return {static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(c.columns)};
}

// Records in memory: numpy arrays (C order, the stored dtypes) allocated in begin() with the GIL,
// written without it. Pages a run never reaches are never touched.
class ArraySink final : public RecordSink {
 public:
  bool begin(const RecordLayout& layout, Eigen::Index rows) override {
    channels_ = stored_channels(layout);
    py::gil_scoped_acquire gil;
    try {
      for (const StoredChannel& c : channels_) {
        py::array a(numpy_dtype(c.type), channel_shape(c, rows));
        data_.push_back(static_cast<char*>(a.mutable_data()));
        arrays_.push_back(std::move(a));
      }
    } catch (py::error_already_set&) {  // MemoryError
      error_ = std::make_unique<py::error_already_set>();
      arrays_.clear();
      return false;
    }
    return true;
  }
  bool write(Eigen::Index row, const double* values) override {
    for (std::size_t i = 0; i < channels_.size(); ++i)
      channels_[i].store(values, data_[i] + static_cast<std::size_t>(row) * channels_[i].row_bytes());
    return true;
  }
  void end(Eigen::Index rows) override { rows_ = rows; }

  // With the GIL: the arrays, cut to the rows written, into `out` by channel name.
  void finish(py::dict& out) {
    if (error_) {
      error_->restore();
      error_.reset();
      throw py::error_already_set();
    }
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      py::array& a = arrays_[i];
      if (a.shape(0) != rows_) a.resize(channel_shape(channels_[i], rows_), false);
      out[record_channels[channels_[i].channel].name] = a;
    }
  }

 private:
  std::vector<StoredChannel> channels_;
  std::vector<py::array> arrays_;
  std::vector<char*> data_;
  Eigen::Index rows_ = 0;
  std::unique_ptr<py::error_already_set> error_;
};

bool on_main_thread() {
  py::module_ threading = py::module_::import("threading");
  return threading.attr("current_thread")().is(threading.attr("main_thread")());
}

[[noreturn]] void raise_os_error(const std::string& message) {
  PyErr_SetString(PyExc_OSError, message.c_str());
  throw py::error_already_set();
}

std::string gb(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g GB", bytes / 1e9);
  return buf;
}

py::dict simulate(const SimulationConfig& cfg, const py::object& base_displacement, const py::object& base_velocity,
                  const py::object& record_dir, const py::object& progress) {
  Eigen::MatrixXd disp, vel;
  const bool has_disp = !base_displacement.is_none(), has_vel = !base_velocity.is_none();
  if (has_disp) disp = to_record(base_displacement, "base_displacement");
  if (has_vel) vel = to_record(base_velocity, "base_velocity");
  if (!progress.is_none() && !PyCallable_Check(progress.ptr()))
    throw py::type_error("progress: expected a callable progress(done, total), got " +
                         std::string(py::str(py::type::of(progress).attr("__name__"))));
  py::module_ os = py::module_::import("os");
  std::string dir;
  bool to_disk = !record_dir.is_none(), temporary = false;
  if (to_disk) dir = py::str(os.attr("fsdecode")(record_dir));  // str, bytes or a path-like

  ConfigStatus s;
  {
    py::gil_scoped_release release;
    s = cfg.validate();
  }
  skyreach_py::raise_if_error(s);
  // The records go to memory if they fit (check_memory()), else to disk: record_dir, or a fresh
  // directory under tempfile.gettempdir().
  const double samples = cfg.excitation.kind == ExcitationKind::Recorded && has_disp ? static_cast<double>(disp.rows())
                                                                                     : cfg.sample_count();
  const double bytes = cfg.record_bytes(samples);
  if (!to_disk && !cfg.check_memory(samples).ok()) {
    py::module_ tempfile = py::module_::import("tempfile");
    const std::string tmp = py::str(tempfile.attr("gettempdir")());
    const double free = free_disk_bytes(tmp);
    if (free >= 0.0 && bytes > free) {
      char rows[32];
      std::snprintf(rows, sizeof rows, "%.6g", samples);
      throw py::value_error(
          std::string("simulation.duration: the records of ") + rows + " samples need " + gb(bytes) +
          ", more than the " + gb(cfg.memory_limit_bytes()) + " memory limit (" +
          (cfg.memory_limit_gb > 0.0 ? "simulation.memory_limit_gb" : "half this machine's memory") +
          ") and more than the " + gb(free) + " free in " + tmp +
          " where they would be written instead; give record_dir (--record-dir) on a disk with room, record less "
          "(simulation.record_every, simulation.record, simulation.record_dtype = 'float32'), or shorten "
          "simulation.duration");
    }
    dir = py::str(tempfile.attr("mkdtemp")(py::arg("prefix") = "skyreach-run-"));
    to_disk = temporary = true;
  }
  if (to_disk) skyreach_py::raise_if_error(prepare_record_dir(dir, bytes));
  auto discard_temporary = [&] {
    if (temporary) py::module_::import("shutil").attr("rmtree")(dir, py::arg("ignore_errors") = true);
  };

  PythonMonitor monitor(on_main_thread(), progress);
  RunInfo info;
  ArraySink memory;
  NpySink disk(dir);
  RecordSink& sink = to_disk ? static_cast<RecordSink&>(disk) : static_cast<RecordSink&>(memory);
  {
    py::gil_scoped_release release;
    s = run(cfg, sink, info, has_disp ? &disp : nullptr, has_vel ? &vel : nullptr, &monitor);
  }
  if (!s) discard_temporary();
  skyreach_py::raise_if_error(s);
  monitor.raise_if_error();

  py::dict d;
  if (to_disk) {
    if (!disk.error().empty())
      raise_os_error("record_dir: " + disk.error() + "; the run stopped there, and " +
                     std::to_string(disk.rows_on_disk()) + " of " +
                     std::to_string(static_cast<long long>(cfg.record_rows(static_cast<double>(info.samples)))) +
                     " rows are in " + dir);
    py::module_ np = py::module_::import("numpy");
    const std::vector<std::string> paths = disk.paths();
    const std::vector<StoredChannel> channels = stored_channels(cfg.record_layout());
    for (std::size_t i = 0; i < paths.size(); ++i)
      d[record_channels[channels[i].channel].name] = np.attr("load")(
          paths[i], py::arg("mmap_mode") = disk.rows_on_disk() > 0 ? py::object(py::str("r")) : py::object(py::none()));
    d["record_dir"] = dir;
  } else {
    memory.finish(d);
    d["record_dir"] = py::none();
  }
  py::list names;
  for (const std::string& nm : info.param_names) names.append(nm);
  d["param_names"] = names;
  d["true_params"] = Eigen::VectorXd(info.true_params);
  info.interrupted = info.interrupted || monitor.interrupted();
#define SKYREACH_PY_FACT(name, type, init, description) d[#name] = info.name;
  SKYREACH_RUN_FACTS(SKYREACH_PY_FACT)
#undef SKYREACH_PY_FACT
  return d;
}

template <typename C>
void def_copy(py::class_<C>& cls) {
  cls.def("copy", [](const C& c) { return C(c); })
      .def("__copy__", [](const C& c) { return C(c); })
      .def("__deepcopy__", [](const C& c, py::dict) { return C(c); }, py::arg("memo"));
}

// The controller's parameter layout for a configuration: the order of true_params() and of a run's
// params columns (as simulate() builds it).
Regressor<double, Dynamic, Dynamic> parameter_layout(const SimulationConfig& c) {
  Regressor<double, Dynamic, Dynamic> layout;
  skyreach_py::raise_if_error(
      with_field_prefix(layout.configure(c.plant.dofs(), c.controller.structure), "controller."));
  return layout;
}

}  // namespace

void bind_sim(py::module_& m) {
  // ---- plant, eq. (1) ----
  py::class_<PlantConfig> plant(m, "PlantConfig",
                                "Simulated plant of eq. (1): M x'' + C (x' - x0') + K (x - x0) + F phi(x' - x0') = "
                                "B u, SI units. PlantConfig() is the paper's SDOF rig (m = 1, 12 Hz, zeta 0.03, "
                                "Coulomb 0.004 N, B = 1). Optional flexible modes the sensors see (mode_frequency_hz, "
                                "mode_damping, mode_mass, mode_dof), or the whole plant as a continuous state-space "
                                "model ss_A, ss_B, ss_C, ss_D with inputs [u; x0; x0'] and outputs [gap; absolute "
                                "velocity] (then M, C, K are unused, friction must be 0, and B is the actuator "
                                "placement the controller assumes).");
  plant.def(py::init([]() { return PlantConfig::sdof(1.0, 12.0, 0.03, 0.004); }))
      .def_static(
          "sdof",
          [](double mass, double f, double zeta, double friction) {
            PlantConfig p;
            skyreach_py::raise_if_error(PlantConfig::sdof_checked(mass, f, zeta, friction, p));
            return p;
          },
          py::arg("mass"), py::arg("natural_frequency_hz"), py::arg("damping_ratio"), py::arg("friction"),
          "One DOF: k = m (2 pi f)^2, c = 2 zeta sqrt(k m), Coulomb friction, B = 1. Raises ValueError('plant.<key>: "
          "...') for a non-finite or out-of-range argument, or one that makes k or c overflow.")
      .def_property(
          "friction_model", [](const PlantConfig& p) { return std::string(to_string(p.friction_model)); },
          [](PlantConfig& p, const std::string& s) { p.friction_model = parse_friction(s); },
          "'coulomb' (the paper's sgn), 'stribeck' (regularised, memoryless) or 'lugre' (dynamic bristles).")
      .def_readwrite("static_friction_ratio", &PlantConfig::static_friction_ratio, "F_s / F_c (stribeck, lugre).")
      .def_readwrite("stribeck_velocity", &PlantConfig::stribeck_velocity, "v_s, m/s (stribeck, lugre).")
      .def_readwrite("smoothing_velocity", &PlantConfig::smoothing_velocity, "tanh regularisation, m/s (stribeck).")
      .def_readwrite("bristle_stiffness", &PlantConfig::bristle_stiffness, "sigma0, N/m per N of F (lugre).")
      .def_readwrite("bristle_damping", &PlantConfig::bristle_damping, "sigma1, N s/m per N of F (lugre).")
      .def_readwrite("stiffness_drift", &PlantConfig::stiffness_drift,
                     "Relative change of K over the run: K(t) = K (1 + d t / T), in (-1, 100]; 0: constant.")
      .def_property_readonly("dofs", &PlantConfig::dofs)
      .def_property_readonly("actuators", &PlantConfig::actuators)
      .def(
          "validate", [](const PlantConfig& p) { skyreach_py::raise_if_error(p.validate()); },
          "Raises ValueError('plant.<field>: ...') if a field is invalid.");
  skyreach_py::def_matrix(plant, "M", &PlantConfig::M, true);
  skyreach_py::def_matrix(plant, "C", &PlantConfig::C, true);
  skyreach_py::def_matrix(plant, "K", &PlantConfig::K, true);
  skyreach_py::def_matrix(plant, "B", &PlantConfig::B, false);
  skyreach_py::def_vector(plant, "friction", &PlantConfig::friction);
  // Flexible modes the sensors see (plant.hpp): one entry per mode in each.
  skyreach_py::def_vector(plant, "mode_frequency_hz", &PlantConfig::mode_frequency_hz);
  skyreach_py::def_vector(plant, "mode_damping", &PlantConfig::mode_damping);
  skyreach_py::def_vector(plant, "mode_mass", &PlantConfig::mode_mass);
  plant.def_property(
      "mode_dof", [](const PlantConfig& p) { return p.mode_dof; },
      [](PlantConfig& p, const py::object& v) {
        // Each entry an int in the C++ int's range (the DOF range is validate()'s: plant.mode_dof).
        if (py::isinstance<py::str>(v) || py::isinstance<py::bytes>(v) || !py::isinstance<py::iterable>(v))
          throw py::type_error("mode_dof: expected a list of DOF indices (int), got " +
                               std::string(py::str(py::type::of(v).attr("__name__"))));
        std::vector<int> out;
        for (const py::handle item : v) {
          if (PyBool_Check(item.ptr()) || PyFloat_Check(item.ptr()) || !PyIndex_Check(item.ptr()))
            throw py::type_error("mode_dof: expected DOF indices (int), got " +
                                 std::string(py::str(py::type::of(item).attr("__name__"))));
          const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(item.ptr()));
          const py::int_ lo(std::numeric_limits<int>::min()), hi(std::numeric_limits<int>::max());
          if (i < lo || i > hi)
            throw py::value_error("mode_dof: entry " + std::to_string(out.size()) + " is " + std::string(py::str(i)) +
                                  ", not a DOF index");
          out.push_back(i.cast<int>());
        }
        p.mode_dof = std::move(out);
      },
      "The DOF (0..n-1) each flexible mode is seen on.");
  plant.def_property_readonly("flexible_modes", &PlantConfig::flexible_modes)
      .def_property_readonly("state_space", &PlantConfig::state_space,
                             "True when the plant is the state-space model ss_A..ss_D (M, C, K unused).");
  // A state-space plant: q' = ss_A q + ss_B [u; x0; x0'], [gap; velocity] = ss_C q + ss_D [u; x0; x0'].
  skyreach_py::def_matrix(plant, "ss_A", &PlantConfig::ss_A, false);
  skyreach_py::def_matrix(plant, "ss_B", &PlantConfig::ss_B, false);
  skyreach_py::def_matrix(plant, "ss_C", &PlantConfig::ss_C, false);
  skyreach_py::def_matrix(plant, "ss_D", &PlantConfig::ss_D, false);
  def_copy(plant);

  // ---- sensors, converters, delay ----
  py::class_<SensorConfig> sensors(m, "SensorConfig",
                                   "Geophone (eq. 15) and gap sensor with gains, white noise, anti-aliasing filters "
                                   "and 16-bit ADCs; a 14-bit DAC; computation delay in control samples.");
  sensors.def(py::init<>())
      .def_readwrite("geophone_frequency_hz", &SensorConfig::geophone_frequency_hz, "The real geophone (eq. 15).")
      .def_readwrite("geophone_damping", &SensorConfig::geophone_damping)
      .def_readwrite("geophone_gain", &SensorConfig::geophone_gain, "V per (m/s), before the ADC.")
      .def_readwrite("gap_gain", &SensorConfig::gap_gain, "V per m.")
      .def_readwrite("geophone_noise_density", &SensorConfig::geophone_noise_density,
                     "(m/s)/sqrt(Hz), one-sided, white, added before the anti-aliasing filter.")
      .def_readwrite("gap_noise_density", &SensorConfig::gap_noise_density, "m/sqrt(Hz).")
      .def_readwrite("anti_aliasing", &SensorConfig::anti_aliasing)
      .def_readwrite("anti_aliasing_hz", &SensorConfig::anti_aliasing_hz)
      .def_readwrite("anti_aliasing_damping", &SensorConfig::anti_aliasing_damping)
      .def_readwrite("quantise", &SensorConfig::quantise, "False: ideal converters (still clamped at their range).")
      .def_readwrite("adc_range", &SensorConfig::adc_range, "+/- V.")
      .def_readwrite("dac_range", &SensorConfig::dac_range, "+/- V.")
      .def_property(
          "base_sensor", [](const SensorConfig& c) { return std::string(to_string(c.base_sensor)); },
          [](SensorConfig& c, const std::string& s) { c.base_sensor = parse_base_sensor(s); },
          "Base velocity sensor read by the model-reference law: 'ideal' (the true base velocity) or "
          "'band_limited' (low-pass at base_sensor_bandwidth_hz, noise, gain, ADC).")
      .def_readwrite("base_sensor_bandwidth_hz", &SensorConfig::base_sensor_bandwidth_hz)
      .def_readwrite("base_sensor_damping", &SensorConfig::base_sensor_damping)
      .def_readwrite("base_sensor_gain", &SensorConfig::base_sensor_gain, "V per (m/s), before the ADC.")
      .def_readwrite("base_sensor_noise_density", &SensorConfig::base_sensor_noise_density,
                     "(m/s)/sqrt(Hz), one-sided, white, before the low-pass.")
      .def("validate", [](const SensorConfig& s) { skyreach_py::raise_if_error(s.validate()); });
  skyreach_py::def_integer(sensors, "adc_bits", &SensorConfig::adc_bits);
  skyreach_py::def_integer(sensors, "dac_bits", &SensorConfig::dac_bits);
  skyreach_py::def_integer(sensors, "delay_samples", &SensorConfig::delay_samples,
                           "u computed from the samples at t_k is applied from t_{k + delay}.");
  def_copy(sensors);

  // ---- excitation ----
  py::class_<ExcitationConfig> exc(m, "ExcitationConfig",
                                   "Base motion per DOF at the control rate: 'sine', 'random' (band-limited, not "
                                   "white), 'recorded' (arrays passed to simulate()) or 'none', plus a small "
                                   "broadband ambient added to every kind.");
  exc.def(py::init<>())
      .def_property(
          "kind", [](const ExcitationConfig& e) { return std::string(to_string(e.kind)); },
          [](ExcitationConfig& e, const std::string& s) { e.kind = parse_kind(s); })
      .def_readwrite("frequency_hz", &ExcitationConfig::frequency_hz)
      .def_readwrite("amplitude", &ExcitationConfig::amplitude, "m.")
      .def_readwrite("phase", &ExcitationConfig::phase, "rad.")
      .def_readwrite("random_rms", &ExcitationConfig::random_rms, "m.")
      .def_readwrite("band_low_hz", &ExcitationConfig::band_low_hz)
      .def_readwrite("band_high_hz", &ExcitationConfig::band_high_hz)
      .def_readwrite("ambient_rms", &ExcitationConfig::ambient_rms, "m, independent per DOF.")
      .def_readwrite("ambient_low_hz", &ExcitationConfig::ambient_low_hz)
      .def_readwrite("ambient_high_hz", &ExcitationConfig::ambient_high_hz);
  skyreach_py::def_vector(exc, "direction", &ExcitationConfig::direction);
  def_copy(exc);

  // ---- fault injection (faults.hpp) ----
  py::class_<FaultConfig> fault(m, "FaultConfig",
                                "One injected fault (faults.hpp): kind ('dropout', 'stuck', 'spike', 'bias', 'gain', "
                                "'saturation') on a channel ('gap' or 'geophone' of DOF index, or 'actuator' index), "
                                "active on the control samples with start <= t_k < start + duration (s; a spike: one "
                                "sample); value: bias/spike offset in the channel's unit (m, m/s, V), gain factor, "
                                "saturation rail (+1 or -1), none (0) for dropout and stuck. Sensor faults act at the "
                                "ADC's input (the ADC then clamps), actuator faults at the DAC.");
  fault
      .def(py::init([](const std::string& kind, const std::string& channel, int index, double start, double duration,
                       double value) {
             FaultConfig f;
             f.kind = parse_fault_kind_name(kind);
             f.channel = parse_fault_channel_name(channel);
             f.index = index;
             f.start = start;
             f.duration = duration;
             f.value = value;
             return f;
           }),
           py::arg("kind") = "dropout", py::arg("channel") = "gap", py::arg("index") = 0, py::arg("start") = 0.0,
           py::arg("duration") = 0.0, py::arg("value") = 0.0)
      .def_property(
          "kind", [](const FaultConfig& f) { return std::string(to_string(f.kind)); },
          [](FaultConfig& f, const std::string& s) { f.kind = parse_fault_kind_name(s); })
      .def_property(
          "channel", [](const FaultConfig& f) { return std::string(to_string(f.channel)); },
          [](FaultConfig& f, const std::string& s) { f.channel = parse_fault_channel_name(s); })
      .def_readwrite("start", &FaultConfig::start, "s.")
      .def_readwrite("duration", &FaultConfig::duration, "s.")
      .def_readwrite("value", &FaultConfig::value, "bias/spike: m, m/s or V; gain: factor; saturation: +1 or -1.")
      .def("__repr__", [](const FaultConfig& f) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "FaultConfig(kind='%s', channel='%s', index=%d, start=%g, duration=%g, value=%g)",
                      to_string(f.kind), to_string(f.channel), f.index, f.start, f.duration, f.value);
        return std::string(buf);
      });
  skyreach_py::def_integer(fault, "index", &FaultConfig::index, "The DOF (gap, geophone) or the actuator.");
  def_copy(fault);

  m.def(
      "rig_field_names",
      []() {
        std::vector<std::string> out;
        SimulationConfig c;
        while (visit_rig_field(c, static_cast<unsigned>(out.size()),
                               [&](const char* key, auto&) { out.emplace_back(key); })) {
        }
        return out;
      },
      "The scenario keys the rig takes, in order (rig_fields.hpp: the rig FMU's parameters): the plant, sensors "
      "and excitation fields, then controller.sample_rate_hz and the target, and the integrator, substeps, seed "
      "and duration.");

  // ---- scenario ----
  py::class_<SimulationConfig> sim(m, "SimulationConfig",
                                   "A closed-loop scenario: plant, sensors, excitation, controller (a "
                                   "ControllerConfig; its sample_rate_hz is the control rate), the integrator "
                                   "(and RK4 substeps per control sample), duration, engage time, seed, and what is "
                                   "recorded (record_every, record, record_dtype). SimulationConfig() is "
                                   "paper_10hz().");
  sim.def(py::init([]() { return SimulationConfig::paper_10hz(); }))
      .def_static("paper_10hz", &SimulationConfig::paper_10hz, "The paper's 10 Hz experiment (section III, Figs. 4-8).")
      .def_readwrite("plant", &SimulationConfig::plant)
      .def_readwrite("sensors", &SimulationConfig::sensors)
      .def_readwrite("excitation", &SimulationConfig::excitation)
      .def_readwrite("controller", &SimulationConfig::controller)
      .def_property(
          "law", [](const SimulationConfig& c) { return std::string(to_string(c.law)); },
          [](SimulationConfig& c, const std::string& s) { c.law = parse_law(s); },
          "'model_reaching' (the paper's controller) or 'model_reference' (the baseline of refs [14]-[16], "
          "which reads the base sensor).")
      .def_property(
          "precision", [](const SimulationConfig& c) { return std::string(to_string(c.precision)); },
          [](SimulationConfig& c, const std::string& s) { c.precision = parse_prec(s); },
          "The controller's arithmetic: 'double' or 'float'.")
      .def_property(
          "integrator", [](const SimulationConfig& c) { return std::string(to_string(c.integrator)); },
          [](SimulationConfig& c, const std::string& s) { c.integrator = parse_integrator_name(s); },
          "'exact' (the default: matrix exponentials once per control sample, exact noise covariance, "
          "Karnopp stick/slip for Coulomb friction) or 'rk4' (the reference: substeps RK4 steps per sample).")
      .def_property(
          "record", [](const SimulationConfig& c) { return c.record; },
          [](SimulationConfig& c, const py::object& v) { c.record = parse_record(v); },
          "The channels to record (record_channels()); empty: all of them.")
      .def_property(
          "record_dtype", [](const SimulationConfig& c) { return std::string(to_string(c.record_dtype)); },
          [](SimulationConfig& c, const std::string& s) { c.record_dtype = parse_dtype(s); },
          "'float64' or 'float32': how the real channels are stored (t is always float64).")
      .def_readwrite("duration", &SimulationConfig::duration, "s (a recorded excitation sets its own length).")
      .def_readwrite("engage_at", &SimulationConfig::engage_at, "s; < 0 or > duration: never engaged.")
      .def_readwrite("memory_limit_gb", &SimulationConfig::memory_limit_gb,
                     "GB the records of one run may take; 0: half this machine's physical memory.")
      .def("record_bytes", &SimulationConfig::record_bytes, py::arg("samples"),
           "Bytes of the records of a run of this many control samples, as stored (record, record_every, "
           "record_dtype).")
      .def(
          "validate", [](const SimulationConfig& c) { skyreach_py::raise_if_error(c.validate()); },
          "Raises ValueError('<field>: <what is wrong>') for a configuration simulate() would refuse, "
          "without running it (studies check every point before the first run).")
      .def(
          "true_params",
          [](const SimulationConfig& c) {
            // The plant's K, C, M, F in the controller's parameter layout, as a run's true_params
            // (NaN for an identified state-space plant, which has no K, C, M, F).
            const Regressor<double, Dynamic, Dynamic> layout = parameter_layout(c);
            Eigen::VectorXd v(layout.parameters());
            if (c.plant.state_space())
              v.setConstant(std::numeric_limits<double>::quiet_NaN());
            else
              layout.pack(c.plant.K, c.plant.C, c.plant.M, c.plant.friction, v);
            return v;
          },
          "The plant's true parameter vector a (K, C, M, F in the controller's layout, as a run's "
          "true_params); a fixed-gain baseline's initial_estimates are made from it.")
      .def(
          "param_names",
          [](const SimulationConfig& c) {
            const Regressor<double, Dynamic, Dynamic> layout = parameter_layout(c);
            std::vector<std::string> names;
            char name[32];
            for (Eigen::Index j = 0; j < layout.parameters(); ++j) {
              layout.parameter_name(j, name, sizeof name);
              names.emplace_back(name);
            }
            return names;
          },
          "The names of the parameters a, in the order of true_params() and of a run's params columns.")
      .def("record_rows", &SimulationConfig::record_rows, py::arg("samples"),
           "Recorded rows of a run of this many control samples: ceil(samples / record_every).")
      .def_property(
          "faults", [](const SimulationConfig& c) { return c.faults; },
          [](SimulationConfig& c, std::vector<FaultConfig> v) { c.faults = std::move(v); },
          "The injected faults (a list of FaultConfig; assign a new list to change it). Errors name "
          "'faults[i].<field>'.")
      .def(
          "fault_spans",
          [](const SimulationConfig& c) {
            py::list out;
            for (const FaultSpan& s : c.fault_spans())
              out.append(py::make_tuple(static_cast<long long>(s.first), static_cast<long long>(s.end)));
            return out;
          },
          "The control samples (first, end) each fault is active on, first <= k < end, in table order.")
      .def_property_readonly("control_rate_hz", &SimulationConfig::control_rate_hz)
      .def_property_readonly("integration_rate_hz", &SimulationConfig::integration_rate_hz)
      .def_property_readonly("samples", &SimulationConfig::samples, "Control samples of a generated record.")
      .def(
          "validate", [](const SimulationConfig& c) { skyreach_py::raise_if_error(c.validate()); },
          "Raises ValueError('<field>: <message>') naming the first invalid field, e.g. 'plant.M', "
          "'sensors.adc_bits', 'controller.kd', 'substeps'.");
  skyreach_py::def_vector(sim, "tracking_bandwidth_hz", &SimulationConfig::tracking_bandwidth_hz);
  skyreach_py::def_integer(sim, "substeps", &SimulationConfig::substeps, "RK4 steps per control sample.");
  skyreach_py::def_integer(sim, "seed", &SimulationConfig::seed, "Seed of the noise generators (std::mt19937_64).");
  skyreach_py::def_integer(sim, "record_every", &SimulationConfig::record_every,
                           "Record every record_every-th control sample (rows k = 0, m, 2m, ...; 1: all).", 1LL);
  def_copy(sim);

  // ---- what a run records ----
  py::class_<ChannelInfo>(m, "RecordChannel",
                          "One channel of a run's records (record_channels()): its name, width (columns: "
                          "'one', 'dofs', 'actuators' or 'parameters'), kind ('real', 'time', 'bool', 'code'), "
                          "unit and meaning.")
      .def_property_readonly("name", [](const ChannelInfo& c) { return std::string(c.name); })
      .def_property_readonly("width", [](const ChannelInfo& c) { return std::string(to_string(c.width)); })
      .def_property_readonly("kind", [](const ChannelInfo& c) { return std::string(to_string(c.kind)); })
      .def_property_readonly("unit", [](const ChannelInfo& c) { return std::string(c.unit); })
      .def_property_readonly("description", [](const ChannelInfo& c) { return std::string(c.description); })
      .def_property_readonly(
          "model_reference_only", [](const ChannelInfo& c) { return c.model_reference_only; },
          "Recorded only with law = 'model_reference'.")
      .def("__repr__", [](const ChannelInfo& c) {
        return std::string("RecordChannel('") + c.name + "', width='" + to_string(c.width) + "', kind='" +
               to_string(c.kind) + "')";
      });
  m.def(
      "record_channels", [] { return std::vector<ChannelInfo>(record_channels, record_channels + channel_count); },
      "The channels a run records, in record order (cpp/include/skyreach/sim/record.hpp): the one list the "
      "Python layer, the stubs and the README derive theirs from.");
  m.def(
      "run_facts",
      [] {
        py::list out;
#define SKYREACH_PY_FACT_INFO(name, type, init, description) \
  out.append(py::make_tuple(#name, std::is_same_v<type, bool> ? "bool" : "int", description));
        SKYREACH_RUN_FACTS(SKYREACH_PY_FACT_INFO)
#undef SKYREACH_PY_FACT_INFO
        return out;
      },
      "The scalar facts simulate() returns besides the channels, as (name, kind, description) tuples, kind "
      "'int' or 'bool' (cpp/include/skyreach/sim/simulation.hpp's SKYREACH_RUN_FACTS, the one list).");
  m.def(
      "stop_all_runs", [] { stop_generation.fetch_add(1); },
      "Stops every simulate() in progress in this process, in any thread, as Ctrl-C stops the main thread's: "
      "each returns its rows so far with interrupted = True. Runs started afterwards are not affected.");

  m.def("simulate", &simulate, py::arg("config"), py::arg("base_displacement") = py::none(),
        py::arg("base_velocity") = py::none(), py::arg("record_dir") = py::none(), py::arg("progress") = py::none(),
        "Runs the closed loop over the whole record in C++ with the GIL released. Returns a dict: one numpy "
        "array per recorded channel (config.record, default all; record_channels() lists them), one row per "
        "recorded control sample k = 0, m, 2m, ... (m = config.record_every): t (float64), the real channels "
        "in config.record_dtype ((rows, n), (rows, r) or (rows, p)), engaged (bool), status (uint8 "
        "StepStatus); and param_names (list of str), true_params, and the facts of run_facts(); record_dir. The "
        "records are kept in memory if they fit (memory_limit_gb), else "
        "(or given record_dir) written as they come to one .npy file per channel in record_dir (created; "
        "must be new or empty; default a fresh directory under tempfile.gettempdir()) and returned "
        "memory-mapped. For excitation.kind = 'recorded' pass base_displacement (samples, n) or (samples,) "
        "at the control rate, and optionally base_velocity (else the cubic-spline derivative is used). "
        "progress(done, total) is called now and then (at most ~5 times a second) with the control samples "
        "done. Ctrl-C (or stop_all_runs()) stops the run: the rows so far are returned with interrupted = "
        "True. Raises ValueError('<field>: <message>') for an invalid configuration, OSError if the records "
        "cannot be written.");
}
