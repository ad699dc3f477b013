// Umbrella header: the whole skyreach core.
#pragma once

#include "adaptation.hpp"
#include "adaptive_law.hpp"
#include "controller.hpp"
#include "filters.hpp"
#include "manifold.hpp"
#include "model_reference.hpp"
#include "reference_model.hpp"
#include "regressor.hpp"
#include "skyhook_target.hpp"
#include "status.hpp"
#include "types.hpp"
#include "validation.hpp"
