// Downstream consumer of an installed skyreach (see CMakeLists.txt): builds the paper's SDOF
// controller as a real-time target would (fixed sizes, no heap, status values instead of
// exceptions), steps it over a synthetic 10 Hz gap/geophone stream and checks the outcome.
#include <skyreach/controller.hpp>
#include <skyreach/version.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>

int main() {
  std::printf("skyreach %s\n", skyreach::version);
#ifdef SKYREACH_CONSUMER_PACKAGE_VERSION
  if (std::strcmp(skyreach::version, SKYREACH_CONSUMER_PACKAGE_VERSION) != 0) {
    std::fprintf(stderr, "version mismatch: header %s, CMake package %s\n", skyreach::version,
                 SKYREACH_CONSUMER_PACKAGE_VERSION);
    return 1;
  }
#endif
  skyreach::SdofController controller;
  const skyreach::ConfigStatus status = controller.configure(skyreach::SdofConfig::paper());
  if (!status) {
    std::fprintf(stderr, "configuration refused: %s: %s\n", status.field, status.message);
    return 1;
  }
  // A configuration that violates eq. (17) is refused with a message naming the field.
  skyreach::SdofConfig raw = skyreach::SdofConfig::paper();
  raw.geophone_correction = false;
  skyreach::SdofController refused;
  const skyreach::ConfigStatus bad = refused.configure(raw);
  if (bad.code != skyreach::ConfigCode::GeophoneUnstable) {
    std::fprintf(stderr, "expected eq. (17) to refuse the raw 5 Hz geophone\n");
    return 1;
  }
  std::printf("refused as expected: %s: %s\n", bad.field, bad.message);

  controller.engage();
  Eigen::Matrix<double, 1, 1> gap, geophone;
  int faults = 0;
  for (int k = 0; k < 20000; ++k) {
    const double t = k / controller.sample_rate_hz();
    gap(0) = -5e-6 * std::sin(2 * skyreach::pi * 10 * t);
    geophone(0) = 4e-6 * std::cos(2 * skyreach::pi * 10 * t);
    if (skyreach::is_fault(controller.step(gap, geophone))) ++faults;
  }
  std::printf("20000 steps: u = %.6g V, sigma = %.3g m/s, k-hat = %.6g, faults = %d\n", controller.output()(0),
              controller.sigma()(0), controller.estimates()(0), faults);
  return (faults == 0 && std::isfinite(controller.output()(0))) ? 0 : 1;
}
