// The rig's physics and its discretisation, compiled once for the skyreach_sim library (see
// simulation.cpp): the rig, its linear blocks and their matrix exponentials.
#include <skyreach/sim/rig.hpp>

#include <skyreach/sim/linear_block_impl.hpp>
#include <skyreach/sim/matrix_exponential_impl.hpp>
#include <skyreach/sim/rig_impl.hpp>
