// The multi-DOF fixed-size controller types of compiled_laws.hpp (the benchmarks' and the
// allocation test's), compiled once for the skyreach_fixed_laws library (see compiled_laws_sdof.cpp).
#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>

namespace skyreach {
static_assert(parameter_count(3, Structure::Diagonal, Structure::Diagonal, Structure::Diagonal, true) == 12,
              "compiled_laws.hpp: 3-DOF diagonal M, C, K with friction");
static_assert(parameter_count(6, Structure::Symmetric, Structure::Symmetric, Structure::Symmetric, true) == 69,
              "compiled_laws.hpp: 6-DOF symmetric M, C, K with friction");
SKYREACH_MDOF_CONTROLLER_SIZES(SKYREACH_DEFINE_COMPILED)
SKYREACH_MDOF_MODEL_REFERENCE_SIZES(SKYREACH_DEFINE_COMPILED)
}  // namespace skyreach
