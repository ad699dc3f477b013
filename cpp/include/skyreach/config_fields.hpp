// The one list of the controllers' configuration fields, and their fingerprint: one hash per field,
// so that a snapshot (snapshot.hpp) or a saved file refused for another configuration can name the
// field that differs.
//
// SKYREACH_CONTROLLER_CONFIG_FIELDS(X) calls X(name, member) for every field of ControllerConfig
// (adaptive_law.hpp): `name` as the Python bindings and the scenario keys (controller.<name>) spell
// it, `member` the expression that reads it from a config `c` (c.member). The model-reference
// controller's fingerprint is "law." + each of these, then SKYREACH_MODEL_REFERENCE_CONFIG_FIELDS.
// A field added to a config struct must be added here too: tests/python/test_snapshot.py checks
// the list against the bound ControllerConfig's properties and the scenario's controller.* keys.
// The order is part of the snapshot format (schema hash): append, and bump snapshot_format_version
// if a field is removed or reordered.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <type_traits>

#include <Eigen/Core>

#define SKYREACH_CONTROLLER_CONFIG_FIELDS(X)                            \
  X(sample_rate_hz, sample_rate_hz)                                     \
  X(target_frequency_hz, target_frequency_hz)                           \
  X(target_damping, target_damping)                                     \
  X(geophone_correction, geophone_correction)                           \
  X(geophone_frequency_hz, geophone_frequency_hz)                       \
  X(geophone_damping, geophone_damping)                                 \
  X(corrected_frequency_hz, corrected_frequency_hz)                     \
  X(corrected_damping, corrected_damping)                               \
  X(allow_unstable_geophone, allow_unstable_geophone)                   \
  X(relative_velocity_pole_hz, relative_velocity_pole_hz)               \
  X(stiffness_structure, structure.stiffness)                           \
  X(damping_structure, structure.damping)                               \
  X(mass_structure, structure.mass)                                     \
  X(friction_term, structure.friction)                                  \
  X(kd, kd)                                                             \
  X(B, B)                                                               \
  X(P, P)                                                               \
  X(initial_estimates, initial_estimates)                               \
  X(adaptation, adaptation)                                             \
  X(output_min, output_min)                                             \
  X(output_max, output_max)                                             \
  X(fault_output, fault_output)                                         \
  X(freeze_adaptation_when_saturated, freeze_adaptation_when_saturated) \
  X(reseat_after_fault, reseat_after_fault)                             \
  X(max_relative_displacement, max_relative_displacement)               \
  X(max_geophone_velocity, max_geophone_velocity)                       \
  X(max_base_velocity, max_base_velocity)                               \
  X(projection, projection)                                             \
  X(projection_min, projection_min)                                     \
  X(projection_max, projection_max)                                     \
  X(projection_radius, projection_radius)                               \
  X(projection_tolerance, projection_tolerance)                         \
  X(nominal_estimates, nominal_estimates)                               \
  X(dead_zone, dead_zone)                                               \
  X(leakage, leakage)                                                   \
  X(leakage_rate, leakage_rate)                                         \
  X(friction_boundary_layer, friction_boundary_layer)                   \
  X(clip_samples, clip_samples)                                         \
  X(clip_fraction, clip_fraction)                                       \
  X(frozen_samples, frozen_samples)                                     \
  X(max_displacement_slew, max_displacement_slew)                       \
  X(max_geophone_slew, max_geophone_slew)                               \
  X(disconnect_samples, disconnect_samples)                             \
  X(disconnect_geophone_range, disconnect_geophone_range)               \
  X(disconnect_gap_range, disconnect_gap_range)                         \
  X(disengage_after_faults, disengage_after_faults)                     \
  X(recovery_samples, recovery_samples)

// ModelReferenceConfig's own fields (model_reference.hpp); its `law` is the list above.
#define SKYREACH_MODEL_REFERENCE_CONFIG_FIELDS(X) X(tracking_bandwidth_hz, tracking_bandwidth_hz)

