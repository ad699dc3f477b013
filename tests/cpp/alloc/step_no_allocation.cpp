// Proves that Controller::step() and ModelReferenceController::step() make no heap allocation, for
// fixed and dynamic sizes, double and float, SDOF to 6-DOF symmetric with a full adaptation gain (and
// with adaptation off, and with every robust adaptation option on): a malloc/operator-new hook counts
// every allocation of this thread while armed (as Drake's LimitMalloc does). One translation unit:
// split in three, the same cases cost 50 % more compile time (each part re-instantiates the shared
// harness), which a 2-core CI pays in full. The _debug variant of
// this test also defines EIGEN_RUNTIME_NO_MALLOC, so any Eigen allocation asserts (on its dynamic-size
// and SDOF cases: see SKYREACH_ALLOC_FIXED_MULTI_DOF).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>

#include <type_traits>

#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>

#include "check.hpp"
#include "controller_fixtures.hpp"
#include "malloc_counter.hpp"

using namespace skyreach;
using skyreach_test::InputStream;
using skyreach_test::make_config;

namespace {

// The events of every run, placed early so that a short run reaches every branch of step():
// disengaged samples, engage (seat), engaged Ok samples, an input fault on each channel, disengage
// and re-engage, then a geophone spike that saturates the output. (The stream's own faults, at
// samples 30000-70000 and a spike at 90000 of every 100003/200011, recur in the long Release run.)
constexpr long kEngage = 1000, kBaseNan = 2000, kDisplacementNan = 3000, kGeophoneInf = 4000;
constexpr long kDisengage = 5000, kReengage = 6000, kSpike = 7000;
// The sensor faults, for the configurations that detect them (robust(): sensor_faults.hpp): a
// clipped gap reading, a frozen geophone, a geophone spike, a flat (disconnected) geophone.
constexpr long kClip = 8000, kFreeze = 8500, kSensorSpike = 9000, kDisconnect = 9500, kFaultsEnd = 10200;
#if defined(SKYREACH_TEST_DEBUG_VARIANT)
// -O0 with asserts is 20-50x slower than Release (a 6-DOF full-P call takes ~0.3 ms) and CI runs on
// a loaded 2-core machine: the debug variant makes the calls that reach every branch, plus the
// model-reference loop's ~0.65 s of saturation after the spike and a stretch of Ok samples after it.
constexpr long kCalls = 20000;
#else
constexpr long kCalls = 1000000;
#endif

// The debug variant proves the paths where Eigen could allocate: every dynamic-size case, and the
// fixed SDOF ones. Fixed-size multi-DOF objects and their temporaries live on the stack by
// construction (Eigen never heap-allocates a fixed-size object), and the Release variant's hook
// covers those types; leaving their -O0 instantiations (69 x 69 gains) out of the debug build
// saves minutes of CI compile time.
// The Dynamic-size cases run the same code at any size: the Release variant's hook runs the large
// ones at 6 DOF (p = 69, the sizes of a real 6-DOF platform), the debug variant at 3 DOF (p = 21),
// where a call at -O0 costs ~1/10 of a 69 x 69 gain's and the branches and Eigen calls are the same.
#if defined(SKYREACH_TEST_DEBUG_VARIANT)
#define SKYREACH_ALLOC_FIXED_MULTI_DOF 0
constexpr int kLargeDofs = 3;
#else
#define SKYREACH_ALLOC_FIXED_MULTI_DOF 1
constexpr int kLargeDofs = 6;
#endif

template <typename Ctl>
struct reads_base_velocity : std::false_type {};
template <typename S, int N, int R, int P>
struct reads_base_velocity<ModelReferenceController<S, N, R, P>> : std::true_type {};

// The model-reference controller's third input: the base velocity of the stream's 10 Hz motion,
// with its own non-finite samples (the fault path through that input).
Eigen::MatrixXd base_velocity_stream(const InputStream& in, double fs) {
  Eigen::MatrixXd v0(in.d.rows(), in.d.cols());
  const double w = 2.0 * pi * 10.0;
  for (Eigen::Index k = 0; k < v0.rows(); ++k) {
    for (Eigen::Index i = 0; i < v0.cols(); ++i)
      v0(k, i) = 5e-6 * w * std::cos(w * static_cast<double>(k) / fs + 0.3 * static_cast<double>(i));
    if (k % 100003 == 30000) v0(k, 0) = std::numeric_limits<double>::quiet_NaN();
  }
  return v0;
}

// A model-reference configuration around a shared one (tracking bandwidth of paper()).
template <int N, int R, int P>
ModelReferenceConfig<N, R, P> tracking(const ControllerConfig<N, R, P>& law) {
  ModelReferenceConfig<N, R, P> c;
  c.law = law;
  c.tracking_bandwidth_hz = Eigen::VectorXd::Constant(law.target_frequency_hz.size(),
                                                      ModelReferenceConfig<N, R, P>::paper_tracking_bandwidth_hz);
  return c;
}

template <int N, int R, int P>
double sample_rate_of(const ControllerConfig<N, R, P>& c) {
  return c.sample_rate_hz;
}
template <int N, int R, int P>
double sample_rate_of(const ModelReferenceConfig<N, R, P>& c) {
  return c.law.sample_rate_hz;
}
template <int N, int R, int P>
bool detects_sensor_faults(const ControllerConfig<N, R, P>& c) {
  return c.clip_samples > 0;
}
template <int N, int R, int P>
bool detects_sensor_faults(const ModelReferenceConfig<N, R, P>& c) {
  return c.law.clip_samples > 0;
}

template <typename Ctl, typename Cfg>
void run_case(const char* name, const Cfg& cfg, long calls) {
  Ctl ctl;
  const ConfigStatus s = ctl.configure(cfg);
  if (!CHECK(s.ok())) {
    std::printf("%s: configure failed: %s: %s\n", name, s.field, s.message);
    return;
  }
  const Eigen::Index n = ctl.dofs();
  // The stream repeats every 100003 samples; built before counting starts, no longer than the run
  // (its rows do not depend on its length).
  const double fs = sample_rate_of(cfg);
  const InputStream in(std::min<Eigen::Index>(100003 * 2, calls), n, fs);
  const Eigen::MatrixXd v0 = base_velocity_stream(in, fs);
  typename Ctl::DofVec d, g, b;
  fit_size(d, n, 1);
  fit_size(g, n, 1);
  fit_size(b, n, 1);
  long counts[step_status_count] = {};
  const bool sensor_faults = detects_sensor_faults(cfg);
  using Scalar = typename Ctl::DofVec::Scalar;
#if defined(EIGEN_RUNTIME_NO_MALLOC)
  Eigen::internal::set_is_malloc_allowed(false);
#endif
  skyreach_test::start_counting();
  for (long k = 0; k < calls; ++k) {
    const Eigen::Index row = static_cast<Eigen::Index>(k % in.d.rows());
    for (Eigen::Index i = 0; i < n; ++i) {
      d(i) = static_cast<Scalar>(in.d(row, i));
      g(i) = static_cast<Scalar>(in.g(row, i));
      b(i) = static_cast<Scalar>(v0(row, i));
    }
    if (k == kBaseNan) b(0) = std::numeric_limits<Scalar>::quiet_NaN();  // read by model-reference only
    if (k == kDisplacementNan) d(0) = std::numeric_limits<Scalar>::quiet_NaN();
    if (k == kGeophoneInf) g(n - 1) = std::numeric_limits<Scalar>::infinity();
    if (k == kSpike) g(0) = Scalar(0.05);  // ~150 V demanded: saturates
    if (sensor_faults && k >= kClip && k < kFaultsEnd) {
      if (k < kClip + 20) d(0) = Scalar(1.0);                              // full scale (1 m)
      if (k >= kFreeze && k < kFreeze + 40) g(0) = Scalar(4e-6);           // bit-identical
      if (k == kSensorSpike) g(0) = Scalar(0.5);                           // beyond the slew limit
      if (k >= kDisconnect) g(0) = Scalar((k & 1) != 0 ? 1e-13 : -1e-13);  // flat, not frozen
    }
    if (k == kEngage || k == kReengage) ctl.engage();
    if (k == kDisengage) ctl.disengage();
    StepStatus st;
    if constexpr (reads_base_velocity<Ctl>::value)
      st = ctl.step(d, g, b);
    else
      st = ctl.step(d, g);
    ++counts[static_cast<int>(st)];
  }
  const std::size_t allocations = skyreach_test::stop_counting();
#if defined(EIGEN_RUNTIME_NO_MALLOC)
  Eigen::internal::set_is_malloc_allowed(true);
#endif
  std::printf("%-44s n %d, p %2d, %8ld calls: %zu allocations; ok %ld, saturated %ld, disengaged %ld, "
              "input fault %ld, numeric fault %ld, sensor faults %ld/%ld/%ld/%ld\n",
              name, static_cast<int>(n), static_cast<int>(ctl.parameters()), calls, allocations, counts[0], counts[1],
              counts[2], counts[3], counts[4], counts[6], counts[7], counts[8], counts[9]);
  CHECK_EQ(allocations, std::size_t{0});
  // The stream exercised every branch of step(): engaged, saturated, disengaged and faulted samples.
  CHECK(counts[static_cast<int>(StepStatus::Ok)] > calls / 2);
  CHECK(counts[static_cast<int>(StepStatus::Saturated)] > 0);
  CHECK(counts[static_cast<int>(StepStatus::Disengaged)] >= 2000);
  CHECK(counts[static_cast<int>(StepStatus::InputFault)] > 0);
  CHECK_EQ(counts[static_cast<int>(StepStatus::NumericFault)], 0L);
  if (sensor_faults)
    for (StepStatus f :
         {StepStatus::ClippedInput, StepStatus::FrozenInput, StepStatus::SpikeInput, StepStatus::GeophoneDisconnected})
      CHECK(counts[static_cast<int>(f)] > 0);
  CHECK(ctl.output().allFinite());
  CHECK(ctl.estimates().allFinite());

  // snapshot() and restore() (snapshot.hpp) allocate nothing either: a restart may run them on the
  // real-time path. (The Dynamic cases here fit the default capacity, 6 DOF / 8 actuators / p 69.)
  using Snap = Snapshot<Scalar, Ctl::DofVec::RowsAtCompileTime, Ctl::ActVec::RowsAtCompileTime,
                        Ctl::ParamVec::RowsAtCompileTime>;
  auto snap = std::make_unique<Snap>();
#if defined(EIGEN_RUNTIME_NO_MALLOC)
  Eigen::internal::set_is_malloc_allowed(false);
#endif
  skyreach_test::start_counting();
  const bool taken = ctl.snapshot(*snap).ok();
  const bool restored = ctl.restore(*snap).ok();
  const std::size_t snapshot_allocations = skyreach_test::stop_counting();
#if defined(EIGEN_RUNTIME_NO_MALLOC)
  Eigen::internal::set_is_malloc_allowed(true);
#endif
  CHECK(taken && restored);
  CHECK_EQ(snapshot_allocations, std::size_t{0});
}

// The robust adaptation options (issue 10) on: a projection set (sized from the gains: a-hat's
// range in the paper's units), a dead-zone, leakage and the friction boundary layer. The projection's
// boundary paths under adversarial streams are tested in test_robust_adaptation.cpp.
template <int N, int R, int P>
ControllerConfig<N, R, P> robust(ControllerConfig<N, R, P> c, Projection projection, Leakage leakage) {
  const Eigen::Index p = c.initial_estimates.size();
  const Eigen::VectorXd size = 1e-3 * c.P.diagonal().cwiseSqrt();
  c.projection = projection;
  c.projection_min = -size;
  c.projection_max = size;
  c.projection_radius = size;
  c.nominal_estimates = Eigen::VectorXd::Zero(p);
  c.dead_zone = 1e-8;
  c.leakage = leakage;
  c.leakage_rate = leakage == Leakage::Sigma ? 0.1 : 10.0;
  c.friction_boundary_layer = 1e-5;
  // Every sensor-fault detector (sensor_faults.hpp), sized for the stream (its 0.05 m/s geophone
  // spike must still saturate, not be refused, so the slew limit allows it).
  c.clip_samples = 5;
  c.frozen_samples = 20;
  c.max_displacement_slew = Eigen::VectorXd::Constant(c.target_frequency_hz.size(), 1e5);
  c.max_geophone_slew = Eigen::VectorXd::Constant(c.target_frequency_hz.size(), 1e3);
  c.disconnect_samples = 200;
  c.disconnect_geophone_range = 1e-12;
  c.disconnect_gap_range = 1e-9;
  return c;
}

// The hook must see allocations at all, or a zero count proves nothing.
void check_hook_sees_allocations() {
  skyreach_test::start_counting();
  Eigen::VectorXd probe(16);
  probe.setZero();
  const std::size_t seen = skyreach_test::stop_counting();
  CHECK(seen >= 1);
}

constexpr int p6 = parameter_count(6, Structure::Symmetric, Structure::Symmetric, Structure::Symmetric, true);
static_assert(p6 == 69, "6-DOF symmetric M, C, K with friction has 69 parameters");
constexpr int p3 = parameter_count(3, Structure::Diagonal, Structure::Diagonal, Structure::Diagonal, true);
// The robust cases make fewer calls: the events at the start of the stream already reach every branch.
constexpr long kRobustCalls = kCalls / 5 > 20000 ? kCalls / 5 : 20000;

}  // namespace

