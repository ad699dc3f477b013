// Size and scalar vocabulary shared by every skyreach header.
//
// Sizes are template parameters (as in ruckig): a fixed size gives fixed-size Eigen storage for
// real-time and embedded targets; skyreach::Dynamic gives heap storage that is sized once, when the
// object is configured, and never resized on the real-time path.
#pragma once

#include <Eigen/Core>

namespace skyreach {

inline constexpr int Dynamic = Eigen::Dynamic;

inline constexpr double pi = 3.14159265358979323846;

// Fault paths of step(): kept out of line so that the per-sample path stays small and inlined.
#if defined(__GNUC__) || defined(__clang__)
#define SKYREACH_COLD __attribute__((cold, noinline))
#else
#define SKYREACH_COLD
#endif

// The per-sample body of a controller's step(), inlined into the thin step() that counts its
// status: as an out-of-line call it costs the Dynamic-size step register spills on every sample
// (bench/callgrind_counts.py shows it).
#if defined(__GNUC__) || defined(__clang__)
#define SKYREACH_ALWAYS_INLINE __attribute__((always_inline)) inline
#elif defined(_MSC_VER)
#define SKYREACH_ALWAYS_INLINE __forceinline
#else
#define SKYREACH_ALWAYS_INLINE inline
#endif

template <typename Scalar, int Rows>
using Vector = Eigen::Matrix<Scalar, Rows, 1>;

template <typename Scalar, int Rows, int Cols>
using Matrix = Eigen::Matrix<Scalar, Rows, Cols>;

// Resize a dynamic object at configuration time; for a fixed size, check the size instead.
template <typename Derived>
bool fit_size(Eigen::PlainObjectBase<Derived>& m, Eigen::Index rows, Eigen::Index cols) {
  constexpr int R = Derived::RowsAtCompileTime;
  constexpr int C = Derived::ColsAtCompileTime;
  if ((R != Dynamic && R != rows) || (C != Dynamic && C != cols)) return false;
  m.resize(rows, cols);
  return true;
}

}  // namespace skyreach
