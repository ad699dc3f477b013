// The Dynamic-size controller types of either law, double and float (compiled_laws.hpp), compiled
// once for the skyreach_sim library: every target that links it (SKYREACH_DYNAMIC_LAWS_COMPILED)
// takes their configure() from here. Design-time code: CMakeLists.txt compiles this file at -O1.
#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>

namespace skyreach {
SKYREACH_DYNAMIC_LAW_SIZES(SKYREACH_DEFINE_COMPILED, Controller)
SKYREACH_DYNAMIC_LAW_SIZES(SKYREACH_DEFINE_COMPILED, ModelReferenceController)
}  // namespace skyreach
