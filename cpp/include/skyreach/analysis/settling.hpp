// Convergence after an event (e.g. the controller engaging at t_e): settling of a signal into a band
// about a reference, the root-mean-square over moving windows, and the time the windowed rms needs
// to fall below a level for good. Rows of a record are samples at t_k = k / fs (time_window.hpp);
// every result is quantised to the sample period (settling) or the window step (rms).
//
// Settling time (per column y of an N x m record):
//   band        h = absolute + relative |y_ref|  (h > 0; as numpy.isclose's atol + rtol |b|).
//   reference   y_ref given (e.g. the true parameter), or final_value(): the mean of y over the last
//               `final_window` seconds of the record, [t_N - final_window, t_N) with t_N = N / fs.
//   settled_at  t_k* for the smallest row k* >= k_e = first row at or after t_e such that
//               |y_j - y_ref| <= h for EVERY row j >= k*, to the end of the record. If y is inside the
//               band from k_e on, settled_at = t_{k_e}. If the last sample is outside the band the
//               signal has not settled: settled = false, settled_at = time = NaN.
//   time        settled_at - t_e: the settling time after the event.
//   peak        max_{j >= k_e} |y_j - y_ref|: the largest excursion after the event.
//
// Windowed rms (per column): window i covers [start + i step, start + i step + window) (rows as in
// time_window.hpp) and rms_i = sqrt(mean of x_k^2 over its rows). Pass x - x_ref for the rms of an
// error such as the tracking error v - v_target.
//
// Rms settling time (per column): windows W_i = [t_e + i step, t_e + i step + window) for every i whose
// window lies in the record; settled_at = the END of the first window W_i* with rms_j <= level for
// every j >= i* (it stays below to the end of the record); time = settled_at - t_e (>= window). Not
// settled (NaN) if the last window's rms is above the level.
#pragma once

#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "../status.hpp"
#include "time_window.hpp"

