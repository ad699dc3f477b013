// Umbrella header: the whole real-time core (everything step() and configure() need), every header
// of this directory (tests/test_headers.py checks that). The design-time oracles are not part of it:
// include <skyreach/design/stability.hpp> for those.
#pragma once

#include "adaptation.hpp"
#include "adaptive_law.hpp"
#include "compiled_laws.hpp"
#include "config.hpp"
#include "config_fields.hpp"
#include "controller.hpp"
#include "controller_base.hpp"
#include "filters.hpp"
#include "manifold.hpp"
#include "model_reference.hpp"
#include "reference_model.hpp"
#include "regressor.hpp"
#include "sample_count.hpp"
#include "sensor_faults.hpp"
#include "skyhook_target.hpp"
#include "snapshot.hpp"
#include "status.hpp"
#include "telemetry.hpp"
#include "types.hpp"
#include "validation.hpp"
#include "version.hpp"
