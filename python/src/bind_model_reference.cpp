// Python bindings of the model-reference controller (model_reference.hpp): the baseline of the
// paper's refs [14]-[16], beside Controller. Errors raise ValueError("<field>: <message>") with the
// shared settings named "law.<field>".
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <skyreach/model_reference.hpp>

#include "bind_common.hpp"

namespace py = pybind11;
using namespace skyreach;

void bind_model_reference(py::module_& m) {
  using Cfg = DynamicModelReferenceConfig;
  using LawCfg = DynamicConfig;
  py::class_<Cfg> cfg(m, "ModelReferenceConfig",
                      "Configuration of the model-reference controller: every shared setting in `law` (a "
                      "ControllerConfig; its target is the reference model) and the tracking bandwidth "
                      "Lambda / (2 pi) per DOF. Validated when a ModelReferenceController is built.");
  cfg.def(py::init([](const std::optional<LawCfg>& law) {
            if (!law) return Cfg::paper(1);
            Cfg c;
            c.law = *law;
            c.tracking_bandwidth_hz =
                Eigen::VectorXd::Constant(law->target_frequency_hz.size(), Cfg::paper_tracking_bandwidth_hz);
            return c;
          }),
          py::arg("law") = py::none(),
          "The paper's SDOF settings; or the given shared settings with the default tracking bandwidth per DOF.")
      .def_static(
          "paper",
          [](Eigen::Index n, const std::string& k, const std::string& c, const std::string& m, bool friction) {
            return Cfg::paper(n, skyreach_py::parse_layout(n, k, c, m, friction));
          },
          py::arg("n") = 1, py::arg("stiffness_structure") = "diagonal", py::arg("damping_structure") = "diagonal",
          py::arg("mass_structure") = "diagonal", py::arg("friction_term") = true,
          "law = ControllerConfig.paper(n, ...); tracking_bandwidth_hz = 10 Hz per DOF.")
      .def_readwrite("law", &Cfg::law, "The shared settings (a ControllerConfig, edited in place).")
      .def_readonly_static("paper_tracking_bandwidth_hz", &Cfg::paper_tracking_bandwidth_hz)
      .def("copy", [](const Cfg& c) { return Cfg(c); })
      .def("__copy__", [](const Cfg& c) { return Cfg(c); })
      .def("__deepcopy__", [](const Cfg& c, py::dict) { return Cfg(c); }, py::arg("memo"));
  skyreach_py::def_vector(cfg, "tracking_bandwidth_hz", &Cfg::tracking_bandwidth_hz);

  using Ctl = DynamicModelReferenceController;
  py::class_<Ctl> ctl(m, "ModelReferenceController",
                      "Model-reference adaptive controller (the paper's refs [14]-[16]): the plant tracks a skyhook "
                      "reference model driven by the measured base velocity, with the same regressor, k_d and "
                      "adaptation law as Controller. step() takes the gap sensor (m), the raw geophone (m/s) and "
                      "the base velocity (m/s).");
  ctl.def(py::init([](const Cfg& c) {
            auto out = std::make_unique<Ctl>();
            skyreach_py::raise_if_error(out->configure(c));
            return out;
          }),
          py::arg("config"))
      .def(
          "step",
          [](Ctl& c, double d, double g, double v0) {
            return c.step(skyreach_py::scalar_sample(c, d), skyreach_py::scalar_sample(c, g),
                          skyreach_py::scalar_sample(c, v0));
          },
          py::arg("relative_displacement"), py::arg("geophone"), py::arg("base_velocity"))
      .def(
          "step",
          [](Ctl& c, const Eigen::Ref<const Eigen::VectorXd>& d, const Eigen::Ref<const Eigen::VectorXd>& g,
             const Eigen::Ref<const Eigen::VectorXd>& v0) {
            skyreach_py::check_step_sizes(c, {d.size(), g.size(), v0.size()},
                                          "relative_displacement, geophone and base_velocity");
            return c.step(d, g, v0);
          },
          py::arg("relative_displacement"), py::arg("geophone"), py::arg("base_velocity"))
      .def(
          "process",
          [](Ctl& c, const Eigen::Ref<const Eigen::MatrixXd>& d, const Eigen::Ref<const Eigen::MatrixXd>& g,
             const Eigen::Ref<const Eigen::MatrixXd>& v0, long engage_at, skyreach_py::Telemetry* telemetry) {
            return skyreach_py::process_rows(
                c, {&d, &g, &v0}, "relative_displacement, geophone and base_velocity", engage_at,
                {{"sigma", &Ctl::sigma},
                 {"tracking_error", &Ctl::tracking_error},
                 {"reference_displacement", &Ctl::reference_displacement},
                 {"reference_velocity", &Ctl::reference_velocity}},
                [](Ctl& x, const std::vector<Eigen::VectorXd>& r) { return x.step(r[0], r[1], r[2]); }, telemetry);
          },
          py::arg("relative_displacement"), py::arg("geophone"), py::arg("base_velocity"), py::arg("engage_at") = -1,
          py::arg("telemetry") = nullptr,
          "Runs step() over recorded samples (rows) in C++ with the GIL released; engages at sample engage_at "
          "(or never, if < 0); publishes into telemetry (a Telemetry) after every step, if given.")
      .def_property_readonly(
          "tracking_error", [](const Ctl& c) { return Eigen::VectorXd(c.tracking_error()); }, "e = d - d_m (m).")
      .def_property_readonly(
          "tracking_error_rate", [](const Ctl& c) { return Eigen::VectorXd(c.tracking_error_rate()); },
          "e' = v-hat - v_m (m/s).")
      .def_property_readonly(
          "reference_displacement", [](const Ctl& c) { return Eigen::VectorXd(c.reference_displacement()); },
          "d_m = x_m - x0 (m).")
      .def_property_readonly(
          "reference_velocity", [](const Ctl& c) { return Eigen::VectorXd(c.reference_velocity()); },
          "v_m = x_m' (m/s).")
      .def_property_readonly(
          "reference_acceleration", [](const Ctl& c) { return Eigen::VectorXd(c.reference_acceleration()); },
          "v_m' = -C-bar v_m - K-bar d_m (m/s^2).")
      .def_property_readonly(
          "tracking_bandwidth", [](const Ctl& c) { return Eigen::VectorXd(c.tracking_bandwidth()); },
          "Lambda per DOF (rad/s).")
      .def("tracking_stability", &Ctl::tracking_stability_of, py::arg("dof") = 0,
           "This law's geophone condition Lambda/omega_g > 1/(2 zeta_g) (not eq. 17).");
  skyreach_py::def_controller_common(ctl);

  m.def("tracking_stability", &tracking_stability, py::arg("lambda_"), py::arg("omega_g"), py::arg("zeta_g"),
        "The model-reference loop's geophone condition: ratio = Lambda/omega_g, bound = 1/(2 zeta_g).");
}
