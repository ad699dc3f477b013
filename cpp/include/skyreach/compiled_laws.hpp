// The controller types that a library may hold compiled. configure() and the design code behind it
// (filters, B+, the adaptation's checks) cost seconds of compile time per type and translation unit;
// a build that compiles a group once defines its macro for what links it, and the headers then only
// declare those types (extern template):
//   SKYREACH_DYNAMIC_LAWS_COMPILED  Dynamic sizes, double and float, either law: the skyreach_sim
//                                   library (cpp/src/compiled_laws_dynamic.cpp), which the
//                                   simulator's loop, the bindings, the tests and benchmarks share
//   SKYREACH_FIXED_LAWS_COMPILED    the fixed sizes the tests and benchmarks build: the
//                                   skyreach_fixed_laws library (cpp/src/compiled_laws_sdof.cpp,
//                                   compiled_laws_mdof.cpp), which the bindings do not need
// step() is a member template, compiled where it is called, so it is inlined into the caller's
// loop as before. Without the macros (the installed, header-only core) every type is compiled
// where it is used.
#pragma once

#include "types.hpp"

// X(Class, Scalar, NDof, NAct, NPar); the one list of each group.
#define SKYREACH_DYNAMIC_LAW_SIZES(X, Class)                                      \
  X(Class, double, ::skyreach::Dynamic, ::skyreach::Dynamic, ::skyreach::Dynamic) \
  X(Class, float, ::skyreach::Dynamic, ::skyreach::Dynamic, ::skyreach::Dynamic)
#define SKYREACH_SDOF_LAW_SIZES(X, Class) \
  X(Class, double, 1, 1, 4)               \
  X(Class, float, 1, 1, 4)
// The benchmarks' multi-DOF cases (bench/bench_cases.hpp) and the allocation test's: 3 DOF with
// diagonal M, C, K and friction (12 parameters), 6 DOF symmetric with friction (69) and 8 or 6
// actuators (compiled_laws_mdof.cpp checks the counts against parameter_count()).
#define SKYREACH_MDOF_CONTROLLER_SIZES(X) \
  X(Controller, double, 3, 3, 12)         \
  X(Controller, float, 3, 3, 12)          \
  X(Controller, double, 6, 8, 69)         \
  X(Controller, float, 6, 8, 69)          \
  X(Controller, double, 6, 6, 69)         \
  X(Controller, float, 6, 6, 69)
#define SKYREACH_MDOF_MODEL_REFERENCE_SIZES(X) X(ModelReferenceController, float, 6, 8, 69)

// In the headers, at namespace skyreach scope: the instantiation is compiled elsewhere.
#define SKYREACH_DECLARE_COMPILED(Class, Scalar, NDof, NAct, NPar) \
  extern template class Class<Scalar, NDof, NAct, NPar>;
// In the library's sources, at namespace skyreach scope: compile it here.
#define SKYREACH_DEFINE_COMPILED(Class, Scalar, NDof, NAct, NPar) template class Class<Scalar, NDof, NAct, NPar>;
