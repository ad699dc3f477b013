// skyreach.Telemetry (bind_telemetry.cpp): a wait-free telemetry channel (telemetry.hpp) sized for
// one controller, which Controller.process(..., telemetry=t) and ModelReferenceController.process
// publish into after every step while other Python threads read it. Declared here for
// process_rows() (bind_common.hpp).
#pragma once

#include <pybind11/pybind11.h>

#include <atomic>
#include <memory>
#include <string>

#include <skyreach/telemetry.hpp>

#include "bind_errors.hpp"

namespace skyreach_py {

namespace py = pybind11;

// Values a Python frame holds: a-hat + sigma-hat + u, e.g. 36 DOF with full K, C, M and 36
// actuators. Only the configured part of a frame is copied.
inline constexpr int telemetry_capacity = 4096;
using TelemetryChannelPy =
    skyreach::TelemetryChannel<double, skyreach::Dynamic, skyreach::Dynamic, skyreach::Dynamic, telemetry_capacity>;

class Telemetry {
 public:
  Telemetry(Eigen::Index dofs, Eigen::Index actuators, Eigen::Index parameters)
      : channel_(std::make_unique<TelemetryChannelPy>()) {
    const skyreach::ConfigStatus s = channel_->configure(dofs, actuators, parameters);
    raise_if_error(s);
  }

  // ValueError unless c has the sizes this channel was made for.
  template <typename Ctl>
  void check_fits(const Ctl& c) const {
    if (c.dofs() == channel_->dofs() && c.actuators() == channel_->actuators() &&
        c.parameters() == channel_->parameters())
      return;
    throw py::value_error("telemetry: made for " +
                          sizes(channel_->dofs(), channel_->actuators(), channel_->parameters()) +
                          ", but this controller has " + sizes(c.dofs(), c.actuators(), c.parameters()) +
                          "; make a Telemetry(controller) for it");
  }

  // The channel is single-writer: a Writer claims it for one process() or publish() call and
  // refuses a second, concurrent one.
  class Writer {
   public:
    explicit Writer(Telemetry* t) : t_(t) {
      if (!t_) return;
      bool expected = false;
      if (!t_->writing_.compare_exchange_strong(expected, true))
        throw py::value_error(
            "telemetry: another process() or publish() is writing into this Telemetry; it takes one writer at a "
            "time (give each running controller its own)");
    }
    ~Writer() {
      if (t_) t_->writing_.store(false);
    }
    Writer(const Writer&) = delete;
    Writer& operator=(const Writer&) = delete;
    TelemetryChannelPy* channel() const { return t_ ? t_->channel_.get() : nullptr; }

   private:
    Telemetry* t_;
  };

  const TelemetryChannelPy& channel() const { return *channel_; }

 private:
  static std::string sizes(Eigen::Index n, Eigen::Index r, Eigen::Index p) {
    return std::to_string(n) + " DOF, " + std::to_string(r) + " actuators and " + std::to_string(p) + " parameters";
  }

  std::unique_ptr<TelemetryChannelPy> channel_;  // not movable: readers hold its address
  std::atomic<bool> writing_{false};
};

}  // namespace skyreach_py
