// Helpers shared by the binding translation units.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <complex>
#include <string>
#include <vector>

#include <skyreach/status.hpp>

namespace skyreach_py {

namespace py = pybind11;

// A refused configuration becomes ValueError("<field>: <message>").
inline void raise_if_error(const skyreach::ConfigStatus& s, const std::string& prefix = "") {
  if (s.ok()) return;
  throw py::value_error(prefix + s.field + ": " + s.message);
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

// A vector field: reads as a 1-D numpy copy, accepts a 1-D array (or a scalar, as one entry).
template <typename Class, typename Vec, typename Owner>
void def_vector(py::class_<Class>& cls, const char* name, Vec Owner::*member) {
  cls.def_property(
      name, [member](const Class& c) { return Eigen::VectorXd((c.*member).template cast<double>()); },
      [member, name](Class& c, py::object v) {
        auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(v);
        if (!a) throw py::value_error(std::string(name) + ": expected a number or a 1-D array of numbers");
        if (a.ndim() > 1) throw py::value_error(std::string(name) + ": expected a 1-D array, got " +
                                                std::to_string(a.ndim()) + "-D");
        const py::ssize_t n = a.ndim() == 0 ? 1 : a.shape(0);
        Eigen::VectorXd out(n);
        for (py::ssize_t i = 0; i < n; ++i) out(i) = a.data()[i];
        c.*member = out;
      });
}

// A matrix field: reads as a 2-D numpy copy; accepts a 2-D array, or (diagonal_from_1d) a 1-D array
// or scalar taken as the diagonal.
template <typename Class, typename Mat, typename Owner>
void def_matrix(py::class_<Class>& cls, const char* name, Mat Owner::*member, bool diagonal_from_1d) {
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
                              (diagonal_from_1d ? " (or a 1-D diagonal)" : "") + ", got " +
                              std::to_string(a.ndim()) + "-D");
      });
}

}  // namespace skyreach_py
