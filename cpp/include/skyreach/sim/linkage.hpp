// How the simulator's expensive definitions link. Header-only use (the installed package) compiles
// them where they are used: `inline`. The skyreach_sim library of this build defines
// SKYREACH_SIM_COMPILED for itself and for what links it: the headers then only declare them, and
// cpp/src/sim/ gives their one definition (the *_impl.hpp headers), compiled once.
#pragma once

#if defined(SKYREACH_SIM_COMPILED)
#define SKYREACH_SIM_LINKAGE
#else
#define SKYREACH_SIM_LINKAGE inline
#endif
