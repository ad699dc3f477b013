// The control task's side of tests/cpp/tsan/telemetry.cpp, compiled WITHOUT ThreadSanitizer: one
// sample of the generated stream through an SdofController. The controller's memory is the writer
// thread's alone (the reader touches only the telemetry channel), so there is nothing here for TSan
// to check, and instrumented steps cost TSan's ~20x; the channel itself stays instrumented
// (tests/cpp/CMakeLists.txt, tsan_).
#include "drive_sdof.hpp"

#include "../../telemetry_checks.hpp"

namespace skyreach_test {

skyreach::StepStatus drive_sdof_uninstrumented(skyreach::SdofController& c, std::uint64_t k) {
  return GeneratedStream{}.drive(c, k);
}

}  // namespace skyreach_test
