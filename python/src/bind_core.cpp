// Python bindings of the controller core: targets, filters, regressor layout, controller.
// Numbers are computed here, in C++; Python only builds configurations and reads results.
#include <pybind11/complex.h>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include <skyreach/design/stability.hpp>
#include <skyreach/skyreach.hpp>

#include "bind_common.hpp"

namespace py = pybind11;
using namespace skyreach;
using skyreach_py::parse_structure;

namespace {

// A single-channel filter of order 1 or 2 in double or float, for design checks from Python.
template <typename Scalar>
class PyFilterT {
 public:
  PyFilterT(const SectionDesign& d, double fs) : design_(d), fs_(fs) {
    const char* field = "design";
    ConfigStatus s = d.order == 1 ? (f1_.resize(1), f1_.configure_channel(0, d, fs, field))
                                  : (f2_.resize(1), f2_.configure_channel(0, d, fs, field));
    skyreach_py::raise_if_error(s);
  }
  double step(double u) {
    return static_cast<double>(design_.order == 1 ? f1_.step_channel(0, static_cast<Scalar>(u))
                                                  : f2_.step_channel(0, static_cast<Scalar>(u)));
  }
  py::array_t<double> filter(py::array_t<double, py::array::c_style | py::array::forcecast> u) {
    auto in = u.unchecked<1>();
    py::array_t<double> out(in.shape(0));
    auto o = out.mutable_unchecked<1>();
    for (py::ssize_t k = 0; k < in.shape(0); ++k) o(k) = step(in(k));
    return out;
  }
  py::array_t<std::complex<double>> response(py::array_t<double, py::array::c_style | py::array::forcecast> f) {
    auto in = f.unchecked<1>();
    py::array_t<std::complex<double>> out(in.shape(0));
    auto o = out.mutable_unchecked<1>();
    for (py::ssize_t k = 0; k < in.shape(0); ++k)
      o(k) = design_.order == 1 ? f1_.frequency_response(0, in(k), fs_) : f2_.frequency_response(0, in(k), fs_);
    return out;
  }
  std::vector<std::complex<double>> poles() const {
    std::vector<std::complex<double>> out;
    if (design_.order == 1) {
      out.push_back(f1_.equivalent_poles(0, fs_)(0));
    } else {
      const auto p = f2_.equivalent_poles(0, fs_);
      out.push_back(p(0));
      out.push_back(p(1));
    }
    return out;
  }
  py::dict coefficients() const {
    py::dict d;
    if (design_.order == 1) {
      const auto c = f1_.coefficients(0);
      d["G"] = Eigen::MatrixXd(c.G);
      d["H"] = Eigen::VectorXd(c.H);
      d["C"] = Eigen::MatrixXd(c.C);
      d["D"] = c.D;
    } else {
      const auto c = f2_.coefficients(0);
      d["G"] = Eigen::MatrixXd(c.G);
      d["H"] = Eigen::VectorXd(c.H);
      d["C"] = Eigen::MatrixXd(c.C);
      d["D"] = c.D;
    }
    return d;
  }
  void reset(double u) {
    Eigen::Matrix<Scalar, 1, 1> v;
    v(0) = static_cast<Scalar>(u);
    if (design_.order == 1)
      f1_.reset(v);
    else
      f2_.reset(v);
  }
  const SectionDesign& design() const { return design_; }
  double sample_rate_hz() const { return fs_; }

