// A bare-metal SDOF controller image: the paper's loop (section III) as it would run on a
// Cortex-M, built by bench/embedded/build.sh to measure code size and to check what step() pulls in.
//
//   start-up:  configure(SdofConfig::paper()) and engage() once (design in double, may be slow)
//   per tick:  wait for the ADC, read the gap sensor and the geophone (16 bit, +/-10 V), scale them
//              to SI, step(), write u to the DAC (14 bit, +/-10 V)
//
// The converters are memory-mapped registers (volatile), so the loop cannot be optimised away and
// the compiler sees exactly what firmware would do. SKYREACH_TARGET_FLOAT=1 selects the float
// controller (Cortex-M4F, single-precision FPU); otherwise the double one (Cortex-M7, fpv5-d16).
//
// configure() and step() sit behind noinline entry points (target_configure, target_step) so that
// their code is two named symbols whose call graphs the build script follows in the disassembly.
#include <cstdint>

#include <skyreach/controller.hpp>

namespace {

#if SKYREACH_TARGET_FLOAT
using TargetController = skyreach::SdofControllerF;
#else
using TargetController = skyreach::SdofController;
#endif
using Scalar = TargetController::DofVec::Scalar;
using DofVec = TargetController::DofVec;

// Converter registers at generic peripheral addresses (a real board uses its part's map).
struct AdcRegisters {
  std::uint32_t status;   // bit 0: a new conversion pair is ready; cleared by reading `gap`
  std::int32_t gap;       // gap sensor, two's complement 16-bit code
  std::int32_t geophone;  // geophone, two's complement 16-bit code
};
struct DacRegisters {
  std::uint32_t data;   // offset-binary 14-bit code
  std::uint32_t fault;  // nonzero: the controller refused its configuration / faulted
};
constexpr std::uintptr_t kAdcBase = 0x40012000u;
constexpr std::uintptr_t kDacBase = 0x40007400u;
inline volatile AdcRegisters& adc() { return *reinterpret_cast<volatile AdcRegisters*>(kAdcBase); }
inline volatile DacRegisters& dac() { return *reinterpret_cast<volatile DacRegisters*>(kDacBase); }

// The simulator's sensor chain (sim/sensors.hpp): gap 2e4 V/m, geophone 1e4 V/(m/s), 16-bit ADC and
// 14-bit DAC over +/-10 V. Constants in Scalar: the float image does its arithmetic in float.
constexpr Scalar kAdcVoltsPerCode = Scalar(20.0 / 65536.0);
constexpr Scalar kGapMetresPerCode = kAdcVoltsPerCode / Scalar(2e4);
constexpr Scalar kGeophoneMetresPerSecondPerCode = kAdcVoltsPerCode / Scalar(1e4);
constexpr Scalar kDacCodesPerVolt = Scalar(16384.0 / 20.0);
constexpr std::int32_t kDacCodeMax = 8191, kDacCodeMin = -8192;

TargetController controller;  // fixed sizes: all storage is in .bss, no heap

// Start-up: design and validate. Returns the configuration code (0 = ok).
[[gnu::noinline]] std::uint32_t target_configure() {
  const skyreach::ConfigStatus s = controller.configure(skyreach::SdofConfig::paper());
  if (!s) return static_cast<std::uint32_t>(s.code);
  controller.engage();
  return 0;
}

// The real-time step, and nothing else.
[[gnu::noinline]] skyreach::StepStatus target_step(const DofVec& gap_m, const DofVec& geophone_m_per_s) noexcept {
  return controller.step(gap_m, geophone_m_per_s);
}

std::uint32_t to_dac_code(Scalar volts) {
  // Round half away from zero; output() is finite and within +/-10 V, the clamp guards the top code.
  std::int32_t code =
      static_cast<std::int32_t>(volts * kDacCodesPerVolt + (volts >= Scalar(0) ? Scalar(0.5) : Scalar(-0.5)));
  code = code > kDacCodeMax ? kDacCodeMax : (code < kDacCodeMin ? kDacCodeMin : code);
  return static_cast<std::uint32_t>(code - kDacCodeMin);
}

}  // namespace

int main() {
  const std::uint32_t config_code = target_configure();
  if (config_code != 0) {
    dac().fault = config_code;
    for (;;) {
    }
  }
  DofVec gap, geophone;
  for (;;) {
    while ((adc().status & 1u) == 0u) {
    }
    gap(0) = static_cast<Scalar>(adc().gap) * kGapMetresPerCode;
    geophone(0) = static_cast<Scalar>(adc().geophone) * kGeophoneMetresPerSecondPerCode;
    const skyreach::StepStatus st = target_step(gap, geophone);
    dac().data = to_dac_code(controller.output()(0));
    if (skyreach::is_fault(st)) dac().fault = static_cast<std::uint32_t>(st);
  }
}
