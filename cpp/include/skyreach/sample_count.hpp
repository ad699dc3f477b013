// Sample counts and indices computed from user numbers (a duration times a rate, a time in a
// record). They are formed and checked in floating point before any cast: casting a NaN, an inf or
// a value beyond the integer range is undefined behaviour, and in practice a count that wraps to a
// huge or negative size and crashes the allocation or the loop after it.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace skyreach {

// The first sample k with t_k = k / fs >= t, as a double: ceil(t fs - tolerance), where the
// tolerance (in samples) absorbs the rounding of times that are whole samples. NaN or +/-inf for
// non-finite t fs.
inline double first_sample_at_or_after(double t, double fs, double tolerance) { return std::ceil(t * fs - tolerance); }

// x as an index when 0 <= x <= max (max itself at most 2^53, exact in a double); false (and `out`
// untouched) for NaN, inf, negative or larger values.
inline bool to_index(double x, double max, Eigen::Index& out) {
  if (!(x >= 0.0 && x <= max)) return false;
  out = static_cast<Eigen::Index>(x);
  return true;
}

// x clamped to [0, max] and cast; NaN gives 0. For indices that are clamped to a record by design.
inline Eigen::Index clamped_index(double x, Eigen::Index max) {
  const double m = static_cast<double>(max);
  if (!(x > 0.0)) return 0;
  return x >= m ? max : static_cast<Eigen::Index>(x);
}

}  // namespace skyreach
