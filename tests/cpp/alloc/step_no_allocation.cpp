// Proves that Controller::step() makes no heap allocation, for fixed and dynamic sizes, double and
// float, SDOF to 6-DOF symmetric with a full adaptation gain: a malloc/operator-new hook counts
// every allocation of this thread while armed (as Drake's LimitMalloc does). The _debug variant of
// this test also defines EIGEN_RUNTIME_NO_MALLOC, so any Eigen allocation asserts.
#include <cstdio>

#include <skyreach/controller.hpp>

#include "check.hpp"
#include "controller_fixtures.hpp"
#include "malloc_counter.hpp"

using namespace skyreach;
using skyreach_test::InputStream;
using skyreach_test::make_config;

namespace {

#if defined(SKYREACH_TEST_DEBUG_VARIANT)
constexpr long kCallsLarge = 200000;  // -O0: 6-DOF steps are ~50x slower than in Release
#else
constexpr long kCallsLarge = 1000000;
#endif
constexpr long kCalls = 1000000;

template <typename Ctl, typename Cfg>
void run_case(const char* name, const Cfg& cfg, long calls) {
  Ctl ctl;
  const ConfigStatus s = ctl.configure(cfg);
  if (!CHECK(s.ok())) {
    std::printf("%s: configure failed: %s: %s\n", name, s.field, s.message);
    return;
  }
  const Eigen::Index n = ctl.dofs();
  // The stream repeats every 100003 samples; built before counting starts.
  const InputStream in(100003 * 2, n, cfg.sample_rate_hz);
  typename Ctl::DofVec d, g;
  fit_size(d, n, 1);
  fit_size(g, n, 1);
  long counts[6] = {0, 0, 0, 0, 0, 0};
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
    }
    if (k == 1000) ctl.engage();
    if (k == calls / 2) ctl.disengage();
    if (k == calls / 2 + 1000) ctl.engage();
    const StepStatus st = ctl.step(d, g);
    ++counts[static_cast<int>(st)];
  }
  const std::size_t allocations = skyreach_test::stop_counting();
#if defined(EIGEN_RUNTIME_NO_MALLOC)
  Eigen::internal::set_is_malloc_allowed(true);
#endif
  std::printf("%-34s %8ld calls: %zu allocations; ok %ld, saturated %ld, disengaged %ld, input fault %ld, "
              "numeric fault %ld\n",
              name, calls, allocations, counts[0], counts[1], counts[2], counts[3], counts[4]);
  CHECK_EQ(allocations, std::size_t{0});
  // The stream exercised every branch of step(): engaged, saturated, disengaged and faulted samples.
  CHECK(counts[static_cast<int>(StepStatus::Ok)] > calls / 2);
  CHECK(counts[static_cast<int>(StepStatus::Saturated)] > 0);
  CHECK(counts[static_cast<int>(StepStatus::Disengaged)] >= 2000);
  CHECK(counts[static_cast<int>(StepStatus::InputFault)] > 0);
  CHECK_EQ(counts[static_cast<int>(StepStatus::NumericFault)], 0L);
  CHECK(ctl.output().allFinite());
  CHECK(ctl.estimates().allFinite());
}

}  // namespace

int main() {
  // The hook must see allocations at all, or a zero count proves nothing.
  {
    skyreach_test::start_counting();
    Eigen::VectorXd probe(16);
    probe.setZero();
    const std::size_t seen = skyreach_test::stop_counting();
    CHECK(seen >= 1);
  }
  constexpr int p6 = parameter_count(6, Structure::Symmetric, Structure::Symmetric, Structure::Symmetric, true);
  static_assert(p6 == 69, "6-DOF symmetric M, C, K with friction has 69 parameters");
  constexpr int p3 = parameter_count(3, Structure::Diagonal, Structure::Diagonal, Structure::Diagonal, true);

  run_case<Controller<double, 1, 1, 4>>("fixed  SDOF double", make_config<1, 1, 4>(1, 1, Structure::Diagonal, false),
                                        kCalls);
  run_case<Controller<float, 1, 1, 4>>("fixed  SDOF float", make_config<1, 1, 4>(1, 1, Structure::Diagonal, false),
                                       kCalls);
  run_case<Controller<double, 3, 3, p3>>("fixed  3-DOF diagonal double",
                                         make_config<3, 3, p3>(3, 3, Structure::Diagonal, false), kCalls);
  run_case<Controller<double, 6, 8, p6>>("fixed  6-DOF symmetric, full P",
                                         make_config<6, 8, p6>(6, 8, Structure::Symmetric, true), kCallsLarge);
  run_case<Controller<float, 6, 8, p6>>("fixed  6-DOF symmetric, full P, float",
                                        make_config<6, 8, p6>(6, 8, Structure::Symmetric, true), kCallsLarge);
  run_case<DynamicController>("dynamic SDOF double",
                              make_config<Dynamic, Dynamic, Dynamic>(1, 1, Structure::Diagonal, false), kCalls);
  run_case<Controller<float, Dynamic, Dynamic, Dynamic>>(
      "dynamic SDOF float", make_config<Dynamic, Dynamic, Dynamic>(1, 1, Structure::Diagonal, false), kCalls);
  run_case<DynamicController>("dynamic 6-DOF symmetric, full P",
                              make_config<Dynamic, Dynamic, Dynamic>(6, 8, Structure::Symmetric, true), kCallsLarge);
  return check_summary("step_no_allocation");
}
