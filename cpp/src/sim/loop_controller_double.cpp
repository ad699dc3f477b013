// The simulator's double controllers of either law, compiled once for the skyreach_sim library (see
// simulation.cpp).
#define SKYREACH_SIM_LOOP_DOUBLE
#include <skyreach/sim/loop_controller_impl.hpp>
