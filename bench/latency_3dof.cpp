// The latency cases of one family (see latency_cases.hpp).
#include "latency_cases.hpp"

namespace skyreach_bench {
template bool run_family<Family::Dof3Diagonal>(const Recording&, const Options&, double, std::vector<CaseResult>&);
}  // namespace skyreach_bench
