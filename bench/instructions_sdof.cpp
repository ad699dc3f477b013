// Instruction counts of the SDOF cases (the ones the CI gate checks; see instruction_count.hpp), in
// their own translation unit so that the gated code is compiled the same whatever the latency
// benchmark's code does.
#include "instruction_count.hpp"

namespace skyreach_bench {
template int measure_family<Family::Sdof>(const InstructionOptions&, bool);
}  // namespace skyreach_bench

int main(int argc, char** argv) { return skyreach_bench::instruction_main<skyreach_bench::Family::Sdof>(argc, argv); }
