// Helpers shared by the binding translation units.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <complex>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <string>
#include <utility>
#include <vector>

#include <skyreach/regressor.hpp>
#include <skyreach/status.hpp>

#include "bind_errors.hpp"
#include "bind_telemetry.hpp"

namespace skyreach_py {

namespace py = pybind11;

// For C++ loops that run with the GIL released: takes the GIL for a moment and runs Python's signal
// handlers. True when one raised (Ctrl-C: KeyboardInterrupt, left set for error_already_set).
inline bool python_interrupt_pending() {
  py::gil_scoped_acquire gil;
  return PyErr_CheckSignals() != 0;
}

// Evaluates fn(f) over an array of frequencies (any shape), returning a complex array of that shape.
template <typename Fn>
py::array_t<std::complex<double>> map_frequencies(py::array_t<double, py::array::c_style | py::array::forcecast> f,
                                                  Fn fn) {
  std::vector<py::ssize_t> shape(f.shape(), f.shape() + f.ndim());
  py::array_t<std::complex<double>> out(shape);
  const double* in = f.data();
  std::complex<double>* o = out.mutable_data();
  for (py::ssize_t k = 0; k < f.size(); ++k) o[k] = fn(in[k]);
  return out;
}

// An integer field whose setter refuses a value outside the C++ type's range (or below
// `min_value`) with a one-line ValueError naming the field (pybind11 alone raises a TypeError
// listing signatures). Takes any Python int (or an object with __index__); a float is refused, as
// by pybind11.
template <typename Class, typename Int, typename Owner>
void def_integer(py::class_<Class>& cls, const char* name, Int Owner::* member, const char* doc = "",
                 Int min_value = std::numeric_limits<Int>::min()) {
  static_assert(std::is_integral_v<Int>, "def_integer is for integer fields");
  cls.def_property(
      name, [member](const Class& c) { return c.*member; },
      [member, name, min_value](Class& c, const py::object& v) {
        if (PyFloat_Check(v.ptr()) || !PyIndex_Check(v.ptr()))
          throw py::type_error(std::string(name) + ": expected an integer, got " +
                               std::string(py::str(py::type::of(v).attr("__name__"))));
        const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(v.ptr()));
        const py::int_ lo(min_value), hi(std::numeric_limits<Int>::max());
        if (i < lo || i > hi)
          throw py::value_error(std::string(name) + ": must be an integer in [" + std::string(py::str(lo)) + ", " +
                                std::string(py::str(hi)) + "], got " + std::string(py::str(i)));
        c.*member = i.cast<Int>();
      },
      doc);
}

// A vector field: reads as a 1-D numpy copy, accepts a 1-D array (or a scalar, as one entry).
template <typename Class, typename Vec, typename Owner>
void def_vector(py::class_<Class>& cls, const char* name, Vec Owner::* member) {
  cls.def_property(
      name, [member](const Class& c) { return Eigen::VectorXd((c.*member).template cast<double>()); },
      [member, name](Class& c, py::object v) {
        auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(v);
        if (!a) throw py::value_error(std::string(name) + ": expected a number or a 1-D array of numbers");
        if (a.ndim() > 1)
          throw py::value_error(std::string(name) + ": expected a 1-D array, got " + std::to_string(a.ndim()) + "-D");
        const py::ssize_t n = a.ndim() == 0 ? 1 : a.shape(0);
        Eigen::VectorXd out(n);
        for (py::ssize_t i = 0; i < n; ++i) out(i) = a.data()[i];
        c.*member = out;
      });
}

// A matrix field: reads as a 2-D numpy copy; accepts a 2-D array, or (diagonal_from_1d) a 1-D array
// or scalar taken as the diagonal.
template <typename Class, typename Mat, typename Owner>
void def_matrix(py::class_<Class>& cls, const char* name, Mat Owner::* member, bool diagonal_from_1d) {
  cls.def_property(
      name, [member](const Class& c) { return Eigen::MatrixXd((c.*member).template cast<double>()); },
      [member, name, diagonal_from_1d](Class& c, py::object v) {
        auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(v);
        if (!a) throw py::value_error(std::string(name) + ": expected an array of numbers");
        if (a.ndim() == 2) {
          Eigen::MatrixXd out(a.shape(0), a.shape(1));
          for (py::ssize_t i = 0; i < a.shape(0); ++i)
            for (py::ssize_t j = 0; j < a.shape(1); ++j) out(i, j) = a.at(i, j);
          c.*member = out;
          return;
        }
        if (a.ndim() <= 1 && diagonal_from_1d) {
          const py::ssize_t n = a.ndim() == 0 ? 1 : a.shape(0);
          Eigen::VectorXd d(n);
          for (py::ssize_t i = 0; i < n; ++i) d(i) = a.data()[i];
          c.*member = d.asDiagonal();
          return;
        }
        if (a.ndim() == 0) {
          Eigen::MatrixXd out(1, 1);
          out(0, 0) = a.data()[0];
          c.*member = out;
          return;
        }
        throw py::value_error(std::string(name) + ": expected a 2-D array" +
                              (diagonal_from_1d ? " (or a 1-D diagonal)" : "") + ", got " + std::to_string(a.ndim()) +
                              "-D");
      });
}

