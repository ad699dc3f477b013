// Python bindings of the simulator (skyreach::sim): plant, sensors, excitation, scenario
// configuration and the closed-loop runner simulate(), which runs the whole record in C++ with the
// GIL released and returns numpy arrays (moved, not copied, out of the C++ result).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <utility>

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

template <typename T>
py::object take(T&& value) {
  return py::cast(std::forward<T>(value), py::return_value_policy::move);
}

// Ctrl-C stops a run: the sample loops ask this every RunMonitor::interval samples.
class InterruptMonitor final : public RunMonitor {
 protected:
  bool poll(Eigen::Index, Eigen::Index) override { return !skyreach_py::python_interrupt_pending(); }
};

py::dict simulate(const SimulationConfig& cfg, const py::object& base_displacement, const py::object& base_velocity) {
  Eigen::MatrixXd disp, vel;
  const bool has_disp = !base_displacement.is_none(), has_vel = !base_velocity.is_none();
  if (has_disp) disp = to_record(base_displacement, "base_displacement");
  if (has_vel) vel = to_record(base_velocity, "base_velocity");
  SimulationResult r;
  ConfigStatus s;
  InterruptMonitor monitor;
  {
    py::gil_scoped_release release;
    s = run(cfg, r, has_disp ? &disp : nullptr, has_vel ? &vel : nullptr, &monitor);
  }
  skyreach_py::raise_if_error(s);
  if (r.interrupted) throw py::error_already_set();  // the KeyboardInterrupt the monitor saw
  py::dict d;
  d["t"] = take(std::move(r.t));
  d["base_displacement"] = take(std::move(r.base_displacement));
  d["base_velocity"] = take(std::move(r.base_velocity));
  d["platform_displacement"] = take(std::move(r.platform_displacement));
  d["platform_velocity"] = take(std::move(r.platform_velocity));
  d["measured_velocity"] = take(std::move(r.measured_velocity));
  d["corrected_velocity"] = take(std::move(r.corrected_velocity));
  d["relative_displacement"] = take(std::move(r.relative_displacement));
  d["measured_relative_displacement"] = take(std::move(r.measured_relative_displacement));
  d["sigma"] = take(std::move(r.sigma));
  d["control"] = take(std::move(r.control));
  d["applied_control"] = take(std::move(r.applied_control));
  d["params"] = take(std::move(r.params));
  py::list names;
  for (const std::string& nm : r.param_names) names.append(nm);
  d["param_names"] = names;
  d["true_params"] = take(std::move(r.true_params));
  d["target_displacement"] = take(std::move(r.target_displacement));
  d["target_velocity"] = take(std::move(r.target_velocity));
  d["measured_base_velocity"] = take(std::move(r.measured_base_velocity));
  d["regressor_displacement"] = take(std::move(r.regressor_displacement));
  d["regressor_relative_velocity"] = take(std::move(r.regressor_relative_velocity));
  d["regressor_mass_signal"] = take(std::move(r.regressor_mass_signal));
  d["regressor_friction_signal"] = take(std::move(r.regressor_friction_signal));
  if (r.reference_velocity.rows() > 0) {  // the model-reference law only
    d["reference_displacement"] = take(std::move(r.reference_displacement));
    d["reference_velocity"] = take(std::move(r.reference_velocity));
  }
  d["engaged"] = take(std::move(r.engaged));
  d["status"] = take(std::move(r.status));
  d["engage_index"] = r.engage_index;
  return d;
}

template <typename C>
void def_copy(py::class_<C>& cls) {
  cls.def("copy", [](const C& c) { return C(c); })
      .def("__copy__", [](const C& c) { return C(c); })
      .def("__deepcopy__", [](const C& c, py::dict) { return C(c); }, py::arg("memo"));
}

}  // namespace

