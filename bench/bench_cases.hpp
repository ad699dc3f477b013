// The benchmark cases: three plant/controller families, each in double and float, fixed and
// dynamic sizes, and the measurement streams they are driven with.
//
// Every stream is a closed-loop record of the simulator (sim::run), not a made-up signal: the gap
// sensor and geophone readings after anti-aliasing and ADC (measured_relative_displacement,
// measured_velocity), 25 s at 10 kHz, engaged at 5 s, so the stream contains the passive platform,
// the engage transient and the converging controller.
//
//   sdof       the paper-10hz scenario itself (SimulationConfig::paper_10hz()): 1 DOF, 4 parameters
//   3dof_diag  three uncoupled paper-like platforms (12, 10, 14 Hz; m 1, 0.8, 1.2 kg) under the
//              same 10 Hz base motion weighted (1, 0.6, -0.4) per DOF; diagonal K, C, M, F blocks,
//              12 parameters
//   6dof_sym   a coupled 6-DOF platform (symmetric M, C, K with nearest-neighbour couplings, six
//              actuators) under the base motion weighted per DOF; symmetric K, C, M blocks plus
//              friction, parameter_count(6, Symmetric, Symmetric, Symmetric, true) = 69 parameters;
//              the damping block adapts 10x faster than the paper's SDOF gain, as in the coupled-3dof
//              scenario
//
// The multi-DOF records come from the same simulator, sensors, converters, delay and controller
// gains as paper-10hz, run on the n-DOF plant with the controller configuration being timed, so
// each DOF's stream is what that controller sees in closed loop.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <skyreach/controller.hpp>

