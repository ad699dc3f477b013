// What a simulation records: the one list of its channels (name, width, unit, meaning) that the
// C++ result, the Python bindings, the Python Run, the stubs and the docs are all derived from, and
// the sink interface through which the closed loop hands each recorded row over.
//
// A row k holds the values at t_k = k / fs: the measurements, the controller's outputs of step k,
// and the true states before the integration of [t_k, t_k+1). With record_every = m only rows
// k = 0, m, 2m, ... are recorded (the same rows as in the full record).
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../status.hpp"

namespace skyreach::sim {

// How many columns a channel has.
enum class Width : std::uint8_t { One, Dofs, Actuators, Parameters };
// How a channel is stored: a real value (float64, or float32 with record_dtype = float32), a
// boolean or a small code. t is always float64: float32 cannot tell 1e-4 s steps apart after 30 min.
enum class ChannelKind : std::uint8_t { Real, Time, Bool, Code };

struct ChannelInfo {
  const char* name;
  Width width;
  ChannelKind kind;
  const char* unit;
  const char* description;
  bool model_reference_only;
};

// The channels, in record order: X(name, width, kind, unit, description, model_reference_only).
// The one list: the table below, the channel indices, SimulationResult's members and the bindings'
// and Python's names are all expanded from it.
// clang-format off
#define SKYREACH_RECORD_CHANNELS(X) \
  X(t, One, Time, "s", "time of the sample, t_k = k / fs", false) \
  X(base_displacement, Dofs, Real, "m", "base displacement x0", false) \
  X(base_velocity, Dofs, Real, "m/s", "base velocity x0'", false) \
  X(platform_displacement, Dofs, Real, "m", "platform displacement x (true)", false) \
  X(platform_velocity, Dofs, Real, "m/s", "platform velocity x' (true)", false) \
  X(measured_velocity, Dofs, Real, "m/s", "raw geophone after the ADC", false) \
  X(corrected_velocity, Dofs, Real, "m/s", "v-hat, the corrected geophone (eq. 15)", false) \
  X(relative_displacement, Dofs, Real, "m", "x - x0 (true)", false) \
  X(measured_relative_displacement, Dofs, Real, "m", "gap sensor after the ADC", false) \
  X(sigma, Dofs, Real, "m/s", "sigma-hat (eq. 16)", false) \
  X(control, Actuators, Real, "V", "controller output u, before the delay", false) \
  X(applied_control, Actuators, Real, "V", "DAC output applied over [t_k, t_k+1)", false) \
  X(params, Parameters, Real, "per N/V", "a-hat after step k (param_names)", false) \
  X(target_displacement, Dofs, Real, "m", "ideal skyhook xs (eq. 2)", false) \
  X(target_velocity, Dofs, Real, "m/s", "ideal skyhook xs'", false) \
  X(measured_base_velocity, Dofs, Real, "m/s", "the base sensor's reading", false) \
  X(regressor_displacement, Dofs, Real, "m", "regressor d (eq. 5)", false) \
  X(regressor_relative_velocity, Dofs, Real, "m/s", "regressor d'", false) \
  X(regressor_mass_signal, Dofs, Real, "m/s^2", "regressor mass signal (model-reaching: C-bar z - K-bar d; model-reference: x_r'')", false) \
  X(regressor_friction_signal, Dofs, Real, "1", "regressor sgn(d')", false) \
  X(reference_displacement, Dofs, Real, "m", "model-reference d_m = x_m - x0", true) \
  X(reference_velocity, Dofs, Real, "m/s", "model-reference x_m'", true) \
  X(engaged, One, Bool, "", "controller engaged", false) \
  X(status, One, Code, "", "StepStatus of step k", false) \
  X(fault, One, Code, "", "injected fault active at t_k: 1 + its index in the faults table (the lowest if several), 0: none", false)
// clang-format on

inline constexpr ChannelInfo record_channels[] = {
#define SKYREACH_CHANNEL_INFO(name, width, kind, unit, description, mr_only) \
  {#name, Width::width, ChannelKind::kind, unit, description, mr_only},
    SKYREACH_RECORD_CHANNELS(SKYREACH_CHANNEL_INFO)
#undef SKYREACH_CHANNEL_INFO
};
inline constexpr int channel_count = static_cast<int>(sizeof(record_channels) / sizeof(record_channels[0]));

// Channel indices, in record order: channel::sigma etc.
namespace channel {
enum : int {
#define SKYREACH_CHANNEL_INDEX(name, ...) name,
  SKYREACH_RECORD_CHANNELS(SKYREACH_CHANNEL_INDEX)
#undef SKYREACH_CHANNEL_INDEX
};
}  // namespace channel

// How a channel's values are held in memory (SimulationResult): t a vector of float64, the real
// channels (rows x columns) float64 matrices, the flags and codes small integers.
template <ChannelKind K>
struct ChannelStorage {
  using type = Eigen::MatrixXd;
};
template <>
struct ChannelStorage<ChannelKind::Time> {
  using type = Eigen::VectorXd;
};
template <>
struct ChannelStorage<ChannelKind::Bool> {
  using type = Eigen::Matrix<bool, Eigen::Dynamic, 1>;
};
template <>
struct ChannelStorage<ChannelKind::Code> {
  using type = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>;
};

inline int find_channel(const char* name) {
  for (int c = 0; c < channel_count; ++c)
    if (std::strcmp(record_channels[c].name, name) == 0) return c;
  return -1;
}

enum class RecordDtype : std::uint8_t { Float64 = 0, Float32 = 1 };
inline const char* to_string(RecordDtype d) { return d == RecordDtype::Float64 ? "float64" : "float32"; }
inline bool parse_record_dtype(const char* s, RecordDtype& out) {
  if (s == nullptr) return false;
  if (std::strcmp(s, "float64") == 0) return out = RecordDtype::Float64, true;
  if (std::strcmp(s, "float32") == 0) return out = RecordDtype::Float32, true;
  return false;
}

// Where each channel's values sit in a row (all as double), and which channels are recorded.
struct RecordLayout {
  Eigen::Index offset[channel_count] = {};
  Eigen::Index columns[channel_count] = {};
  bool recorded[channel_count] = {};
  Eigen::Index width = 0;  // doubles per row
  RecordDtype dtype = RecordDtype::Float64;

  // Bytes one recorded row takes in the chosen dtype.
  double row_bytes() const {
    double b = 0.0;
    for (int c = 0; c < channel_count; ++c) {
      if (!recorded[c]) continue;
      const ChannelKind k = record_channels[c].kind;
      const double size = k == ChannelKind::Bool || k == ChannelKind::Code          ? 1.0
                          : k == ChannelKind::Time || dtype == RecordDtype::Float64 ? 8.0
                                                                                    : 4.0;
      b += size * static_cast<double>(columns[c]);
    }
    return b;
  }
};

// Receives the recorded rows of a run. begin() is told the rows to come (ceil(N / record_every));
// write() gets row i's values (RecordLayout offsets, every channel present, as doubles) and may
// return false to stop the run (for example a full disk: the sink keeps its own error); end()
// gets the rows actually written (fewer if the run was stopped).
class RecordSink {
 public:
  virtual ~RecordSink() = default;
  virtual bool begin(const RecordLayout& layout, Eigen::Index rows) = 0;
  virtual bool write(Eigen::Index row, const double* values) = 0;
  virtual void end(Eigen::Index rows_written) = 0;
};

}  // namespace skyreach::sim
