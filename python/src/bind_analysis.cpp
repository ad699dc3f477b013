// Python bindings of the offline analysis (skyreach/analysis/*.hpp): Welch spectra, H1 transfer
// functions and coherence, the persistent-excitation Gram matrix of eq. (14), settling and windowed
// rms, tone phasors. Records are numpy arrays with samples along axis 0: (N,) for one channel or
// (N, m) for m; results keep that dimensionality. The numbers are computed in C++ with the GIL
// released; bad input raises ValueError("<argument>: <what is wrong>").
#include <pybind11/complex.h>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <string>
#include <vector>

#include <skyreach/analysis/analysis.hpp>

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
    throw py::value_error(std::string(field) + ": expected a 1-D array (samples,) or a 2-D array (samples, channels), "
                          "got " + std::to_string(r.array.ndim()) + "-D");
  r.one_d = r.array.ndim() == 1;
  r.rows = r.array.shape(0);
  r.cols = r.one_d ? 1 : r.array.shape(1);
  return r;
}

// An optional per-column value: None, a number (every column) or one value per column.
Eigen::VectorXd per_column(const py::object& obj, Eigen::Index cols, const char* field) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() > 1) throw py::value_error(std::string(field) + ": expected a number or one number per column");
  if (a.ndim() == 0 || a.size() == 1) return Eigen::VectorXd::Constant(cols, a.data()[0]);
  if (a.size() != cols)
    throw py::value_error(std::string(field) + ": expected a number or " + std::to_string(cols) +
                          " values (one per column), got " + std::to_string(a.size()));
  return Eigen::Map<const Eigen::VectorXd>(a.data(), cols);
}

Eigen::Index optional_count(const py::object& obj, const char* field) {
  if (obj.is_none()) return -1;
  const auto v = obj.cast<Eigen::Index>();
  if (v < 0) throw py::value_error(std::string(field) + ": must be >= 0 (or None), got " + std::to_string(v));
  return v;
}

WelchOptions welch_options(Eigen::Index nperseg, const py::object& noverlap, const py::object& nfft,
                           const std::string& detrend) {
  WelchOptions o;
  o.nperseg = nperseg;
  o.noverlap = optional_count(noverlap, "noverlap");
  o.nfft = optional_count(nfft, "nfft");
  if (!parse_detrend(detrend.c_str(), o.detrend))
    throw py::value_error("detrend: must be 'constant', 'linear' or 'none', got '" + detrend + "'");
  return o;
}

Structure structure_arg(const std::string& s, const char* field) {
  for (Structure st : {Structure::Diagonal, Structure::Symmetric, Structure::Full})
    if (s == to_string(st)) return st;
  throw py::value_error(std::string(field) + ": must be 'diagonal', 'symmetric' or 'full', got '" + s + "'");
}

// bins x m -> (bins,) when the record was 1-D.
template <typename Mat>
py::object shaped(const Mat& m, bool one_d) {
  if (one_d) return py::cast(Eigen::Matrix<typename Mat::Scalar, Eigen::Dynamic, 1>(m.col(0)));
  return py::cast(Eigen::Matrix<typename Mat::Scalar, Eigen::Dynamic, Eigen::Dynamic>(m));
}

// A list of p x p matrices as one (count, p, p) array.
py::array_t<double> stack(const std::vector<Eigen::MatrixXd>& ms, Eigen::Index p) {
  py::array_t<double> out({static_cast<py::ssize_t>(ms.size()), static_cast<py::ssize_t>(p), static_cast<py::ssize_t>(p)});
  auto o = out.mutable_unchecked<3>();
  for (std::size_t w = 0; w < ms.size(); ++w)
    for (Eigen::Index i = 0; i < p; ++i)
      for (Eigen::Index j = 0; j < p; ++j) o(static_cast<py::ssize_t>(w), i, j) = ms[w](i, j);
  return out;
}

struct PyTransferFunction {
  TransferFunctionEstimate e;
  bool one_d = true;
};

struct PyWindowedRms {
  WindowedRms w;
  bool one_d = true;
};

PyTransferFunction estimate(const py::object& x, const py::object& y, double fs, Eigen::Index nperseg,
                            const py::object& noverlap, const py::object& nfft, const std::string& detrend) {
  const WelchOptions o = welch_options(nperseg, noverlap, nfft, detrend);
  const Record rx = to_record(x, "x"), ry = to_record(y, "y");
  PyTransferFunction r;
  r.one_d = ry.one_d;
  const auto mx = rx.m(), my = ry.m();  // numpy buffers, read without the GIL
  ConfigStatus s;
  {
    py::gil_scoped_release release;
    s = transfer_function(mx, my, fs, o, r.e);
  }
  skyreach_py::raise_if_error(s);
  return r;
}

