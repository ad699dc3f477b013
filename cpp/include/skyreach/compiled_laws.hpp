// The controller types that a library may hold compiled: the SDOF and Dynamic sizes, in double and
// float, of either law (controller.hpp, model_reference.hpp). configure() and the design code behind
// it (filters, B+, the adaptation's checks) cost a few seconds of compile time per type and
// translation unit. A build that compiles them once (the skyreach_sim library, in
// cpp/src/compiled_laws_*.cpp) defines SKYREACH_CONTROLLERS_COMPILED for what links it, and the
// headers then only declare them (extern template). step() is a member template, compiled where it
// is called, so it is inlined into the caller's loop as before. Without the macro (the installed,
// header-only core) every type is compiled where it is used.
#pragma once

#include "types.hpp"

// X(Class, Scalar, NDof, NAct, NPar) for every compiled size of Class in precision Scalar; the one list.
#define SKYREACH_FOR_EACH_COMPILED_SIZE(X, Class, Scalar) \
  X(Class, Scalar, 1, 1, 4)                                \
  X(Class, Scalar, ::skyreach::Dynamic, ::skyreach::Dynamic, ::skyreach::Dynamic)
// ... in both precisions.
#define SKYREACH_FOR_EACH_COMPILED_LAW(X, Class)       \
  SKYREACH_FOR_EACH_COMPILED_SIZE(X, Class, double) \
  SKYREACH_FOR_EACH_COMPILED_SIZE(X, Class, float)

// In the headers, at namespace skyreach scope: the instantiation is compiled elsewhere.
#define SKYREACH_DECLARE_COMPILED(Class, Scalar, NDof, NAct, NPar) \
  extern template class Class<Scalar, NDof, NAct, NPar>;
// In the library's source, at namespace skyreach scope: compile it here.
#define SKYREACH_DEFINE_COMPILED(Class, Scalar, NDof, NAct, NPar) template class Class<Scalar, NDof, NAct, NPar>;
