// Umbrella header: the whole skyreach core.
#pragma once

#include "adaptation.hpp"
#include "controller.hpp"
#include "filters.hpp"
#include "manifold.hpp"
#include "regressor.hpp"
#include "skyhook_target.hpp"
#include "status.hpp"
#include "types.hpp"
#include "validation.hpp"
