// The double controller types of compiled_laws.hpp (either law, SDOF and Dynamic sizes), compiled once
// for the skyreach_sim library: every target that links it (SKYREACH_CONTROLLERS_COMPILED) takes
// their configure() from here. Design-time code: CMakeLists.txt compiles this file at -O1.
#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>

namespace skyreach {
SKYREACH_FOR_EACH_COMPILED_SIZE(SKYREACH_DEFINE_COMPILED, Controller, double)
SKYREACH_FOR_EACH_COMPILED_SIZE(SKYREACH_DEFINE_COMPILED, ModelReferenceController, double)
}  // namespace skyreach