void bind_sim(py::module_& m) {
  // ---- plant, eq. (1) ----
  py::class_<PlantConfig> plant(m, "PlantConfig",
                                "Simulated plant of eq. (1): M x'' + C (x' - x0') + K (x - x0) + F phi(x' - x0') = "
                                "B u, SI units. PlantConfig() is the paper's SDOF rig (m = 1, 12 Hz, zeta 0.03, "
                                "Coulomb 0.004 N, B = 1).");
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
      .def_property_readonly("dofs", &PlantConfig::dofs)
      .def_property_readonly("actuators", &PlantConfig::actuators)
      .def("validate", [](const PlantConfig& p) { skyreach_py::raise_if_error(p.validate()); },
           "Raises ValueError('plant.<field>: ...') if a field is invalid.");
  skyreach_py::def_matrix(plant, "M", &PlantConfig::M, true);
  skyreach_py::def_matrix(plant, "C", &PlantConfig::C, true);
  skyreach_py::def_matrix(plant, "K", &PlantConfig::K, true);
  skyreach_py::def_matrix(plant, "B", &PlantConfig::B, false);
  skyreach_py::def_vector(plant, "friction", &PlantConfig::friction);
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

  // ---- scenario ----
  py::class_<SimulationConfig> sim(m, "SimulationConfig",
                                   "A closed-loop scenario: plant, sensors, excitation, controller (a "
                                   "ControllerConfig; its sample_rate_hz is the control rate), RK4 substeps per "
                                   "control sample, duration, engage time and seed. SimulationConfig() is "
                                   "paper_10hz().");
  sim.def(py::init([]() { return SimulationConfig::paper_10hz(); }))
      .def_static("paper_10hz", &SimulationConfig::paper_10hz,
                  "The paper's 10 Hz experiment (section III, Figs. 4-8).")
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
      .def_readwrite("duration", &SimulationConfig::duration, "s (a recorded excitation sets its own length).")
      .def_readwrite("engage_at", &SimulationConfig::engage_at, "s; < 0 or > duration: never engaged.")
      .def_readwrite("memory_limit_gb", &SimulationConfig::memory_limit_gb,
                     "GB the records of one run may take; 0: half this machine's physical memory.")
      .def("record_bytes", &SimulationConfig::record_bytes, py::arg("samples"),
           "Bytes of the records of a run of this many control samples.")
      .def_property_readonly("control_rate_hz", &SimulationConfig::control_rate_hz)
      .def_property_readonly("integration_rate_hz", &SimulationConfig::integration_rate_hz)
      .def_property_readonly("samples", &SimulationConfig::samples, "Control samples of a generated record.")
      .def("validate", [](const SimulationConfig& c) { skyreach_py::raise_if_error(c.validate()); },
           "Raises ValueError('<field>: <message>') naming the first invalid field, e.g. 'plant.M', "
           "'sensors.adc_bits', 'controller.kd', 'substeps'.");
  skyreach_py::def_vector(sim, "tracking_bandwidth_hz", &SimulationConfig::tracking_bandwidth_hz);
  skyreach_py::def_integer(sim, "substeps", &SimulationConfig::substeps, "RK4 steps per control sample.");
  skyreach_py::def_integer(sim, "seed", &SimulationConfig::seed, "Seed of the noise generators (std::mt19937_64).");
  def_copy(sim);

  m.def("simulate", &simulate, py::arg("config"), py::arg("base_displacement") = py::none(),
        py::arg("base_velocity") = py::none(),
        "Runs the closed loop over the whole record in C++ and returns a dict of numpy arrays, one row per "
        "control sample: t, base_displacement, base_velocity, platform_displacement, platform_velocity, "
        "measured_velocity, corrected_velocity, relative_displacement, measured_relative_displacement, sigma, "
        "control, applied_control, params, param_names (list), true_params, target_displacement, "
        "target_velocity, measured_base_velocity, regressor_displacement, regressor_relative_velocity, "
        "regressor_mass_signal, regressor_friction_signal, reference_displacement and reference_velocity "
        "(model-reference law only), engaged (bool), status (uint8 StepStatus values), engage_index (int, -1 if never). "
        "For excitation.kind = 'recorded' pass base_displacement (samples, n) or (samples,) at the control "
        "rate, and optionally base_velocity (else the cubic-spline derivative is used). Raises ValueError("
        "'<field>: <message>') for an invalid configuration.");
}
