// Proves that the FMUs' doStep path makes no heap allocation (cpp/fmu, both FMI versions run it):
// the controller FMU's and the rig FMU's models, with inputs set and outputs read by value reference,
// under the malloc hook of malloc_counter.hpp (as step_no_allocation.cpp does for the controllers).
// A translation unit of its own: in step_no_allocation.cpp's, beside its many controller types, the
// rig model took GCC 86 s more at -O3, against 11 s alone. The _debug variant also defines
// EIGEN_RUNTIME_NO_MALLOC, so any Eigen allocation asserts; it runs the controller's case only. The
// rig's (the simulator's code, which the -O0 variant would compile anew, a minute of CI) is proven by
// the Release hook, which counts every allocation, Eigen's among them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <skyreach/controller.hpp>

#include "../../../cpp/fmu/controller_model.hpp"
#if !defined(SKYREACH_TEST_DEBUG_VARIANT)
#include "../../../cpp/fmu/rig_model.hpp"
#endif
#include "check.hpp"
#include "controller_fixtures.hpp"
#include "malloc_counter.hpp"

using namespace skyreach;
using skyreach_test::InputStream;
using skyreach_test::make_config;

namespace {

constexpr long kEngage = 1000;  // the controller FMU engages here
#if defined(SKYREACH_TEST_DEBUG_VARIANT)
constexpr long kCalls = 20000;  // -O0 with asserts: 20-50x slower than Release
#else
constexpr long kCalls = 1000000;
#endif

// The controller FMU's doStep path (cpp/fmu, both FMI versions): inputs set by value reference, a
// doStep of 1 and of 10 control samples in turn, the outputs read back. (A step the FMU refuses builds
// its message, and may allocate; it is not on this path.)
void run_fmu_case(long calls) {
  namespace fmu = skyreach_fmu;
  fmu::ControllerModel model;
  model.assign(make_config<Dynamic, Dynamic, Dynamic>(1, 1, Structure::Diagonal, false), 1, 1);
  std::string error, why;
  if (!CHECK(model.configure(error))) {
    std::printf("fmu doStep: configure failed: %s\n", error.c_str());
    return;
  }
  const double fs = model.sample_rate_hz();
  const InputStream in(std::min<Eigen::Index>(100003, calls), 1, fs);
  long steps = 0, samples = 0, refused = 0;
  double u = 0.0, sum = 0.0;
  skyreach_test::start_counting();
  for (long k = 0; samples < calls; ++k) {
    const Eigen::Index row = static_cast<Eigen::Index>(samples % in.d.rows());
    const long h = (k % 2) != 0 ? 10 : 1;
    refused += !model.set_real(fmu::vr_gap, in.d(row, 0), why);
    refused += !model.set_real(fmu::vr_geophone, in.g(row, 0), why);
    refused += !model.set_boolean(fmu::vr_engage, samples >= kEngage, why);
    refused += !model.do_step(static_cast<double>(h) / fs, "doStep", why);
    refused += !model.get_real(fmu::vr_u, u);
    sum += u;
    ++steps;
    samples += h;
  }
  const std::size_t allocations = skyreach_test::stop_counting();
  std::printf("%-44s %8ld steps, %8ld samples: %zu allocations (sum u %.6g)\n", "fmu doStep (dynamic SDOF)", steps,
              samples, allocations, sum);
  CHECK_EQ(allocations, std::size_t{0});
  CHECK_EQ(refused, 0L);
  CHECK(std::isfinite(sum) && sum != 0.0);
}

#if !defined(SKYREACH_TEST_DEBUG_VARIANT)
// The rig FMU's doStep path: paper-10hz's rig (Coulomb friction, the exact integrator, sensor noise,
// the sine base), a command set by value reference, doSteps of 1 and 10 samples in turn, the readings
// read back. Its stuck modes are all built by configure() (an SDOF plant), so no step builds one.
void run_rig_fmu_case(long calls) {
  namespace fmu = skyreach_fmu;
  fmu::RigModel model;
  model.assign(skyreach::sim::SimulationConfig::paper_10hz(), 1, 1);
  std::string error, why;
  // Building the rig allocates (its blocks and exponentials): the hook sees it, so the 0 below is the
  // hook's count and not a hook that sees nothing.
  skyreach_test::start_counting();
  const bool configured = model.configure(error);
  const std::size_t building = skyreach_test::stop_counting();
  CHECK(building > 0);
  if (!CHECK(configured)) {
    std::printf("rig fmu doStep: configure failed: %s\n", error.c_str());
    return;
  }
  const double fs = model.sample_rate_hz();
  long steps = 0, samples = 0, refused = 0;
  double gap = 0.0, sum = 0.0;
  skyreach_test::start_counting();
  for (long k = 0; samples < calls; ++k) {
    const long h = (k % 2) != 0 ? 10 : 1;
    refused += !model.set_real(fmu::vr_rig_u, -2e4 * gap, why);  // a stiff spring on the gap reading
    refused += !model.do_step(static_cast<double>(h) / fs, "doStep", why);
    refused += !model.get_real(fmu::vr_rig_gap, gap);
    sum += std::fabs(gap);
    ++steps;
    samples += h;
  }
  const std::size_t allocations = skyreach_test::stop_counting();
  std::printf("%-44s %8ld steps, %8ld samples: %zu allocations (sum |gap| %.6g)\n", "rig fmu doStep (paper-10hz)",
              steps, samples, allocations, sum);
  CHECK_EQ(allocations, std::size_t{0});
  CHECK_EQ(refused, 0L);
  CHECK(std::isfinite(sum) && sum != 0.0);
}
#endif

}  // namespace

int main() {
  run_fmu_case(kCalls);
#if !defined(SKYREACH_TEST_DEBUG_VARIANT)
  run_rig_fmu_case(kCalls / 10);
#endif
  return check_summary("fmu_no_allocation");
}
