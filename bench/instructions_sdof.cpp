// Instruction counts of the SDOF cases (the ones the CI gate checks; see instruction_count.hpp).
#include "instruction_count.hpp"

int main(int argc, char** argv) { return skyreach_bench::instruction_main<skyreach_bench::Family::Sdof>(argc, argv); }
