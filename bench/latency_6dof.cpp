// The cases of one family: its latency cases (latency_cases.hpp), its telemetry case and its
// instruction-count cases (instruction_count.hpp), compiled once for skyreach_latency_bench and the
// instruction programs.
#include "instruction_count.hpp"
#include "latency_cases.hpp"

namespace skyreach_bench {
template bool run_family<Family::Dof6Symmetric>(const Recording&, const Options&, double, std::vector<CaseResult>&);
template int measure_family<Family::Dof6Symmetric>(const InstructionOptions&, bool);

std::vector<TelemetryResult> run_telemetry_6dof(const Recording& rec, std::size_t samples, double tpn,
                                                int reader_cpu) {
  std::vector<TelemetryResult> out;
  for_each_case_in<Family::Dof6Symmetric>([&](auto tag, const CaseInfo& info) {
    if (std::string(info.name) == "6dof_sym_double_fixed")
      out.push_back(run_telemetry<typename decltype(tag)::type>(info, rec, samples, tpn, reader_cpu));
  });
  return out;
}
}  // namespace skyreach_bench
