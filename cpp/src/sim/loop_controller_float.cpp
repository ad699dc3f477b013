// The simulator's float controllers of either law, compiled once for the skyreach_sim library (see
// simulation.cpp).
#define SKYREACH_SIM_LOOP_FLOAT
#include <skyreach/sim/loop_controller_impl.hpp>
