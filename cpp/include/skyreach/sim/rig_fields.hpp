// The rig's configuration as one list of scenario keys: what the rig FMU (cpp/fmu/rig_model.hpp)
// takes as parameters and what its exporter (python/skyreach/fmu.py, through the binding
// rig_field_names()) writes, in this order. Each entry is a scenario key and the SimulationConfig
// member behind it: the plant, sensors and excitation fields (their lists in plant.hpp, sensors.hpp
// and excitation.hpp), then what the rig takes from the rest of a scenario (SimulationConfig::rig()):
// the control rate, the skyhook target it simulates beside the platform, and the integrator, its
// substeps, the seed of its noise and the run's length (the time base of plant.stiffness_drift).
// The value references of the parameters are numbered by this order: append only.
#pragma once

#include "excitation.hpp"
#include "plant.hpp"
#include "sensors.hpp"
#include "simulation.hpp"

namespace skyreach::sim {

// Calls f(key, member) for entry `index` of the list on config c (a SimulationConfig, const or
// not); false past the end.
template <class Config, class F>
bool visit_rig_field(Config& c, unsigned index, F&& f) {
  unsigned k = 0;
#define SKYREACH_RIG_FIELD(key, member) \
  if (index == k++) {                   \
    f(key, c.member);                   \
    return true;                        \
  }
#define SKYREACH_RIG_PLANT_FIELD(name) SKYREACH_RIG_FIELD("plant." #name, plant.name)
#define SKYREACH_RIG_SENSOR_FIELD(name) SKYREACH_RIG_FIELD("sensors." #name, sensors.name)
#define SKYREACH_RIG_EXCITATION_FIELD(name) SKYREACH_RIG_FIELD("excitation." #name, excitation.name)
  SKYREACH_PLANT_CONFIG_FIELDS(SKYREACH_RIG_PLANT_FIELD)
  SKYREACH_SENSOR_CONFIG_FIELDS(SKYREACH_RIG_SENSOR_FIELD)
  SKYREACH_EXCITATION_CONFIG_FIELDS(SKYREACH_RIG_EXCITATION_FIELD)
  SKYREACH_RIG_FIELD("controller.sample_rate_hz", controller.sample_rate_hz)
  SKYREACH_RIG_FIELD("controller.target_frequency_hz", controller.target_frequency_hz)
  SKYREACH_RIG_FIELD("controller.target_damping", controller.target_damping)
  SKYREACH_RIG_FIELD("simulation.integrator", integrator)
  SKYREACH_RIG_FIELD("simulation.substeps", substeps)
  SKYREACH_RIG_FIELD("simulation.seed", seed)
  SKYREACH_RIG_FIELD("simulation.duration", duration)
#undef SKYREACH_RIG_EXCITATION_FIELD
#undef SKYREACH_RIG_SENSOR_FIELD
#undef SKYREACH_RIG_PLANT_FIELD
#undef SKYREACH_RIG_FIELD
  return false;
}

}  // namespace skyreach::sim
