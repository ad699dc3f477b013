// Python binding of the persistent-excitation Gram matrix of eq. (14) (skyreach/analysis/excitation.hpp),
// the one piece of offline analysis that needs the core: it builds each sample's dense regressor with
// Regressor::dense, so its columns are exactly the law's. Everything else offline (spectra, transfer
// functions, settling, rms, tones) is skyreach.analysis on scipy.signal and numpy. Records are numpy
// arrays with samples along axis 0, (N,) or (N, n); bad input raises ValueError("<argument>: ...").
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include <skyreach/analysis/excitation.hpp>

#include "bind_common.hpp"

namespace py = pybind11;
using namespace skyreach;
using namespace skyreach::analysis;

namespace {

using InArray = py::array_t<double, py::array::f_style | py::array::forcecast>;

// A record (N,) or (N, m) viewed as an N x m column-major matrix (a copy only if numpy must convert).
struct Record {
  InArray array;
  Eigen::Index rows = 0, cols = 0;
  bool one_d = true;
  Eigen::Map<const Eigen::MatrixXd> m() const { return {rows ? array.data() : nullptr, rows, cols}; }
};

Record to_record(const py::object& obj, const char* field) {
  Record r;
  r.array = InArray::ensure(obj);
  if (!r.array) throw py::value_error(std::string(field) + ": expected an array of numbers");
  if (r.array.ndim() != 1 && r.array.ndim() != 2)
    throw py::value_error(std::string(field) +
                          ": expected a 1-D array (samples,) or a 2-D array (samples, channels), "
                          "got " +
                          std::to_string(r.array.ndim()) + "-D");
  r.one_d = r.array.ndim() == 1;
  r.rows = r.array.shape(0);
  r.cols = r.one_d ? 1 : r.array.shape(1);
  return r;
}

Eigen::Index optional_count(const py::object& obj, const char* field) {
  if (obj.is_none()) return -1;
  const auto v = obj.cast<Eigen::Index>();
  if (v < 0) throw py::value_error(std::string(field) + ": must be >= 0 (or None), got " + std::to_string(v));
  return v;
}

// A list of p x p matrices as one (count, p, p) array.
py::array_t<double> stack(const std::vector<Eigen::MatrixXd>& ms, Eigen::Index p) {
  py::array_t<double> out(
      {static_cast<py::ssize_t>(ms.size()), static_cast<py::ssize_t>(p), static_cast<py::ssize_t>(p)});
  auto o = out.mutable_unchecked<3>();
  for (std::size_t w = 0; w < ms.size(); ++w)
    for (Eigen::Index i = 0; i < p; ++i)
      for (Eigen::Index j = 0; j < p; ++j) o(static_cast<py::ssize_t>(w), i, j) = ms[w](i, j);
  return out;
}

}  // namespace

