// The skyreach_sim library: the simulator's closed loop and its controllers, compiled once for the
// bindings and the C++ tests instead of in every translation unit that runs a simulation. The
// target defines SKYREACH_SIM_COMPILED (PUBLIC), so simulation.hpp declares these functions and this
// file gives their one definition.
#include <skyreach/sim/simulation.hpp>

#include <skyreach/sim/simulation_impl.hpp>
