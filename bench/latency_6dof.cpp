// The cases of one family: its latency cases (latency_cases.hpp), its telemetry case and its
// instruction-count cases (instruction_count.hpp), compiled once for skyreach_latency_bench and the
// instruction programs.
#include "instruction_count.hpp"
#include "latency_cases.hpp"

namespace skyreach_bench {
template bool run_family<Family::Dof6Symmetric>(const Recording&, const Options&, double, std::vector<CaseResult>&);
template int measure_family<Family::Dof6Symmetric>(const InstructionOptions&, bool);

template std::vector<TelemetryResult> run_telemetry_family<Family::Dof6Symmetric>(const char*, const Recording&,
                                                                                  std::size_t, double, int);
}  // namespace skyreach_bench
