// The SDOF controller types of either law, double and float (compiled_laws.hpp), compiled once for
// the skyreach_fixed_laws library, which the tests and benchmarks link (SKYREACH_FIXED_LAWS_COMPILED).
// Design-time code: CMakeLists.txt compiles this file at -O1.
#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>

namespace skyreach {
SKYREACH_SDOF_LAW_SIZES(SKYREACH_DEFINE_COMPILED, Controller)
SKYREACH_SDOF_LAW_SIZES(SKYREACH_DEFINE_COMPILED, ModelReferenceController)
}  // namespace skyreach