 private:
  SectionDesign design_;
  double fs_;
  FilterBank<Scalar, 1, Dynamic> f1_;
  FilterBank<Scalar, 2, Dynamic> f2_;
};

template <typename Scalar>
void bind_filter(py::module_& m, const char* name, const char* doc) {
  using F = PyFilterT<Scalar>;
  py::class_<F>(m, name, doc)
      .def(py::init<const SectionDesign&, double>(), py::arg("design"), py::arg("sample_rate_hz"))
      .def("step", &F::step, py::arg("u"), "Filters one sample.")
      .def("filter", &F::filter, py::arg("u"), "Filters a 1-D array sample by sample (state carries over).")
      .def("frequency_response", &F::response, py::arg("f_hz"),
           "Complex response of the discrete realisation at the given frequencies (Hz), from the stored "
           "coefficients.")
      .def("equivalent_poles", &F::poles,
           "Continuous-time equivalents ln(z)/T of the discrete poles (rad/s), computed without rounding z.")
      .def("coefficients", &F::coefficients, "Delta-form coefficients G, H, C, D as stored (widened to double).")
      .def("reset", &F::reset, py::arg("u") = 0.0, "Puts the filter at the steady state of a constant input u.")
      .def_property_readonly("design", &F::design)
      .def_property_readonly("sample_rate_hz", &F::sample_rate_hz);
}

FaultOutput parse_fault_output(const std::string& s) {
  if (s == "zero") return FaultOutput::Zero;
  if (s == "hold_last") return FaultOutput::HoldLast;
  throw py::value_error("fault_output: must be 'zero' or 'hold_last', got '" + s + "'");
}

Projection parse_projection(const std::string& s) {
  if (s == "none") return Projection::None;
  if (s == "box") return Projection::Box;
  if (s == "ellipsoid") return Projection::Ellipsoid;
  throw py::value_error("projection: must be 'none', 'box' or 'ellipsoid', got '" + s + "'");
}

Leakage parse_leakage(const std::string& s) {
  if (s == "none") return Leakage::None;
  if (s == "sigma") return Leakage::Sigma;
  if (s == "e") return Leakage::E;
  throw py::value_error("leakage: must be 'none', 'sigma' or 'e', got '" + s + "'");
}

}  // namespace