namespace skyreach_bench {

using skyreach::Dynamic;

enum class Family { Sdof, Dof3Diagonal, Dof6Symmetric };

struct FamilySpec {
  Family family;
  const char* name;
  int n;
  skyreach::RegressorLayout layout;
  double block_gains[4];  // P diagonal per block K, C, M, F (eq. 12)
};

inline const FamilySpec& family_spec(Family f) {
  using skyreach::Structure;
  static const FamilySpec specs[] = {
      {Family::Sdof,
       "sdof",
       1,
       {Structure::Diagonal, Structure::Diagonal, Structure::Diagonal, true},
       {1e14, 1e10, 3e8, 1e3}},
      {Family::Dof3Diagonal,
       "3dof_diag",
       3,
       {Structure::Diagonal, Structure::Diagonal, Structure::Diagonal, true},
       {1e14, 1e10, 3e8, 1e3}},
      {Family::Dof6Symmetric,
       "6dof_sym",
       6,
       {Structure::Symmetric, Structure::Symmetric, Structure::Symmetric, true},
       {1e14, 1e11, 3e8, 1e3}},
  };
  return specs[static_cast<int>(f)];
}

inline constexpr int parameters_6dof_sym = skyreach::parameter_count(
    6, skyreach::Structure::Symmetric, skyreach::Structure::Symmetric, skyreach::Structure::Symmetric, true);
static_assert(parameters_6dof_sym == 69, "6 DOF, symmetric K, C, M, friction: 21 + 21 + 21 + 6");

// The paper's controller settings (ControllerConfig::paper) for the family's n and layout, with the
// family's block gains on the diagonal of P.
template <int N, int R, int P>
skyreach::ControllerConfig<N, R, P> controller_config(const FamilySpec& f) {
  auto c = skyreach::ControllerConfig<N, R, P>::paper(f.n, f.layout);
  skyreach::Vector<double, P> diagonal;
  skyreach::fit_size(diagonal, f.layout.parameter_count(f.n), 1);
  skyreach::block_gains(f.n, f.layout, f.block_gains, diagonal);
  c.P.setZero();
  c.P.diagonal() = diagonal;
  return c;
}

// A recorded measurement stream, samples x n, row-major (one sample's n values contiguous), in the
// scalar the controller takes.
template <typename Scalar>
struct Stream {
  Eigen::Index n = 0, samples = 0, engage = -1;
  std::vector<Scalar> gap, geophone;  // samples * n
  const Scalar* gap_at(Eigen::Index k) const { return gap.data() + k * n; }
  const Scalar* geophone_at(Eigen::Index k) const { return geophone.data() + k * n; }
};

// A closed-loop record of the simulator (see the header comment): what the controllers are fed, the
// outputs of the controller that ran in the loop, and how healthy the loop was.
struct Recording {
  Family family{};
  Eigen::MatrixXd gap, geophone;  // samples x n: measured_relative_displacement, measured_velocity
  Eigen::MatrixXd control;        // samples x r: the loop's controller outputs
  Eigen::Index engage = -1;       // first engaged sample
  double sample_rate_hz = 0.0;
  double wall_s = 0.0;  // sim::run wall time
  long engaged = 0, saturated = 0, faults = 0;
};

// Runs sim::run for the family (bench_simulation.cpp); false with a message on stderr if refused.
bool record(Family f, Recording& out, double duration_s = 25.0);

template <typename Scalar>
Stream<Scalar> stream_of(const Recording& rec) {
  Stream<Scalar> s;
  s.n = rec.gap.cols();
  s.samples = rec.gap.rows();
  s.engage = rec.engage;
  s.gap.resize(static_cast<std::size_t>(s.n * s.samples));
  s.geophone.resize(s.gap.size());
  for (Eigen::Index k = 0; k < s.samples; ++k)
    for (Eigen::Index i = 0; i < s.n; ++i) {
      s.gap[static_cast<std::size_t>(k * s.n + i)] = static_cast<Scalar>(rec.gap(k, i));
      s.geophone[static_cast<std::size_t>(k * s.n + i)] = static_cast<Scalar>(rec.geophone(k, i));
    }
  return s;
}

// One timed case: a controller type and where its stream comes from.
struct CaseInfo {
  const char* name;
  Family family;
  const char* scalar;  // "double" or "float"
  bool fixed;          // fixed sizes, or skyreach::Dynamic
};

template <typename T>
struct Tag {
  using type = T;
};

// Calls f(Tag<ControllerType>{}, info) for every case of family F, in the report's order.
template <Family F, typename Fn>
void for_each_case_in(Fn&& f) {
  using skyreach::Controller;
  if constexpr (F == Family::Sdof) {
    f(Tag<Controller<double, 1, 1, 4>>{}, CaseInfo{"sdof_double_fixed", F, "double", true});
    f(Tag<Controller<double, Dynamic, Dynamic, Dynamic>>{}, CaseInfo{"sdof_double_dynamic", F, "double", false});
    f(Tag<Controller<float, 1, 1, 4>>{}, CaseInfo{"sdof_float_fixed", F, "float", true});
    f(Tag<Controller<float, Dynamic, Dynamic, Dynamic>>{}, CaseInfo{"sdof_float_dynamic", F, "float", false});
  } else if constexpr (F == Family::Dof3Diagonal) {
    f(Tag<Controller<double, 3, 3, 12>>{}, CaseInfo{"3dof_diag_double_fixed", F, "double", true});
    f(Tag<Controller<double, Dynamic, Dynamic, Dynamic>>{}, CaseInfo{"3dof_diag_double_dynamic", F, "double", false});
    f(Tag<Controller<float, 3, 3, 12>>{}, CaseInfo{"3dof_diag_float_fixed", F, "float", true});
    f(Tag<Controller<float, Dynamic, Dynamic, Dynamic>>{}, CaseInfo{"3dof_diag_float_dynamic", F, "float", false});
  } else {
    constexpr int P6 = parameters_6dof_sym;
    f(Tag<Controller<double, 6, 6, P6>>{}, CaseInfo{"6dof_sym_double_fixed", F, "double", true});
    f(Tag<Controller<double, Dynamic, Dynamic, Dynamic>>{}, CaseInfo{"6dof_sym_double_dynamic", F, "double", false});
    f(Tag<Controller<float, 6, 6, P6>>{}, CaseInfo{"6dof_sym_float_fixed", F, "float", true});
    f(Tag<Controller<float, Dynamic, Dynamic, Dynamic>>{}, CaseInfo{"6dof_sym_float_dynamic", F, "float", false});
  }
}

// Traits of a Controller<Scalar, NDof, NAct, NPar> type.
template <typename Ctl>
struct ControllerTraits;
template <typename S, int N, int R, int P>
struct ControllerTraits<skyreach::Controller<S, N, R, P>> {
  using Scalar = S;
  static constexpr int dofs = N, actuators = R, parameters = P;
  using Config = skyreach::ControllerConfig<N, R, P>;
};

// A configured controller of the case's type for its family (heap-held: the 6-DOF fixed-size ones
// carry a 69 x 69 P).
template <typename Ctl>
std::unique_ptr<Ctl> make_controller(const CaseInfo& info) {
  using Tr = ControllerTraits<Ctl>;
  auto ctl = std::make_unique<Ctl>();
  const auto cfg = std::make_unique<typename Tr::Config>(
      controller_config<Tr::dofs, Tr::actuators, Tr::parameters>(family_spec(info.family)));
  const skyreach::ConfigStatus s = ctl->configure(*cfg);
  if (!s) {
    std::fprintf(stderr, "%s: configure refused: %s: %s\n", info.name, s.field, s.message);
    return nullptr;
  }
  return ctl;
}

// step() on sample k of a stream, through maps of the stream's storage (no copy).
template <typename Ctl>
inline skyreach::StepStatus step_at(Ctl& ctl, const Stream<typename ControllerTraits<Ctl>::Scalar>& s,
                                    Eigen::Index k) noexcept {
  using Tr = ControllerTraits<Ctl>;
  using Vec = skyreach::Vector<typename Tr::Scalar, Tr::dofs>;
  return ctl.step(Eigen::Map<const Vec>(s.gap_at(k), s.n), Eigen::Map<const Vec>(s.geophone_at(k), s.n));
}

}  // namespace skyreach_bench