// ---- the adaptive controllers (Controller, ModelReferenceController) ----

inline skyreach::Structure parse_structure(const std::string& s, const char* field) {
  skyreach::Structure out{};
  if (!skyreach::parse_structure(s.c_str(), out))
    throw py::value_error(std::string(field) + ": must be 'diagonal', 'symmetric' or 'full', got '" + s + "'");
  return out;
}

// The arguments of ControllerConfig.paper() / ModelReferenceConfig.paper(), checked.
inline skyreach::RegressorLayout parse_layout(Eigen::Index n, const std::string& k, const std::string& c,
                                              const std::string& m, bool friction) {
  if (n < 1) throw py::value_error("n: the number of DOF must be >= 1, got " + std::to_string(n));
  return {parse_structure(k, "stiffness_structure"), parse_structure(c, "damping_structure"),
          parse_structure(m, "mass_structure"), friction};
}

template <typename Ctl>
std::vector<std::string> parameter_names(const Ctl& c) {
  std::vector<std::string> names;
  char buf[32];
  for (Eigen::Index j = 0; j < c.parameters(); ++j) {
    c.regressor().parameter_name(j, buf, sizeof buf);
    names.emplace_back(buf);
  }
  return names;
}

// step() arguments: `sizes` of the inputs `names` (e.g. "relative_displacement and geophone") must
// each be the controller's DOF count.
template <typename Ctl>
void check_step_sizes(const Ctl& c, const std::vector<Eigen::Index>& sizes, const std::string& names) {
  bool ok = true;
  std::string got;
  for (std::size_t j = 0; j < sizes.size(); ++j) {
    ok = ok && sizes[j] == c.dofs();
    got += (j == 0 ? "" : j + 1 == sizes.size() ? " and " : ", ") + std::to_string(sizes[j]);
  }
  if (!ok) throw py::value_error("step(): " + names + " need " + std::to_string(c.dofs()) + " entries, got " + got);
}

// Scalars are one sample of a 1-DOF controller.
template <typename Ctl>
Eigen::Matrix<double, 1, 1> scalar_sample(const Ctl& c, double x) {
  if (c.dofs() != 1) throw py::value_error("step(): scalars are for 1 DOF; pass arrays of " + std::to_string(c.dofs()));
  return Eigen::Matrix<double, 1, 1>::Constant(x);
}

// A per-DOF result recorded by process(): its key and the controller's accessor.
template <typename Ctl>
using DofRecord = std::pair<const char*, const typename Ctl::DofVec& (Ctl::*)() const>;

// process(): runs step(c, rows) over the rows of the inputs (samples x n each) in C++ with the GIL
// released, engaging at sample engage_at (never if < 0). Returns control, params, status and the
// given per-DOF records, one row per sample. With a telemetry channel, publishes into it after
// every step (other Python threads read it meanwhile: the GIL is released).
template <typename Ctl, typename Step>
py::dict process_rows(Ctl& c, const std::vector<const Eigen::Ref<const Eigen::MatrixXd>*>& inputs,
                      const std::string& names, long engage_at, const std::vector<DofRecord<Ctl>>& records, Step step,
                      Telemetry* telemetry = nullptr) {
  if (telemetry) telemetry->check_fits(c);
  const Telemetry::Writer writer(telemetry);  // one writer at a time
  TelemetryChannelPy* const channel = writer.channel();
  const Eigen::Index N = inputs.front()->rows(), n = c.dofs();
  for (const auto* in : inputs)
    if (in->cols() != n || in->rows() != N)
      throw py::value_error("process(): " + names + " must all be (samples, " + std::to_string(n) + ")");
  Eigen::MatrixXd u(N, c.actuators()), params(N, c.parameters());
  std::vector<Eigen::MatrixXd> recorded(records.size(), Eigen::MatrixXd(N, n));
  py::array_t<std::uint8_t> status(N);
  auto st = status.mutable_unchecked<1>();
  std::vector<Eigen::VectorXd> rows(inputs.size(), Eigen::VectorXd(n));
  bool interrupted = false;  // Ctrl-C, checked every 65536 rows (a few ms)
  {
    py::gil_scoped_release release;
    for (Eigen::Index k = 0; k < N; ++k) {
      if (k % 65536 == 0 && k > 0 && python_interrupt_pending()) {
        interrupted = true;
        break;
      }
      if (engage_at >= 0 && k == engage_at) c.engage();
      for (std::size_t j = 0; j < inputs.size(); ++j) rows[j] = inputs[j]->row(k).transpose();
      st(k) = static_cast<std::uint8_t>(step(c, rows));
      u.row(k) = c.output().transpose();
      params.row(k) = c.estimates().transpose();
      for (std::size_t r = 0; r < records.size(); ++r) recorded[r].row(k) = (c.*records[r].second)().transpose();
      if (channel) channel->publish(c);
    }
  }
  if (interrupted) throw py::error_already_set();
  py::dict out;
  out["control"] = u;
  out["params"] = params;
  out["status"] = status;
  for (std::size_t r = 0; r < records.size(); ++r) out[records[r].first] = recorded[r];
  return out;
}