void bind_core(py::module_& m) {
  // ---- status enums ----
  py::enum_<StepStatus>(m, "StepStatus", "What one Controller.step() did.")
      .value("OK", StepStatus::Ok)
      .value("SATURATED", StepStatus::Saturated)
      .value("DISENGAGED", StepStatus::Disengaged)
      .value("INPUT_FAULT", StepStatus::InputFault)
      .value("NUMERIC_FAULT", StepStatus::NumericFault)
      .value("NOT_CONFIGURED", StepStatus::NotConfigured)
      .value("CLIPPED_INPUT", StepStatus::ClippedInput)
      .value("FROZEN_INPUT", StepStatus::FrozenInput)
      .value("SPIKE_INPUT", StepStatus::SpikeInput)
      .value("GEOPHONE_DISCONNECTED", StepStatus::GeophoneDisconnected)
      .value("RECOVERING", StepStatus::Recovering);
  m.def("is_fault", &is_fault, py::arg("status"));
  m.def("is_sensor_fault", &is_sensor_fault, py::arg("status"));

  // ---- skyhook target, eq. (2), and geophone stability, eq. (17) ----
  py::class_<SkyhookTarget>(m, "SkyhookTarget", "Skyhook target x'' + cbar x' + kbar (x - x0) = 0 of eq. (2), one DOF.")
      .def(py::init([](double omega, double zeta) { return SkyhookTarget{omega, zeta}; }), py::arg("omega"),
           py::arg("zeta"))
      .def_static("from_hz", &SkyhookTarget::from_hz, py::arg("f_hz"), py::arg("zeta"))
      .def_readwrite("omega", &SkyhookTarget::omega)
      .def_readwrite("zeta", &SkyhookTarget::zeta)
      .def_property_readonly("kbar", &SkyhookTarget::kbar)
      .def_property_readonly("cbar", &SkyhookTarget::cbar)
      .def(
          "transmissibility",
          [](const SkyhookTarget& t, py::array_t<double, py::array::c_style | py::array::forcecast> f) {
            return skyreach_py::map_frequencies(f, [&](double x) { return t.transmissibility(x); });
          },
          py::arg("f_hz"), "x/x0 = kbar / (s^2 + cbar s + kbar) at f_hz.")
      .def("displacement_filter", &SkyhookTarget::displacement_filter)
      .def("__repr__", [](const SkyhookTarget& t) {
        return "SkyhookTarget(omega=" + std::to_string(t.omega) + ", zeta=" + std::to_string(t.zeta) + ")";
      });

  m.def(
      "classical_transmissibility",
      [](double omega, double zeta, py::array_t<double, py::array::c_style | py::array::forcecast> f) {
        return skyreach_py::map_frequencies(f, [&](double x) { return classical_transmissibility(omega, zeta, x); });
      },
      py::arg("omega"), py::arg("zeta"), py::arg("f_hz"),
      "Passive isolator of Fig. 1(b): (c s + k) / (s^2 + c s + k), c = 2 zeta omega, k = omega^2.");

  py::class_<GeophoneStability>(m, "GeophoneStability", "Eq. (17): omega_s/omega_g > zeta_s/zeta_g + zeta_g/zeta_s.")
      .def_readonly("ratio", &GeophoneStability::ratio)
      .def_readonly("bound", &GeophoneStability::bound)
      .def_property_readonly("stable", &GeophoneStability::stable)
      .def_property_readonly("margin", &GeophoneStability::margin)
      .def("__repr__", [](const GeophoneStability& g) {
        return "GeophoneStability(ratio=" + std::to_string(g.ratio) + ", bound=" + std::to_string(g.bound) +
               ", stable=" + (g.stable() ? "True" : "False") + ")";
      });
  m.def("geophone_stability", &geophone_stability, py::arg("target"), py::arg("omega_g"), py::arg("zeta_g"));
  m.def(
      "manifold_characteristic_polynomial",
      [](const SkyhookTarget& t, double wg, double zg) {
        return Eigen::VectorXd(manifold_characteristic_polynomial(t, wg, zg));
      },
      py::arg("target"), py::arg("omega_g"), py::arg("zeta_g"),
      "s^4 + cbar s^3 + kbar s^2 + 2 zeta_g omega_g kbar s + kbar omega_g^2, highest power first.");
  m.def(
      "manifold_poles",
      [](const SkyhookTarget& t, double wg, double zg) { return Eigen::VectorXcd(manifold_poles(t, wg, zg)); },
      py::arg("target"), py::arg("omega_g"), py::arg("zeta_g"),
      "Poles of the dynamics on the manifold with the geophone (rad/s).");
  m.def(
      "manifold_transmissibility",
      [](const SkyhookTarget& t, double wg, double zg,
         py::array_t<double, py::array::c_style | py::array::forcecast> f) {
        return skyreach_py::map_frequencies(f, [&](double x) { return manifold_transmissibility(t, wg, zg, x); });
      },
      py::arg("target"), py::arg("omega_g"), py::arg("zeta_g"), py::arg("f_hz"),
      "x/x0 on the manifold sigma-hat = 0 with the geophone (eq. 16).");
  m.def(
      "routh_hurwitz_stable", [](const Eigen::VectorXd& c) { return routh_hurwitz_stable(c); }, py::arg("coefficients"),
      "Routh-Hurwitz: True iff every root of the polynomial (highest power first) has Re < 0.");

  // ---- filters ----
  py::class_<SectionDesign>(m, "SectionDesign",
                            "Continuous section (b2 s^2 + b1 s + b0)/(s^2 + 2 zeta omega s + omega^2), or "
                            "(b1 s + b0)/(s + omega) for order 1; SI units (rad/s).")
      .def(py::init([](int order, double b2, double b1, double b0, double omega, double zeta) {
             return SectionDesign{order, b2, b1, b0, omega, zeta};
           }),
           py::arg("order"), py::arg("b2"), py::arg("b1"), py::arg("b0"), py::arg("omega"), py::arg("zeta") = 0.0)
      .def_readwrite("order", &SectionDesign::order)
      .def_readwrite("b2", &SectionDesign::b2)
      .def_readwrite("b1", &SectionDesign::b1)
      .def_readwrite("b0", &SectionDesign::b0)
      .def_readwrite("omega", &SectionDesign::omega)
      .def_readwrite("zeta", &SectionDesign::zeta)
      .def(
          "response",
          [](const SectionDesign& d, py::array_t<double, py::array::c_style | py::array::forcecast> f) {
            return skyreach_py::map_frequencies(f, [&](double x) { return d.response(x); });
          },
          py::arg("f_hz"), "Continuous response at f_hz.")
      .def("__repr__", [](const SectionDesign& d) {
        return "SectionDesign(order=" + std::to_string(d.order) + ", b2=" + std::to_string(d.b2) +
               ", b1=" + std::to_string(d.b1) + ", b0=" + std::to_string(d.b0) + ", omega=" + std::to_string(d.omega) +
               ", zeta=" + std::to_string(d.zeta) + ")";
      });
  py::module_ dm = m.def_submodule("design", "Continuous designs of the paper's loop (rad/s).");
  dm.def("lowpass1", &design::lowpass1, py::arg("omega"));
  dm.def("lowpass2", &design::lowpass2, py::arg("omega"), py::arg("zeta"));
  dm.def("geophone", &design::geophone, py::arg("omega_g"), py::arg("zeta_g"), "Eq. (15).");
  dm.def("geophone_correction", &design::geophone_correction, py::arg("omega1"), py::arg("zeta1"), py::arg("omega2"),
         py::arg("zeta2"));
  dm.def("derivative", &design::derivative, py::arg("tau"), "s / (1 + tau s).");
  bind_filter<double>(m, "Filter", "A discrete section (delta-form trapezoidal state space), double precision.");
  bind_filter<float>(m, "FilterF32", "The same section with float coefficients and state (embedded targets).");

  // ---- controller configuration ----
  using Cfg = DynamicConfig;
  py::class_<Cfg> cfg(m, "ControllerConfig",
                      "Configuration of the model-reaching controller (SI units). Validated when a Controller is "
                      "built; errors raise ValueError naming the field.");
  cfg.def(py::init([]() { return Cfg::paper(1); }), "The paper's SDOF settings (section III).")
      .def_static(
          "paper",
          [](Eigen::Index n, const std::string& k, const std::string& c, const std::string& m, bool friction) {
            return Cfg::paper(n, skyreach_py::parse_layout(n, k, c, m, friction));
          },
          py::arg("n") = 1, py::arg("stiffness_structure") = "diagonal", py::arg("damping_structure") = "diagonal",
          py::arg("mass_structure") = "diagonal", py::arg("friction_term") = true,
          "The paper's settings for n DOF with B = I and the given regressor layout; P has the paper's gain "
          "for every entry of each block (1e14, 1e10, 3e8, 1e3 for K, C, M, F).")
      .def_readwrite("sample_rate_hz", &Cfg::sample_rate_hz)
      .def_readwrite("geophone_correction", &Cfg::geophone_correction)
      .def_readwrite("allow_unstable_geophone", &Cfg::allow_unstable_geophone)
      .def_readwrite("relative_velocity_pole_hz", &Cfg::relative_velocity_pole_hz)
      .def_readwrite("adaptation", &Cfg::adaptation,
                     "False: a-hat stays at initial_estimates (the fixed-gain controller designed from them); P "
                     "is then only checked for shape.")
      .def_readwrite("freeze_adaptation_when_saturated", &Cfg::freeze_adaptation_when_saturated)
      .def_readwrite("reseat_after_fault", &Cfg::reseat_after_fault)
      // Sensor faults beyond NaN and range (sensor_faults.hpp; all off by default).
      .def_readwrite("clip_samples", &Cfg::clip_samples, "clipped: samples in a row at full scale (0: off)")
      .def_readwrite("clip_fraction", &Cfg::clip_fraction, "clipped: fraction of full scale")
      .def_readwrite("frozen_samples", &Cfg::frozen_samples, "frozen: bit-identical samples in a row (0: off)")
      .def_readwrite("disconnect_samples", &Cfg::disconnect_samples, "disconnected geophone: window (samples; 0: off)")
      .def_readwrite("disconnect_geophone_range", &Cfg::disconnect_geophone_range,
                     "disconnected geophone: flat below this range over the window (m/s)")
      .def_readwrite("disconnect_gap_range", &Cfg::disconnect_gap_range,
                     "disconnected geophone: the gap moves above this range over the window (m)")
      .def_readwrite("disengage_after_faults", &Cfg::disengage_after_faults,
                     "disengage after this many faulted samples in a row (0: never)")
      .def_readwrite("recovery_samples", &Cfg::recovery_samples,
                     "after a sensor fault: good samples at the safe output while the front end settles (0: none)")
      // Robust adaptation (issue 10; all off by default).
      .def_readwrite("projection_tolerance", &Cfg::projection_tolerance,
                     "eps of the Lavretsky-Wise projection: the outer 1/(1 + eps) <= q <= 1 layer of the set")
      .def_readwrite("dead_zone", &Cfg::dead_zone, "dead-zone on sigma-hat in the update (m/s); 0: off")
      .def_readwrite("leakage_rate", &Cfg::leakage_rate, "leakage rate: 1/s (sigma), 1/m (e)")
      .def_readwrite("friction_boundary_layer", &Cfg::friction_boundary_layer,
                     "phi of sat(d'/phi) in the friction signal (m/s); 0: sgn(d'), the paper's");
  skyreach_py::def_vector(cfg, "projection_min", &Cfg::projection_min);
  skyreach_py::def_vector(cfg, "projection_max", &Cfg::projection_max);
  skyreach_py::def_vector(cfg, "projection_radius", &Cfg::projection_radius);
  skyreach_py::def_vector(cfg, "nominal_estimates", &Cfg::nominal_estimates);
  cfg.def_property(
         "projection", [](const Cfg& c) { return std::string(to_string(c.projection)); },
         [](Cfg& c, const std::string& s) { c.projection = parse_projection(s); },
         "'none', 'box' (projection_min/max) or 'ellipsoid' (projection_radius around nominal_estimates)")
      .def_property(
          "leakage", [](const Cfg& c) { return std::string(to_string(c.leakage)); },
          [](Cfg& c, const std::string& s) { c.leakage = parse_leakage(s); },
          "'none', 'sigma' (sigma-modification) or 'e' (e-modification), toward nominal_estimates");
  skyreach_py::def_vector(cfg, "target_frequency_hz", &Cfg::target_frequency_hz);
  skyreach_py::def_vector(cfg, "target_damping", &Cfg::target_damping);
  skyreach_py::def_vector(cfg, "geophone_frequency_hz", &Cfg::geophone_frequency_hz);
  skyreach_py::def_vector(cfg, "geophone_damping", &Cfg::geophone_damping);
  skyreach_py::def_vector(cfg, "corrected_frequency_hz", &Cfg::corrected_frequency_hz);
  skyreach_py::def_vector(cfg, "corrected_damping", &Cfg::corrected_damping);
  skyreach_py::def_vector(cfg, "initial_estimates", &Cfg::initial_estimates);
  skyreach_py::def_vector(cfg, "output_min", &Cfg::output_min);
  skyreach_py::def_vector(cfg, "output_max", &Cfg::output_max);
  // Plausible input ranges per DOF (empty: the default, 1 m and 10 m/s, on every DOF).
  skyreach_py::def_vector(cfg, "max_relative_displacement", &Cfg::max_relative_displacement);
  skyreach_py::def_vector(cfg, "max_geophone_velocity", &Cfg::max_geophone_velocity);
  skyreach_py::def_vector(cfg, "max_base_velocity", &Cfg::max_base_velocity);
  // Slew limits per DOF (empty or 0: off).
  skyreach_py::def_vector(cfg, "max_displacement_slew", &Cfg::max_displacement_slew);
  skyreach_py::def_vector(cfg, "max_geophone_slew", &Cfg::max_geophone_slew);
  skyreach_py::def_matrix(cfg, "kd", &Cfg::kd, false);
  skyreach_py::def_matrix(cfg, "B", &Cfg::B, false);
  skyreach_py::def_matrix(cfg, "P", &Cfg::P, true);
  cfg.def_property(
         "stiffness_structure", [](const Cfg& c) { return std::string(to_string(c.structure.stiffness)); },
         [](Cfg& c, const std::string& s) { c.structure.stiffness = parse_structure(s, "stiffness_structure"); })
      .def_property(
          "damping_structure", [](const Cfg& c) { return std::string(to_string(c.structure.damping)); },
          [](Cfg& c, const std::string& s) { c.structure.damping = parse_structure(s, "damping_structure"); })
      .def_property(
          "mass_structure", [](const Cfg& c) { return std::string(to_string(c.structure.mass)); },
          [](Cfg& c, const std::string& s) { c.structure.mass = parse_structure(s, "mass_structure"); })
      .def_property(
          "friction_term", [](const Cfg& c) { return c.structure.friction; },
          [](Cfg& c, bool f) { c.structure.friction = f; })
      .def_property(
          "fault_output",
          [](const Cfg& c) { return std::string(c.fault_output == FaultOutput::Zero ? "zero" : "hold_last"); },
          [](Cfg& c, const std::string& s) { c.fault_output = parse_fault_output(s); })
      .def(
          "parameter_count",
          [](const Cfg& c) { return c.structure.parameter_count(static_cast<int>(c.target_frequency_hz.size())); },
          "Parameters the regressor carries for this layout and DOF count.")
      .def("copy", [](const Cfg& c) { return Cfg(c); })
      .def("__copy__", [](const Cfg& c) { return Cfg(c); })
      .def("__deepcopy__", [](const Cfg& c, py::dict) { return Cfg(c); }, py::arg("memo"));

  // ---- controller ----
  using Ctl = DynamicController;
  py::class_<Ctl> ctl(m, "Controller",
                      "Model-reaching adaptive controller (eqs. 3-19). Built from a ControllerConfig; step() takes "
                      "one sample of the gap sensor (m) and the raw geophone (m/s) and returns a StepStatus.");
  ctl.def(py::init([](const Cfg& c) {
            auto out = std::make_unique<Ctl>();
            skyreach_py::raise_if_error(out->configure(c));
            return out;
          }),
          py::arg("config"))
      .def(
          "step",
          [](Ctl& c, double d, double g) {
            return c.step(skyreach_py::scalar_sample(c, d), skyreach_py::scalar_sample(c, g));
          },
          py::arg("relative_displacement"), py::arg("geophone"))
      .def(
          "step",
          [](Ctl& c, const Eigen::Ref<const Eigen::VectorXd>& d, const Eigen::Ref<const Eigen::VectorXd>& g) {
            skyreach_py::check_step_sizes(c, {d.size(), g.size()}, "relative_displacement and geophone");
            return c.step(d, g);
          },
          py::arg("relative_displacement"), py::arg("geophone"))
      .def(
          "process",
          [](Ctl& c, const Eigen::Ref<const Eigen::MatrixXd>& d, const Eigen::Ref<const Eigen::MatrixXd>& g,
             long engage_at, skyreach_py::Telemetry* telemetry) {
            return skyreach_py::process_rows(
                c, {&d, &g}, "relative_displacement and geophone", engage_at, {{"sigma", &Ctl::sigma}},
                [](Ctl& x, const std::vector<Eigen::VectorXd>& r) { return x.step(r[0], r[1]); }, telemetry);
          },
          py::arg("relative_displacement"), py::arg("geophone"), py::arg("engage_at") = -1,
          py::arg("telemetry") = nullptr,
          "Runs step() over recorded samples (rows) in C++ with the GIL released; engages at sample engage_at "
          "(or never, if < 0); publishes into telemetry (a Telemetry) after every step, if given.")
      .def_property_readonly("manifold_state", [](const Ctl& c) { return Eigen::VectorXd(c.manifold_state()); })
      .def("geophone_stability", &Ctl::geophone_stability_of, py::arg("dof") = 0);
  skyreach_py::def_controller_common(ctl);
}
