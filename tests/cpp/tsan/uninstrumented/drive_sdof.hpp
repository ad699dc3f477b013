// See drive_sdof.cpp: the stepping half of the TSan test, built without TSan.
#pragma once

#include <cstdint>

#include <skyreach/controller.hpp>

namespace skyreach_test {

// GeneratedStream{}.drive(c, k) (tests/cpp/telemetry_checks.hpp), in an uninstrumented TU.
skyreach::StepStatus drive_sdof_uninstrumented(skyreach::SdofController& c, std::uint64_t k);

// A stream for hammer(): the same samples as GeneratedStream, stepped by the uninstrumented TU.
struct UninstrumentedSdofStream {
  skyreach::StepStatus drive(skyreach::SdofController& c, std::uint64_t k) const {
    return drive_sdof_uninstrumented(c, k);
  }
};

}  // namespace skyreach_test
