// The skyreach_sim library: the simulator compiled once for the bindings, the C++ tests and the
// benchmarks, instead of in every translation unit that runs a simulation. The target defines
// SKYREACH_SIM_COMPILED (PUBLIC), so the simulator's headers only declare what these files define
// (linkage.hpp). Four translation units, so that a 2-core build compiles them side by side:
//   simulation.cpp               validate(), run() and its closed loop (simulation_impl.hpp), the
//                                plant's checks and the base motion's filter design
//   rig.cpp                      the rig's physics and its exponentials (rig_impl.hpp, ...)
//   loop_controller_double.cpp   the double controllers of either law (loop_controller_impl.hpp)
//   loop_controller_float.cpp    the float ones
#include <skyreach/sim/simulation.hpp>

#include <skyreach/sim/band_limited_noise_impl.hpp>
#include <skyreach/sim/plant_impl.hpp>
#include <skyreach/sim/simulation_impl.hpp>
