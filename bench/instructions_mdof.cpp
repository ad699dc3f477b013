// Instruction counts of the 3-DOF and 6-DOF cases (see instruction_count.hpp); their code is compiled
// with the latency cases of the same families, in latency_3dof.cpp and latency_6dof.cpp.
#include "instruction_count.hpp"

int main(int argc, char** argv) {
  using skyreach_bench::Family;
  return skyreach_bench::instruction_main<Family::Dof3Diagonal, Family::Dof6Symmetric>(argc, argv);
}