// StepCounters as a dict: {"steps", "trips", "samples": {name: n}, "episodes": {name: n}}, names as
// StepStatus's (to_string, spaces as underscores).
inline py::dict step_counters_dict(const skyreach::StepCounters& k) {
  py::dict samples, episodes;
  for (int i = 0; i < skyreach::step_status_count; ++i) {
    std::string name = skyreach::to_string(static_cast<skyreach::StepStatus>(i));
    for (char& ch : name)
      if (ch == ' ') ch = '_';
    samples[py::str(name)] = k.samples[i];
    episodes[py::str(name)] = k.episodes[i];
  }
  py::dict out;
  out["steps"] = k.steps;
  out["trips"] = k.trips;
  out["samples"] = samples;
  out["episodes"] = episodes;
  return out;
}

// What both controller bindings have beyond construction, step() and process().
template <typename Ctl>
void def_controller_common(py::class_<Ctl>& cls) {
  cls.def("engage", &Ctl::engage, "Engage at the next step, with the error seated so that sigma = 0 exactly.")
      .def("disengage", &Ctl::disengage)
      .def("reset", &Ctl::reset)
      .def_property_readonly("output", [](const Ctl& c) { return Eigen::VectorXd(c.output()); })
      .def_property_readonly("sigma", [](const Ctl& c) { return Eigen::VectorXd(c.sigma()); })
      .def_property_readonly("corrected_velocity", [](const Ctl& c) { return Eigen::VectorXd(c.corrected_velocity()); })
      .def_property_readonly("relative_velocity", [](const Ctl& c) { return Eigen::VectorXd(c.relative_velocity()); })
      .def_property(
          "estimates", [](const Ctl& c) { return Eigen::VectorXd(c.estimates()); },
          // Through set_estimates(): size, finiteness, precision and the projection set checked.
          [](Ctl& c, const Eigen::VectorXd& a) { raise_if_error(c.set_estimates(a)); })
      .def_property_readonly("status", &Ctl::status)
      .def_property_readonly(
          "counters", [](const Ctl& c) { return step_counters_dict(c.counters()); },
          "What step() has done since configure/reset: steps (the next sample's index), trips, and per "
          "StepStatus name the samples and episodes (runs) that returned it.")
      .def_property_readonly("engaged", &Ctl::engaged)
      .def_property_readonly("dofs", &Ctl::dofs)
      .def_property_readonly("actuators", &Ctl::actuators)
      .def_property_readonly("parameters", &Ctl::parameters)
      .def_property_readonly("sample_rate_hz", &Ctl::sample_rate_hz)
      .def_property_readonly("param_names", [](const Ctl& c) { return parameter_names(c); })
      .def_property_readonly("B_pinv", [](const Ctl& c) { return Eigen::MatrixXd(c.B_pinv()); })
      .def(
          "regressor",
          [](const Ctl& c) {
            Eigen::MatrixXd Y(c.dofs(), c.parameters());
            c.regressor().dense(c.regressor_signals(), Y);
            return Y;
          },
          "The regressor Y of the last step (n x p), eq. (5)/(19).")
      .def(
          "pack_parameters",
          [](const Ctl& c, const Eigen::MatrixXd& K, const Eigen::MatrixXd& C, const Eigen::MatrixXd& M,
             const Eigen::VectorXd& F) {
            const Eigen::Index n = c.dofs();
            if (K.rows() != n || K.cols() != n || C.rows() != n || C.cols() != n || M.rows() != n || M.cols() != n ||
                F.size() != n)
              throw py::value_error("pack_parameters: K, C, M must be n x n and F of n entries");
            Eigen::VectorXd a(c.parameters());
            c.regressor().pack(K, C, M, F, a);
            return a;
          },
          py::arg("K"), py::arg("C"), py::arg("M"), py::arg("F"),
          "Known K, C, M, F in this controller's parameter layout (eq. 18).")
      .def("target", &Ctl::target, py::arg("dof") = 0);
}

}  // namespace skyreach_py
