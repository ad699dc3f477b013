// Time windows of a sampled record. Row k of a record is the sample at t_k = k / fs (the simulator's
// convention, README "Output arrays"). The window [t_first, t_last) holds the rows k with
// t_first <= t_k < t_last, i.e. k from ceil(t_first fs) to ceil(t_last fs) - 1 (with a 1e-9-sample
// tolerance for times that are whole samples up to rounding).
// Consecutive windows [t0 + iW, t0 + (i+1)W) therefore share no sample and leave none out.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "../sample_count.hpp"
#include "../status.hpp"

namespace skyreach::analysis {

// The first row at or after time t, formed in double (sample_count.hpp): -1 for a time before the
// record, NaN or -inf; kBeyondAnyRecord for a row past any record or +inf. Callers compare the result
// with 0 and the record's length, so neither ever wraps.
constexpr Eigen::Index kBeyondAnyRecord = Eigen::Index(1) << 53;
inline Eigen::Index row_at_or_after(double t, double fs) {
  const double k = first_sample_at_or_after(t, fs, 1e-9);
  if (!(k >= 0.0)) return -1;
  Eigen::Index out = kBeyondAnyRecord;
  to_index(k, static_cast<double>(kBeyondAnyRecord), out);
  return out;
}

// Windows of `length` s stepped by `step` s that a record of `rows` samples can hold, bounded so
// that a step below the double spacing of the times cannot loop forever: at most one window per
// sample of the record (0 when there is no room).
inline double window_capacity(double length, double step, double fs, Eigen::Index rows) {
  const double span = static_cast<double>(rows) / fs - length;
  return span < 0.0 ? 0.0 : std::floor(span / step) + 1.0;
}

// Rows [first, last) of a time window.
struct SampleRange {
  Eigen::Index first = 0;
  Eigen::Index last = 0;
  Eigen::Index size() const { return last - first; }
};

inline SampleRange rows_of(double t_first, double t_last, double fs) {
  return {row_at_or_after(t_first, fs), row_at_or_after(t_last, fs)};
}

// Sample rate: finite and > 0.
inline ConfigStatus check_sample_rate(double fs, const char* field = "fs") {
  if (!std::isfinite(fs) || !(fs > 0.0))
    return ConfigStatus::error(std::isfinite(fs) ? ConfigCode::NotPositive : ConfigCode::NotFinite, field,
                               "the sample rate must be a finite number > 0 Hz, got %g", fs);
  return ConfigStatus::success();
}

// [t_first, t_last) must be finite, ordered, hold at least min_rows rows, and lie inside a record of
// `rows` samples (t = 0 to rows / fs). `field` names the argument that set the window.
inline ConfigStatus check_window(double t_first, double t_last, double fs, Eigen::Index rows, const char* field,
                                 Eigen::Index min_rows = 1) {
  if (!std::isfinite(t_first) || !std::isfinite(t_last))
    return ConfigStatus::error(ConfigCode::NotFinite, field, "the window [%g, %g) s must have finite ends", t_first,
                               t_last);
  const SampleRange r = rows_of(t_first, t_last, fs);
  const double end = static_cast<double>(rows) / fs;
  if (r.first < 0 || r.last > rows)
    return ConfigStatus::error(ConfigCode::InvalidRange, field,
                               "the window [%g, %g) s is outside the record [0, %g) s (%d samples at %g Hz)", t_first,
                               t_last, end, static_cast<int>(rows), fs);
  if (r.size() < min_rows)
    return ConfigStatus::error(ConfigCode::InvalidRange, field,
                               "the window [%g, %g) s holds %d samples at %g Hz; it needs at least %d", t_first, t_last,
                               static_cast<int>(r.size()), fs, static_cast<int>(min_rows));
  return ConfigStatus::success();
}

// Every entry of a record is finite; the error names the row and column.
template <typename Derived>
ConfigStatus check_record_finite(const Eigen::DenseBase<Derived>& x, const char* field) {
  for (Eigen::Index j = 0; j < x.cols(); ++j)
    for (Eigen::Index k = 0; k < x.rows(); ++k) {
      const double v = static_cast<double>(x.derived().coeff(k, j));
      if (!std::isfinite(v))
        return ConfigStatus::error(ConfigCode::NotFinite, field,
                                   "sample %d of column %d is %g; every sample must be finite", static_cast<int>(k),
                                   static_cast<int>(j), v);
    }
  return ConfigStatus::success();
}

}  // namespace skyreach::analysis
