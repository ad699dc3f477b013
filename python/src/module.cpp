// The compiled module skyreach._core: one PYBIND11_MODULE for every python/src/bind_*.cpp.
#include <pybind11/pybind11.h>

#include <skyreach/version.hpp>

namespace py = pybind11;

void bind_telemetry(py::module_& m);
void bind_core(py::module_& m);
void bind_model_reference(py::module_& m);
void bind_sim(py::module_& m);
void bind_excitation(py::module_& m);
void bind_state(py::module_& m);
void guard_construction(py::module_& m);

PYBIND11_MODULE(_core, m) {
  m.doc() = "skyreach C++ core: the model-reaching adaptive controller and its simulator.";
  m.attr("__version__") = skyreach::version;
  bind_telemetry(m);  // first: the controllers' process() take a Telemetry
  bind_core(m);
  bind_model_reference(m);
  bind_sim(m);
  bind_excitation(m);
  bind_state(m);          // after both controllers: it adds to their classes
  guard_construction(m);  // last: it walks every class bound above
}
