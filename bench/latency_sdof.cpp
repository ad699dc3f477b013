// The latency cases of the SDOF family (latency_cases.hpp), its denormal and telemetry cases. Its instruction-
// count cases are compiled apart, in instructions_sdof.cpp: the CI gate's count then depends only
// on that small translation unit (GCC's inlining limits grow with the size of the unit).
#include "latency_cases.hpp"

namespace skyreach_bench {
template bool run_family<Family::Sdof>(const Recording&, const Options&, double, std::vector<CaseResult>&);

std::vector<DenormalResult> run_denormal_sdof(const Recording& rec, double tpn, int passes) {
  std::vector<DenormalResult> out;
  for_each_case_in<Family::Sdof>([&](auto tag, const CaseInfo& info) {
    if (info.fixed) out.push_back(run_denormal<typename decltype(tag)::type>(info, rec, tpn, passes));
  });
  return out;
}

template std::vector<TelemetryResult> run_telemetry_family<Family::Sdof>(const char*, const Recording&, std::size_t,
                                                                         double, int);
}  // namespace skyreach_bench