namespace skyreach {

#define SKYREACH_CONFIG_FIELD_NAME(name, member) #name,
inline constexpr const char* controller_config_fields[] = {
    SKYREACH_CONTROLLER_CONFIG_FIELDS(SKYREACH_CONFIG_FIELD_NAME)};
inline constexpr const char* model_reference_config_fields[] = {
    SKYREACH_MODEL_REFERENCE_CONFIG_FIELDS(SKYREACH_CONFIG_FIELD_NAME)};
#undef SKYREACH_CONFIG_FIELD_NAME

inline constexpr int controller_config_field_count =
    static_cast<int>(sizeof controller_config_fields / sizeof controller_config_fields[0]);
inline constexpr int model_reference_config_field_count =
    controller_config_field_count +
    static_cast<int>(sizeof model_reference_config_fields / sizeof model_reference_config_fields[0]);
// Room in a fingerprint for either controller's fields (even: a snapshot header has no padding).
inline constexpr int max_config_fields = (model_reference_config_field_count + 1) / 2 * 2;

// Which controller a fingerprint or a snapshot belongs to (the numbers are part of the format).
enum class SnapshotLaw : std::uint8_t {
  ModelReaching = 1,   // Controller (controller.hpp)
  ModelReference = 2,  // ModelReferenceController (model_reference.hpp)
};

inline const char* to_string(SnapshotLaw l) {
  switch (l) {
    case SnapshotLaw::ModelReaching: return "model_reaching";
    case SnapshotLaw::ModelReference: return "model_reference";
  }
  return "unknown";
}

inline int config_field_count(SnapshotLaw law) noexcept {
  return law == SnapshotLaw::ModelReference ? model_reference_config_field_count : controller_config_field_count;
}

// Field i of a law's fingerprint as the bindings spell it ("dead_zone"; for the model-reference
// controller "law.dead_zone" and "tracking_bandwidth_hz"), into buf.
inline void config_field_name(SnapshotLaw law, int i, char* buf, std::size_t size) noexcept {
  if (i < 0 || i >= config_field_count(law)) {
    std::snprintf(buf, size, "?");
  } else if (law == SnapshotLaw::ModelReaching) {
    std::snprintf(buf, size, "%s", controller_config_fields[i]);
  } else if (i < controller_config_field_count) {
    std::snprintf(buf, size, "law.%s", controller_config_fields[i]);
  } else {
    std::snprintf(buf, size, "%s", model_reference_config_fields[i - controller_config_field_count]);
  }
}

namespace fingerprint_detail {

inline constexpr std::uint64_t fnv_offset = 14695981039346656037ull;
inline constexpr std::uint64_t fnv_prime = 1099511628211ull;

// FNV-1a, 64 bit: simple, fast, no tables; good enough to tell configurations apart (not a
// protection against a forged file).
inline std::uint64_t fnv1a(std::uint64_t h, const void* p, std::size_t n) noexcept {
  const unsigned char* b = static_cast<const unsigned char*>(p);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= b[i];
    h *= fnv_prime;
  }
  return h;
}

inline std::uint64_t mix_double(std::uint64_t h, double x) noexcept {
  if (x == 0.0) x = 0.0;  // -0.0 == 0.0: the same setting
  return fnv1a(h, &x, sizeof x);
}
inline std::uint64_t mix_int(std::uint64_t h, std::int64_t x) noexcept { return fnv1a(h, &x, sizeof x); }

// The hash of one field's value: a number, a bool or an enum by value; a vector or matrix by its
// shape and entries (column-major), so that an empty vector ("the default") differs from any
// explicit one.
template <typename T>
std::uint64_t value_hash(const T& v) noexcept {
  std::uint64_t h = fnv_offset;
  if constexpr (std::is_base_of<Eigen::EigenBase<T>, T>::value) {
    h = mix_int(h, static_cast<std::int64_t>(v.rows()));
    h = mix_int(h, static_cast<std::int64_t>(v.cols()));
    for (Eigen::Index j = 0; j < v.cols(); ++j)
      for (Eigen::Index i = 0; i < v.rows(); ++i) h = mix_double(h, static_cast<double>(v(i, j)));
  } else if constexpr (std::is_floating_point<T>::value) {
    h = mix_double(h, static_cast<double>(v));
  } else if constexpr (std::is_enum<T>::value) {
    h = mix_int(h, static_cast<std::int64_t>(static_cast<std::underlying_type_t<T>>(v)));
  } else {
    static_assert(std::is_integral<T>::value, "a configuration field is a number, bool, enum or Eigen object");
    h = mix_int(h, static_cast<std::int64_t>(v));
  }
  return h;
}

inline std::uint32_t fold(std::uint64_t h) noexcept { return static_cast<std::uint32_t>(h ^ (h >> 32)); }

}  // namespace fingerprint_detail

// A configuration's fingerprint: the hash of every field, and of them all. A controller keeps the
// one of the configuration it was configured with (a few hundred bytes, not the configuration).
struct ConfigFingerprint {
  std::uint64_t config_hash = 0;  // over every field's 64-bit hash: equal iff the configurations are
  std::int32_t field_count = 0;
  std::uint32_t field[max_config_fields] = {};  // per field, folded to 32 bits: names the one that differs
};

// The fingerprint of a ControllerConfig (any sizes).
template <class Config>
ConfigFingerprint controller_config_fingerprint(const Config& c) noexcept {
  ConfigFingerprint f;
  std::uint64_t all = fingerprint_detail::fnv_offset;
  int i = 0;
#define SKYREACH_CONFIG_FIELD_HASH(name, member)                      \
  {                                                                   \
    const std::uint64_t h = fingerprint_detail::value_hash(c.member); \
    all = fingerprint_detail::fnv1a(all, &h, sizeof h);               \
    f.field[i++] = fingerprint_detail::fold(h);                       \
  }
  SKYREACH_CONTROLLER_CONFIG_FIELDS(SKYREACH_CONFIG_FIELD_HASH)
  f.config_hash = all;
  f.field_count = i;
  return f;
}

// The fingerprint of a ModelReferenceConfig: its law's fields, then its own.
template <class Config>
ConfigFingerprint model_reference_config_fingerprint(const Config& mr) noexcept {
  ConfigFingerprint f = controller_config_fingerprint(mr.law);
  std::uint64_t all = f.config_hash;
  int i = f.field_count;
  const Config& c = mr;
  SKYREACH_MODEL_REFERENCE_CONFIG_FIELDS(SKYREACH_CONFIG_FIELD_HASH)
#undef SKYREACH_CONFIG_FIELD_HASH
  f.config_hash = all;
  f.field_count = i;
  return f;
}

// The hash of a law's field list (names, in order): a snapshot written by a build with another list
// is refused as another format rather than misread.
inline std::uint64_t config_schema_hash(SnapshotLaw law) noexcept {
  using fingerprint_detail::fnv1a;
  std::uint64_t h = fingerprint_detail::fnv1a(fingerprint_detail::fnv_offset, &law, sizeof law);
  for (const char* name : controller_config_fields) h = fnv1a(h, name, std::strlen(name) + 1);
  if (law == SnapshotLaw::ModelReference)
    for (const char* name : model_reference_config_fields) h = fnv1a(h, name, std::strlen(name) + 1);
  return h;
}

}  // namespace skyreach