template <typename T>
py::object one_or_list(const std::vector<T>& v, bool one_d) {
  if (one_d) return py::cast(v.front());
  return py::cast(v);
}

}  // namespace

void bind_analysis(py::module_& m) {
  // ---- spectra (spectral.hpp) ----
  const char* welch_args =
      " Samples along axis 0: x of shape (N,) or (N, m). Hann window, nperseg samples per segment (any length "
      "2..N), noverlap (None: nperseg // 2), nfft >= nperseg (None: nperseg), detrend 'constant' (default), "
      "'linear' or 'none'; one-sided density in unit^2/Hz, the segment mean of the periodograms.";
  m.def(
      "welch",
      [](const py::object& x, double fs, Eigen::Index nperseg, const py::object& noverlap, const py::object& nfft,
         const std::string& detrend) {
        const WelchOptions o = welch_options(nperseg, noverlap, nfft, detrend);
        const Record r = to_record(x, "x");
        RealSpectrum p;
        const auto mx = r.m();
        ConfigStatus s;
        {
          py::gil_scoped_release release;
          s = welch(mx, fs, o, p);
        }
        skyreach_py::raise_if_error(s);
        return py::make_tuple(p.frequencies, shaped(p.values, r.one_d));
      },
      py::arg("x"), py::arg("fs"), py::arg("nperseg"), py::arg("noverlap") = py::none(), py::arg("nfft") = py::none(),
      py::arg("detrend") = "constant",
      (std::string("(frequencies, Pxx): power spectral density, as scipy.signal.welch(x, fs, nperseg=..., axis=0).") +
       welch_args)
          .c_str());
  m.def(
      "csd",
      [](const py::object& x, const py::object& y, double fs, Eigen::Index nperseg, const py::object& noverlap,
         const py::object& nfft, const std::string& detrend) {
        const PyTransferFunction r = estimate(x, y, fs, nperseg, noverlap, nfft, detrend);
        return py::make_tuple(r.e.frequencies, shaped(r.e.cross_psd, r.one_d));
      },
      py::arg("x"), py::arg("y"), py::arg("fs"), py::arg("nperseg"), py::arg("noverlap") = py::none(),
      py::arg("nfft") = py::none(), py::arg("detrend") = "constant",
      "(frequencies, Pxy): cross spectral density E[conj(X) Y], as scipy.signal.csd(x, y, fs, nperseg=..., axis=0). "
      "y is (N,) or (N, m); x has one column (paired with every column of y) or as many as y. Options as welch().");
  m.def(
      "coherence",
      [](const py::object& x, const py::object& y, double fs, Eigen::Index nperseg, const py::object& noverlap,
         const py::object& nfft, const std::string& detrend) {
        const PyTransferFunction r = estimate(x, y, fs, nperseg, noverlap, nfft, detrend);
        return py::make_tuple(r.e.frequencies, shaped(r.e.coherence, r.one_d));
      },
      py::arg("x"), py::arg("y"), py::arg("fs"), py::arg("nperseg"), py::arg("noverlap") = py::none(),
      py::arg("nfft") = py::none(), py::arg("detrend") = "constant",
      "(frequencies, Cxy): magnitude-squared coherence |Pxy|^2 / (Pxx Pyy), as scipy.signal.coherence(x, y, fs, "
      "nperseg=..., axis=0). Shapes and options as csd().");

  py::class_<PyTransferFunction>(m, "TransferFunctionEstimate",
                                 "H1 estimate from input x to output y (Welch, Hann): response = Pxy / Pxx, "
                                 "coherence = |Pxy|^2 / (Pxx Pyy). Arrays have one row per frequency bin and, "
                                 "for a 2-D y, one column per output.")
      .def_property_readonly("frequencies", [](const PyTransferFunction& r) { return r.e.frequencies; }, "Hz.")
      .def_property_readonly("response", [](const PyTransferFunction& r) { return shaped(r.e.response, r.one_d); },
                             "H1 = Pxy / Pxx (complex; unit of y per unit of x).")
      .def_property_readonly("coherence", [](const PyTransferFunction& r) { return shaped(r.e.coherence, r.one_d); })
      .def_property_readonly("input_psd", [](const PyTransferFunction& r) { return shaped(r.e.input_psd, r.one_d); },
                             "Pxx, unit(x)^2/Hz.")
      .def_property_readonly("output_psd", [](const PyTransferFunction& r) { return shaped(r.e.output_psd, r.one_d); },
                             "Pyy, unit(y)^2/Hz.")
      .def_property_readonly("cross_psd", [](const PyTransferFunction& r) { return shaped(r.e.cross_psd, r.one_d); },
                             "Pxy = E[conj(X) Y], unit(x) unit(y)/Hz.")
      .def_property_readonly("segments", [](const PyTransferFunction& r) { return r.e.segments; },
                             "Number of segments averaged.")
      .def(
          "band",
          [](const PyTransferFunction& r, double f_lo, double f_hi) {
            PyTransferFunction out;
            out.one_d = r.one_d;
            skyreach_py::raise_if_error(in_band(r.e, f_lo, f_hi, out.e));
            return out;
          },
          py::arg("f_lo"), py::arg("f_hi"),
          "The estimate at the bins with f_lo <= f <= f_hi (ValueError if the band holds no bin).");
  m.def("transfer_function", &estimate, py::arg("x"), py::arg("y"), py::arg("fs"), py::arg("nperseg"),
        py::arg("noverlap") = py::none(), py::arg("nfft") = py::none(), py::arg("detrend") = "constant",
        "H1 transfer-function estimate from input x to output y with its coherence and spectra, from one pass "
        "over the segments (the same numbers as welch, csd and coherence). Shapes and options as csd().");
  m.def(
      "frequency_band",
      [](const Eigen::VectorXd& f, double f_lo, double f_hi) {
        BinRange b;
        skyreach_py::raise_if_error(band_bins(f, f_lo, f_hi, b));
        return py::slice(b.first, b.first + b.count, 1);
      },
      py::arg("frequencies"), py::arg("f_lo"), py::arg("f_hi"),
      "slice of the bins with f_lo <= f <= f_hi in an ascending frequency array (ValueError if there is none).");

  // ---- persistent excitation, eq. (14) (excitation.hpp) ----
  py::class_<GramWindows>(m, "ExcitationGram",
                          "Gram matrices G = integral Y^T Y dt of eq. (14) over consecutive windows, with their "
                          "singular values, condition numbers, correlation R_ij = G_ij / sqrt(G_ii G_jj) and "
                          "column angles acos|R_ij| in degrees. Per-window arrays have the window along axis 0.")
      .def_readonly("parameter_names", &GramWindows::parameter_names, "k, c, m, f (1 DOF) or K[i,j], ... (eq. 18).")
      .def_readonly("t_first", &GramWindows::t_first, "Window starts, s.")
      .def_readonly("t_last", &GramWindows::t_last, "Window ends (exclusive), s.")
      .def_property_readonly("gram", [](const GramWindows& g) { return stack(g.gram, g.singular_values.cols()); },
                             "(windows, p, p).")
      .def_readonly("singular_values", &GramWindows::singular_values, "(windows, p), descending.")
      .def_readonly("condition_number", &GramWindows::condition_number,
                    "sigma_max / sigma_min of G (inf if sigma_min = 0); mixes the columns' units.")
      .def_property_readonly("correlation",
                             [](const GramWindows& g) { return stack(g.correlation, g.singular_values.cols()); },
                             "(windows, p, p): G with unit-norm columns (NaN where a column is zero).")
      .def_readonly("correlation_singular_values", &GramWindows::correlation_singular_values)
      .def_readonly("correlation_condition_number", &GramWindows::correlation_condition_number,
                    "Unit-free: near 1 well excited, large nearly collinear.")
      .def_property_readonly("angle_deg",
                             [](const GramWindows& g) { return stack(g.angle_deg, g.singular_values.cols()); },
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
            for (std::size_t w = 0; w < g.angle_deg.size(); ++w) out(static_cast<Eigen::Index>(w)) = g.angle_deg[w](i, j);
            return out;
          },
          py::arg("a"), py::arg("b"), "Angle in degrees between the columns of parameters a and b, per window.");
  m.def(
      "excitation_gram",
      [](const py::object& d, const py::object& dd, const py::object& ms, const py::object& fr, double fs,
         double start, double window, const py::object& count, const std::string& k, const std::string& c,
         const std::string& mass, bool friction) {
        const RegressorLayout layout{structure_arg(k, "stiffness_structure"), structure_arg(c, "damping_structure"),
                                     structure_arg(mass, "mass_structure"), friction};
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

  // ---- settling and windowed rms (settling.hpp) ----
  py::class_<Settling>(m, "Settling",
                       "Settling of a signal after an event into reference +/- band, where band = atol + rtol "
                       "|reference|: settled_at is the first sample time from which every later sample is in the "
                       "band.")
      .def_readonly("reference", &Settling::reference)
      .def_readonly("band", &Settling::band, "Half-width of the band.")
      .def_readonly("settled", &Settling::settled, "False if the last sample is outside the band.")
      .def_readonly("settled_at", &Settling::settled_at, "s (absolute); NaN if not settled.")
      .def_readonly("time", &Settling::time, "settled_at - event_time, s; NaN if not settled.")
      .def_readonly("peak_deviation", &Settling::peak_deviation, "max |y - reference| from the event on.")
      .def("__repr__", [](const Settling& s) {
        return "Settling(settled=" + std::string(s.settled ? "True" : "False") + ", time=" + std::to_string(s.time) +
               ", reference=" + std::to_string(s.reference) + ", band=" + std::to_string(s.band) + ")";
      });
  m.def(
      "settling_time",
      [](const py::object& y, double fs, double event_time, const py::object& reference,
         const py::object& final_window, double atol, double rtol) {
        const Record r = to_record(y, "y");
        if (reference.is_none() == final_window.is_none())
          throw py::value_error(reference.is_none()
                                    ? "reference: give reference= (e.g. the true value) or final_window= (seconds "
                                      "at the end of the record whose mean is the reference)"
                                    : "final_window: give either reference= or final_window=, not both");
        Eigen::VectorXd ref;
        if (!reference.is_none())
          ref = per_column(reference, r.m().cols(), "reference");
        else
          skyreach_py::raise_if_error(final_value(r.m(), fs, final_window.cast<double>(), ref));
        std::vector<Settling> out;
        skyreach_py::raise_if_error(settling_time(r.m(), fs, event_time, ref, SettlingBand{atol, rtol}, out));
        return one_or_list(out, r.one_d);
      },
      py::arg("y"), py::arg("fs"), py::arg("event_time"), py::kw_only(), py::arg("reference") = py::none(),
      py::arg("final_window") = py::none(), py::arg("atol") = 0.0, py::arg("rtol") = 0.0,
      "Settling time of y (N,) or (N, m) after event_time: a Settling, or a list of one per column. The "
      "reference is given (a number or one per column) or the mean of the last final_window seconds.");
  m.def(
      "final_value",
      [](const py::object& y, double fs, double final_window) {
        const Record r = to_record(y, "y");
        Eigen::VectorXd out;
        skyreach_py::raise_if_error(final_value(r.m(), fs, final_window, out));
        return r.one_d ? py::cast(out(0)) : py::cast(out);
      },
      py::arg("y"), py::arg("fs"), py::arg("final_window"),
      "Mean of y over its last final_window seconds (a float, or one per column).");

  py::class_<PyWindowedRms>(m, "WindowedRms", "Rms over windows [t_first, t_last).")
      .def_property_readonly("t_first", [](const PyWindowedRms& w) { return w.w.t_first; }, "s.")
      .def_property_readonly("t_last", [](const PyWindowedRms& w) { return w.w.t_last; }, "s.")
      .def_property_readonly("rms", [](const PyWindowedRms& w) { return shaped(w.w.rms, w.one_d); },
                             "(windows,) or (windows, m).");
  m.def(
      "windowed_rms",
      [](const py::object& x, double fs, double window, const py::object& reference, double start,
         const py::object& step, const py::object& count) {
        const Record r = to_record(x, "x");
        const Eigen::Index n = optional_count(count, "count");
        if (n == 0) throw py::value_error("count: must be >= 1 (or None for every window that fits)");
        Eigen::MatrixXd err = r.m();
        if (!reference.is_none()) {
          const Record ref = to_record(reference, "reference");
          if (ref.rows != r.rows || ref.cols != r.cols) throw py::value_error("reference: must have the shape of x");
          skyreach_py::raise_if_error(check_record_finite(ref.m(), "reference"));
          err -= ref.m();
        }
        PyWindowedRms w;
        w.one_d = r.one_d;
        const double dt = step.is_none() ? window : step.cast<double>();
        ConfigStatus s;
        {
          py::gil_scoped_release release;
          s = windowed_rms(err, fs, start, window, dt, n, w.w);
        }
        skyreach_py::raise_if_error(s);
        return w;
      },
      py::arg("x"), py::arg("fs"), py::arg("window"), py::kw_only(), py::arg("reference") = py::none(),
      py::arg("start") = 0.0, py::arg("step") = py::none(), py::arg("count") = py::none(),
      "Rms of x - reference (reference None: of x) over windows [start + i step, start + i step + window) "
      "(step None: window, i.e. back to back; count None: every window that fits).");

  py::class_<RmsSettling>(m, "RmsSettling",
                          "When the windowed rms falls below a level for good: settled_at is the end of the first "
                          "window from which every window's rms is <= level.")
      .def_readonly("level", &RmsSettling::level)
      .def_readonly("settled", &RmsSettling::settled, "False if the last window's rms is above the level.")
      .def_readonly("settled_at", &RmsSettling::settled_at, "s (absolute, a window end); NaN if not settled.")
      .def_readonly("time", &RmsSettling::time, "settled_at - event_time, s (>= window); NaN if not settled.")
      .def_readonly("final_rms", &RmsSettling::final_rms, "Rms of the last window.")
      .def("__repr__", [](const RmsSettling& s) {
        return "RmsSettling(settled=" + std::string(s.settled ? "True" : "False") + ", time=" + std::to_string(s.time) +
               ", level=" + std::to_string(s.level) + ", final_rms=" + std::to_string(s.final_rms) + ")";
      });
  m.def(
      "rms_settling_time",
      [](const py::object& x, double fs, double event_time, double window, const py::object& level,
         const py::object& reference, const py::object& step) {
        const Record r = to_record(x, "x");
        Eigen::MatrixXd err = r.m();
        if (!reference.is_none()) {
          const Record ref = to_record(reference, "reference");
          if (ref.rows != r.rows || ref.cols != r.cols) throw py::value_error("reference: must have the shape of x");
          skyreach_py::raise_if_error(check_record_finite(ref.m(), "reference"));
          err -= ref.m();
        }
        const Eigen::VectorXd lv = per_column(level, r.m().cols(), "level");
        const double dt = step.is_none() ? window : step.cast<double>();
        std::vector<RmsSettling> out;
        ConfigStatus s;
        {
          py::gil_scoped_release release;
          s = rms_settling_time(err, fs, event_time, window, dt, lv, out);
        }
        skyreach_py::raise_if_error(s);
        return one_or_list(out, r.one_d);
      },
      py::arg("x"), py::arg("fs"), py::arg("event_time"), py::arg("window"), py::arg("level"), py::kw_only(),
      py::arg("reference") = py::none(), py::arg("step") = py::none(),
      "When the rms of x - reference over windows [event_time + i step, ... + window) falls to <= level and "
      "stays there (step None: window): an RmsSettling, or a list of one per column.");

  // ---- tones (tone.hpp: the simulator's phasor fit) ----
  auto tone_record = [](const py::object& x, double fs, double t_first, double t_last) {
    Record r = to_record(x, "x");
    if (!r.one_d) throw py::value_error("x: expected a 1-D array (samples,)");
    skyreach_py::raise_if_error(check_sample_rate(fs));
    skyreach_py::raise_if_error(check_record_finite(r.m(), "x"));
    skyreach_py::raise_if_error(check_window(t_first, t_last, fs, r.m().rows(), "t_last", 3));
    return r;
  };
  m.def(
      "phasor",
      [tone_record](const py::object& x, double fs, double f_hz, double t_first, double t_last) {
        const Record r = tone_record(x, fs, t_first, t_last);
        const SampleRange rows = rows_of(t_first, t_last, fs);
        return analysis::phasor(r.m(), 0, f_hz, fs, rows.first, rows.last);
      },
      py::arg("x"), py::arg("fs"), py::arg("f_hz"), py::arg("t_first"), py::arg("t_last"),
      "Least-squares complex amplitude X of the f_hz tone in x over [t_first, t_last): x_k ~ Re(X e^{j 2 pi f "
      "k / fs}) (phase referred to t = 0).");
  m.def(
      "tone_amplitude",
      [tone_record](const py::object& x, double fs, double f_hz, double t_first, double t_last) {
        const Record r = tone_record(x, fs, t_first, t_last);
        return analysis::tone_amplitude(r.m(), 0, f_hz, fs, t_first, t_last);
      },
      py::arg("x"), py::arg("fs"), py::arg("f_hz"), py::arg("t_first"), py::arg("t_last"),
      "|phasor(x, fs, f_hz, t_first, t_last)|: the amplitude of the f_hz tone over the window.");
}
