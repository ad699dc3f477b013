// Umbrella header: the whole skyreach core, and its design-time stability oracles
// (design/stability.hpp; the real-time headers themselves do not include those).
#pragma once

#include "adaptation.hpp"
#include "adaptive_law.hpp"
#include "compiled_laws.hpp"
#include "controller.hpp"
#include "design/stability.hpp"
#include "filters.hpp"
#include "manifold.hpp"
#include "model_reference.hpp"
#include "reference_model.hpp"
#include "regressor.hpp"
#include "skyhook_target.hpp"
#include "status.hpp"
#include "telemetry.hpp"
#include "types.hpp"
#include "validation.hpp"
