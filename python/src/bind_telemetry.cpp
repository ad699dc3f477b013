// skyreach.Telemetry: read a running controller's a-hat, sigma-hat, u, status and counters from
// another Python thread (telemetry.hpp; README "Telemetry from the real-time thread").
//
//   t = skyreach.Telemetry(ctl)
//   threading.Thread(target=monitor, args=(t,)).start()   # monitor calls t.read()
//   ctl.process(d, g, engage_at=..., telemetry=t)          # publishes after every step, GIL released
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>
#include <skyreach/telemetry.hpp>

#include "bind_common.hpp"
#include "bind_telemetry.hpp"

namespace py = pybind11;
using skyreach_py::Telemetry;
using skyreach_py::TelemetryChannelPy;

namespace {

// f(controller) with the C++ controller behind a Python Controller or ModelReferenceController.
template <typename F>
auto with_controller(const py::object& obj, F f) {
  if (py::isinstance<skyreach::DynamicController>(obj)) return f(obj.cast<const skyreach::DynamicController&>());
  if (py::isinstance<skyreach::DynamicModelReferenceController>(obj))
    return f(obj.cast<const skyreach::DynamicModelReferenceController&>());
  throw py::type_error("controller: expected a Controller or ModelReferenceController, got " +
                       std::string(py::str(py::type::of(obj).attr("__name__"))));
}

py::object read_frame(const Telemetry& t, double timeout) {
  if (!(timeout >= 0.0)) throw py::value_error("timeout: must be >= 0 seconds, got " + std::to_string(timeout));
  auto f = std::make_unique<TelemetryChannelPy::Frame>();
  skyreach::TelemetryReadResult r;
  std::uint64_t retries = 0;
  {
    // A read overlaps a publish only for the publish's few hundred ns; on a busy machine the writer
    // may be preempted in the middle of one, so give it the CPU and try again.
    py::gil_scoped_release release;
    const auto t0 = std::chrono::steady_clock::now();
    for (;;) {
      r = t.channel().read(*f, 1000);
      retries += r.retries;
      if (r.status != skyreach::TelemetryRead::Busy ||
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout)
        break;
      std::this_thread::yield();
    }
  }
  if (r.status == skyreach::TelemetryRead::Empty) return py::none();
  if (r.status == skyreach::TelemetryRead::Busy) {
    const std::string msg = "telemetry: every read for " + std::to_string(timeout) +
                            " s overlapped a publish (is the writer stopped in the middle of one?); raise timeout";
    PyErr_SetString(PyExc_TimeoutError, msg.c_str());
    throw py::error_already_set();
  }
  py::dict out;
  out["sample_index"] = f->sample_index;
  out["publication"] = r.publication;
  out["retries"] = retries;
  out["status"] = f->status;
  out["engaged"] = f->engaged;
  out["estimates"] = Eigen::VectorXd(f->estimates());
  out["sigma"] = Eigen::VectorXd(f->sigma());
  out["output"] = Eigen::VectorXd(f->output());
  out["counters"] = skyreach_py::step_counters_dict(f->counters);
  return out;
}

}  // namespace

void bind_telemetry(py::module_& m) {
  py::class_<Telemetry> cls(
      m, "Telemetry",
      "Wait-free telemetry of one controller (a seqlock, telemetry.hpp): Controller.process(..., telemetry=t) "
      "and ModelReferenceController.process publish a-hat, sigma-hat, u, the status, the counters and the "
      "sample index after every step, with the GIL released; read() from any other thread returns the last "
      "consistent frame. One writer at a time.");
  cls.def(py::init([](const py::object& controller) {
            return with_controller(controller, [](const auto& c) {
              return std::make_unique<Telemetry>(c.dofs(), c.actuators(), c.parameters());
            });
          }),
          py::arg("controller"), "A channel sized for this controller (its DOF, actuators and parameters).")
      .def("read", &read_frame, py::arg("timeout") = 1.0,
           "The last frame published, or None if nothing was: a dict of sample_index (steps so far), "
           "publication (1 = the first publish), retries (reads repeated because they overlapped a publish), "
           "status, engaged, estimates, sigma, output and counters (as Controller.counters). Releases the GIL.")
      .def(
          "publish",
          [](Telemetry& t, const py::object& controller) {
            with_controller(controller, [&t](const auto& c) {
              t.check_fits(c);
              const Telemetry::Writer writer(&t);
              writer.channel()->publish(c);
              return 0;
            });
          },
          py::arg("controller"), "Publishes the controller's current state (e.g. after a step() from Python).")
      .def_property_readonly(
          "publications", [](const Telemetry& t) { return t.channel().publications(); }, "Publishes so far.")
      .def_property_readonly("dofs", [](const Telemetry& t) { return t.channel().dofs(); })
      .def_property_readonly("actuators", [](const Telemetry& t) { return t.channel().actuators(); })
      .def_property_readonly("parameters", [](const Telemetry& t) { return t.channel().parameters(); })
      .def_property_readonly(
          "words_per_frame", [](const Telemetry& t) { return t.channel().words_per_frame(); },
          "Machine words one publish writes (the frame's configured part).");
  cls.attr("capacity") = skyreach_py::telemetry_capacity;
}