namespace skyreach::analysis {

struct SettlingBand {
  double absolute = 0.0;  // in the unit of y
  double relative = 0.0;  // times |y_ref|
};

struct Settling {
  double reference = 0.0;  // y_ref
  double band = 0.0;       // h, the half-width used
  bool settled = false;    // the record ends inside the band
  double settled_at = std::numeric_limits<double>::quiet_NaN();  // s, absolute
  double time = std::numeric_limits<double>::quiet_NaN();        // s after the event
  double peak_deviation = 0.0;                                    // max |y - y_ref| after the event
};

struct WindowedRms {
  Eigen::VectorXd t_first, t_last;  // window bounds, s
  Eigen::MatrixXd rms;              // windows x m
};

struct RmsSettling {
  double level = 0.0;      // the rms level
  bool settled = false;    // the last window's rms is <= level
  double settled_at = std::numeric_limits<double>::quiet_NaN();  // s, end of the first window of the final run
  double time = std::numeric_limits<double>::quiet_NaN();        // s after the event
  double final_rms = 0.0;  // rms of the last window
};

namespace detail {

inline ConfigStatus check_signal_record(const Eigen::Ref<const Eigen::MatrixXd>& y, const char* field) {
  if (y.rows() == 0 || y.cols() == 0)
    return ConfigStatus::error(ConfigCode::SizeMismatch, field, "the record is empty (%d samples x %d columns)",
                               static_cast<int>(y.rows()), static_cast<int>(y.cols()));
  return check_record_finite(y, field);
}

inline ConfigStatus check_event(double t_e, double fs, Eigen::Index rows, const char* field) {
  const Eigen::Index k = std::isfinite(t_e) ? row_at_or_after(t_e, fs) : -1;
  if (!std::isfinite(t_e) || k < 0 || k >= rows)
    return ConfigStatus::error(std::isfinite(t_e) ? ConfigCode::InvalidRange : ConfigCode::NotFinite, field,
                               "the event time must lie inside the record [0, %g) s, got %g",
                               static_cast<double>(rows) / fs, t_e);
  return ConfigStatus::success();
}

inline ConfigStatus check_duration(double v, const char* field) {
  if (!std::isfinite(v) || !(v > 0.0))
    return ConfigStatus::error(std::isfinite(v) ? ConfigCode::NotPositive : ConfigCode::NotFinite, field,
                               "must be a finite number > 0 s, got %g", v);
  return ConfigStatus::success();
}

inline double rms_of(const Eigen::Ref<const Eigen::MatrixXd>& x, Eigen::Index col, SampleRange r) {
  return std::sqrt(x.col(col).segment(r.first, r.size()).squaredNorm() / static_cast<double>(r.size()));
}

}  // namespace detail

// Mean of each column over the last `final_window` seconds: the final value y_ref of a settling signal.
inline ConfigStatus final_value(const Eigen::Ref<const Eigen::MatrixXd>& y, double fs, double final_window,
                                Eigen::VectorXd& out) {
  ConfigStatus s = check_sample_rate(fs);
  if (!s) return s;
  if (!(s = detail::check_signal_record(y, "y"))) return s;
  if (!(s = detail::check_duration(final_window, "final_window"))) return s;
  const double end = static_cast<double>(y.rows()) / fs;
  if (!(s = check_window(end - final_window, end, fs, y.rows(), "final_window"))) return s;
  const SampleRange r = rows_of(end - final_window, end, fs);
  out = y.middleRows(r.first, r.size()).colwise().mean().transpose();
  return s;
}

// Settling of every column of y after t_e into reference(j) +/- (band.absolute + band.relative |reference(j)|).
inline ConfigStatus settling_time(const Eigen::Ref<const Eigen::MatrixXd>& y, double fs, double event_time,
                                  const Eigen::Ref<const Eigen::VectorXd>& reference, const SettlingBand& band,
                                  std::vector<Settling>& out) {
  ConfigStatus s = check_sample_rate(fs);
  if (!s) return s;
  if (!(s = detail::check_signal_record(y, "y"))) return s;
  if (!(s = detail::check_event(event_time, fs, y.rows(), "event_time"))) return s;
  if (reference.size() != y.cols())
    return ConfigStatus::error(ConfigCode::SizeMismatch, "reference", "needs one value per column of y (%d), got %d",
                               static_cast<int>(y.cols()), static_cast<int>(reference.size()));
  if (!(s = check_record_finite(reference, "reference"))) return s;
  if (!std::isfinite(band.absolute) || band.absolute < 0.0)
    return ConfigStatus::error(ConfigCode::InvalidRange, "atol", "must be a finite number >= 0, got %g", band.absolute);
  if (!std::isfinite(band.relative) || band.relative < 0.0)
    return ConfigStatus::error(ConfigCode::InvalidRange, "rtol", "must be a finite number >= 0, got %g", band.relative);
  const Eigen::Index ke = row_at_or_after(event_time, fs), N = y.rows();
  out.assign(static_cast<std::size_t>(y.cols()), Settling{});
  for (Eigen::Index j = 0; j < y.cols(); ++j) {
    Settling& r = out[static_cast<std::size_t>(j)];
    r.reference = reference(j);
    r.band = band.absolute + band.relative * std::abs(reference(j));
    if (!(r.band > 0.0))
      return ConfigStatus::error(ConfigCode::NotPositive, "atol",
                                 "the band atol + rtol |reference| is 0 for column %d (reference %g); give atol > 0 "
                                 "or rtol > 0 with a non-zero reference",
                                 static_cast<int>(j), reference(j));
    Eigen::Index last_out = -1;  // last row >= ke outside the band
    for (Eigen::Index k = ke; k < N; ++k) {
      const double dev = std::abs(y(k, j) - r.reference);
      r.peak_deviation = std::fmax(r.peak_deviation, dev);
      if (dev > r.band) last_out = k;
    }
    r.settled = last_out < N - 1;
    if (r.settled) {
      const Eigen::Index k_star = last_out < 0 ? ke : last_out + 1;
      r.settled_at = static_cast<double>(k_star) / fs;
      r.time = r.settled_at - event_time;
    }
  }
  return s;
}

// Rms of every column over windows [start + i step, start + i step + window), i < count (count <= 0: every
// window that fits in the record).
inline ConfigStatus windowed_rms(const Eigen::Ref<const Eigen::MatrixXd>& x, double fs, double start, double window,
                                 double step, Eigen::Index count, WindowedRms& out) {
  ConfigStatus s = check_sample_rate(fs);
  if (!s) return s;
  if (!(s = detail::check_signal_record(x, "x"))) return s;
  if (!(s = detail::check_duration(window, "window"))) return s;
  if (!(s = detail::check_duration(step, "step"))) return s;
  if (!(s = detail::check_event(start, fs, x.rows(), "start"))) return s;
  const Eigen::Index N = x.rows();
  if (count <= 0 && window_capacity(window, step, fs, N) > static_cast<double>(N))
    return ConfigStatus::error(ConfigCode::InvalidRange, "step",
                               "a step of %g s at %g Hz is below one sample: it would make more windows than the "
                               "record has samples (%d); use step >= 1/fs = %g s",
                               step, fs, static_cast<int>(N), 1.0 / fs);
  if (count <= 0) {
    count = 0;
    while (row_at_or_after(start + static_cast<double>(count) * step + window, fs) <= N) ++count;
    if (count == 0)
      return ConfigStatus::error(ConfigCode::InvalidRange, "window",
                                 "a %g s window from %g s does not fit in the record [0, %g) s", window, start,
                                 static_cast<double>(N) / fs);
  }
  {  // the last window first: a count far beyond the record is refused before anything is sized by it
    const double a = start + static_cast<double>(count - 1) * step;
    if (!(s = check_window(a, a + window, fs, N, "count"))) return s;
  }
  out.t_first.resize(count);
  out.t_last.resize(count);
  out.rms.resize(count, x.cols());
  for (Eigen::Index i = 0; i < count; ++i) {
    const double a = start + static_cast<double>(i) * step, b = a + window;
    if (!(s = check_window(a, b, fs, N, "count"))) return s;
    out.t_first(i) = a;
    out.t_last(i) = b;
    const SampleRange r = rows_of(a, b, fs);
    for (Eigen::Index j = 0; j < x.cols(); ++j) out.rms(i, j) = detail::rms_of(x, j, r);
  }
  return s;
}

// The time after t_e at which the windowed rms of each column falls below level(j) and stays there.
inline ConfigStatus rms_settling_time(const Eigen::Ref<const Eigen::MatrixXd>& x, double fs, double event_time,
                                      double window, double step, const Eigen::Ref<const Eigen::VectorXd>& level,
                                      std::vector<RmsSettling>& out) {
  if (level.size() != x.cols())
    return ConfigStatus::error(ConfigCode::SizeMismatch, "level", "needs one value per column of x (%d), got %d",
                               static_cast<int>(x.cols()), static_cast<int>(level.size()));
  for (Eigen::Index j = 0; j < level.size(); ++j)
    if (!std::isfinite(level(j)) || !(level(j) > 0.0))
      return ConfigStatus::error(ConfigCode::NotPositive, "level", "must be a finite number > 0, got %g for column %d",
                                 level(j), static_cast<int>(j));
  ConfigStatus s = check_sample_rate(fs);
  if (!s) return s;
  if (!(s = detail::check_event(event_time, fs, x.rows(), "event_time"))) return s;
  WindowedRms w;
  if (!(s = windowed_rms(x, fs, event_time, window, step, 0, w))) return s;
  out.assign(static_cast<std::size_t>(x.cols()), RmsSettling{});
  const Eigen::Index W = w.rms.rows();
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    RmsSettling& r = out[static_cast<std::size_t>(j)];
    r.level = level(j);
    r.final_rms = w.rms(W - 1, j);
    Eigen::Index i = W;  // first window of the final run at or below the level
    while (i > 0 && w.rms(i - 1, j) <= level(j)) --i;
    r.settled = i < W;
    if (r.settled) {
      r.settled_at = w.t_last(i);
      r.time = r.settled_at - event_time;
    }
  }
  return s;
}

}  // namespace skyreach::analysis