int main() {
  check_hook_sees_allocations();

  // The fixed-size controllers (the _debug variant keeps only their SDOF cases).
  run_case<Controller<double, 1, 1, 4>>("fixed  SDOF double", make_config<1, 1, 4>(1, 1, Structure::Diagonal, false),
                                        kCalls);
  run_case<Controller<float, 1, 1, 4>>("fixed  SDOF float", make_config<1, 1, 4>(1, 1, Structure::Diagonal, false),
                                       kCalls);
  run_case<Controller<float, 1, 1, 4>>(
      "fixed  SDOF float, robust box e-mod",
      robust(make_config<1, 1, 4>(1, 1, Structure::Diagonal, false), Projection::Box, Leakage::E), kRobustCalls);
#if SKYREACH_ALLOC_FIXED_MULTI_DOF
  run_case<Controller<double, 3, 3, p3>>("fixed  3-DOF diagonal double",
                                         make_config<3, 3, p3>(3, 3, Structure::Diagonal, false), kCalls);
  // The latency benchmark's 3-DOF case (bench/bench_cases.hpp) in float too.
  run_case<Controller<float, 3, 3, p3>>("fixed  3-DOF diagonal float",
                                        make_config<3, 3, p3>(3, 3, Structure::Diagonal, false), kCalls);
  run_case<Controller<double, 6, 8, p6>>("fixed  6-DOF symmetric, full P",
                                         make_config<6, 8, p6>(6, 8, Structure::Symmetric, true), kCalls);
  run_case<Controller<float, 6, 8, p6>>("fixed  6-DOF symmetric, full P, float",
                                        make_config<6, 8, p6>(6, 8, Structure::Symmetric, true), kCalls);
  // The latency benchmark's 6-DOF symmetric case with 6 actuators.
  run_case<Controller<double, 6, 6, p6>>("fixed  6-DOF symmetric, 6 actuators",
                                         make_config<6, 6, p6>(6, 6, Structure::Symmetric, false), kCalls);
  run_case<Controller<float, 6, 6, p6>>("fixed  6-DOF symmetric, 6 actuators, float",
                                        make_config<6, 6, p6>(6, 6, Structure::Symmetric, false), kCalls);
  run_case<Controller<double, 6, 8, p6>>(
      "fixed  6-DOF full P, robust ellipsoid sigma-mod",
      robust(make_config<6, 8, p6>(6, 8, Structure::Symmetric, true), Projection::Ellipsoid, Leakage::Sigma),
      kRobustCalls);
#endif

  // The Dynamic-size controllers, where Eigen could allocate.
  // kLargeDofs symmetric M, C, K with friction, two more actuators than DOF, a full gain P.
  const auto large = make_config<Dynamic, Dynamic, Dynamic>(kLargeDofs, kLargeDofs + 2, Structure::Symmetric, true);
  using DynamicF = Controller<float, Dynamic, Dynamic, Dynamic>;
  run_case<DynamicController>("dynamic SDOF double",
                              make_config<Dynamic, Dynamic, Dynamic>(1, 1, Structure::Diagonal, false), kCalls);
  run_case<DynamicF>("dynamic SDOF float", make_config<Dynamic, Dynamic, Dynamic>(1, 1, Structure::Diagonal, false),
                     kCalls);
  run_case<DynamicController>("dynamic 3-DOF diagonal double",
                              make_config<Dynamic, Dynamic, Dynamic>(3, 3, Structure::Diagonal, false), kCalls);
  run_case<DynamicF>("dynamic 3-DOF diagonal float",
                     make_config<Dynamic, Dynamic, Dynamic>(3, 3, Structure::Diagonal, false), kCalls);
  run_case<DynamicController>("dynamic n-DOF symmetric, full P", large, kCalls);
  run_case<DynamicF>("dynamic n-DOF symmetric, n actuators, float",
                     make_config<Dynamic, Dynamic, Dynamic>(kLargeDofs, kLargeDofs, Structure::Symmetric, false),
                     kCalls);
  run_case<DynamicController>("dynamic n-DOF full P, robust ellipsoid e-mod",
                              robust(large, Projection::Ellipsoid, Leakage::E), kRobustCalls);
  run_case<DynamicF>(
      "dynamic 3-DOF float, robust box sigma-mod",
      robust(make_config<Dynamic, Dynamic, Dynamic>(3, 3, Structure::Diagonal, false), Projection::Box, Leakage::Sigma),
      kRobustCalls);

  // The model-reference controller (it shares the law with Controller, so fewer cases).
  using MrSdof = ModelReferenceController<double, 1, 1, 4>;
  run_case<MrSdof>("MRAC fixed  SDOF double", tracking(make_config<1, 1, 4>(1, 1, Structure::Diagonal, false)), kCalls);
  run_case<ModelReferenceController<float, 1, 1, 4>>(
      "MRAC fixed  SDOF float", tracking(make_config<1, 1, 4>(1, 1, Structure::Diagonal, false)), kCalls);
  {
    auto fixed_gain = tracking(make_config<1, 1, 4>(1, 1, Structure::Diagonal, false));
    fixed_gain.law.adaptation = false;
    fixed_gain.law.initial_estimates << 5685.0, 4.5, 1.0, 0.0;
    run_case<MrSdof>("MRAC fixed  SDOF double, adaptation off", fixed_gain, kCalls);
  }
#if SKYREACH_ALLOC_FIXED_MULTI_DOF
  run_case<ModelReferenceController<float, 6, 8, p6>>("MRAC fixed  6-DOF symmetric, full P, float",
                                                      tracking(make_config<6, 8, p6>(6, 8, Structure::Symmetric, true)),
                                                      kCalls);
#endif
  run_case<DynamicModelReferenceController>(
      "MRAC dynamic SDOF double", tracking(make_config<Dynamic, Dynamic, Dynamic>(1, 1, Structure::Diagonal, false)),
      kCalls);
  run_case<DynamicModelReferenceController>("MRAC dynamic n-DOF symmetric, full P", tracking(large), kCalls);
  run_case<DynamicModelReferenceController>("MRAC dynamic n-DOF full P, robust box e-mod",
                                            tracking(robust(large, Projection::Box, Leakage::E)), kRobustCalls);
  return check_summary("step_no_allocation");
}