void bind_excitation(py::module_& m) {
  // ---- persistent excitation, eq. (14) (excitation.hpp) ----
  py::class_<GramWindows>(m, "ExcitationGram",
                          "Gram matrices G = integral Y^T Y dt of eq. (14) over consecutive windows, with their "
                          "singular values, condition numbers, correlation R_ij = G_ij / sqrt(G_ii G_jj) and "
                          "column angles acos|R_ij| in degrees. Per-window arrays have the window along axis 0.")
      .def_readonly("parameter_names", &GramWindows::parameter_names, "k, c, m, f (1 DOF) or K[i,j], ... (eq. 18).")
      .def_readonly("t_first", &GramWindows::t_first, "Window starts, s.")
      .def_readonly("t_last", &GramWindows::t_last, "Window ends (exclusive), s.")
      .def_property_readonly(
          "gram", [](const GramWindows& g) { return stack(g.gram, g.singular_values.cols()); }, "(windows, p, p).")
      .def_readonly("singular_values", &GramWindows::singular_values, "(windows, p), descending.")
      .def_readonly("condition_number", &GramWindows::condition_number,
                    "sigma_max / sigma_min of G (inf if sigma_min = 0); mixes the columns' units.")
      .def_property_readonly(
          "correlation", [](const GramWindows& g) { return stack(g.correlation, g.singular_values.cols()); },
          "(windows, p, p): G with unit-norm columns (NaN where a column is zero).")
      .def_readonly("correlation_singular_values", &GramWindows::correlation_singular_values)
      .def_readonly("correlation_condition_number", &GramWindows::correlation_condition_number,
                    "Unit-free: near 1 well excited, large nearly collinear.")
      .def_property_readonly(
          "angle_deg", [](const GramWindows& g) { return stack(g.angle_deg, g.singular_values.cols()); },
          "(windows, p, p): acos(|G_ij| / sqrt(G_ii G_jj)) in degrees, 0 (collinear) to 90.")
      .def(
          "angle_between",
          [](const GramWindows& g, const std::string& a, const std::string& b) {
            auto index = [&](const std::string& name, const char* field) {
              for (std::size_t i = 0; i < g.parameter_names.size(); ++i)
                if (g.parameter_names[i] == name) return static_cast<Eigen::Index>(i);
              std::string names;
              for (const std::string& n : g.parameter_names) names += (names.empty() ? "" : ", ") + n;
              throw py::value_error(std::string(field) + ": no parameter '" + name + "'; the parameters are " + names);
            };
            const Eigen::Index i = index(a, "a"), j = index(b, "b");
            Eigen::VectorXd out(static_cast<Eigen::Index>(g.angle_deg.size()));
            for (std::size_t w = 0; w < g.angle_deg.size(); ++w)
              out(static_cast<Eigen::Index>(w)) = g.angle_deg[w](i, j);
            return out;
          },
          py::arg("a"), py::arg("b"), "Angle in degrees between the columns of parameters a and b, per window.");
  m.def(
      "excitation_gram",
      [](const py::object& d, const py::object& dd, const py::object& ms, const py::object& fr, double fs, double start,
         double window, const py::object& count, const std::string& k, const std::string& c, const std::string& mass,
         bool friction) {
        const RegressorLayout layout{skyreach_py::parse_structure(k, "stiffness_structure"),
                                     skyreach_py::parse_structure(c, "damping_structure"),
                                     skyreach_py::parse_structure(mass, "mass_structure"), friction};
        const Record rd = to_record(d, "displacement"), rdd = to_record(dd, "relative_velocity"),
                     rm = to_record(ms, "mass_signal");
        Record rf;
        if (!fr.is_none()) rf = to_record(fr, "friction_signal");
        const Eigen::Index n = optional_count(count, "count");
        if (n == 0) throw py::value_error("count: must be >= 1 (or None for every whole window from start)");
        const RegressorRecord record{rd.m(), rdd.m(), rm.m(), rf.m()};
        GramWindows g;
        ConfigStatus s;
        {
          py::gil_scoped_release release;
          s = excitation_gram(record, layout, fs, start, window, n, g);
        }
        skyreach_py::raise_if_error(s);
        return g;
      },
      py::arg("displacement"), py::arg("relative_velocity"), py::arg("mass_signal"), py::arg("friction_signal"),
      py::arg("fs"), py::arg("start"), py::arg("window"), py::arg("count") = py::none(), py::kw_only(),
      py::arg("stiffness_structure") = "diagonal", py::arg("damping_structure") = "diagonal",
      py::arg("mass_structure") = "diagonal", py::arg("friction_term") = true,
      "Eq. (14): G = T sum_k Y_k^T Y_k over the windows [start + i window, start + (i+1) window), i < count (None: "
      "every whole window in the record), with Y_k the dense regressor of sample k (Regressor::dense) built from "
      "the four regressor signals, each (N,) or (N, n) at fs (row k at t = k / fs). friction_signal may be None "
      "when friction_term is False.");
}
