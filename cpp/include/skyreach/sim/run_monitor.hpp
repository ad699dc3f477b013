// How a long simulation is watched and stopped from outside: the sample loops call keep_going()
// every `interval` samples (a few milliseconds of wall time) and stop when it returns false. The
// Python binding checks for Ctrl-C there; a C++ caller may report progress or enforce a deadline.
#pragma once

#include <Eigen/Core>

namespace skyreach::sim {

class RunMonitor {
 public:
  static constexpr Eigen::Index interval = 4096;  // samples between polls: ~5 ms at 1 us a sample
  virtual ~RunMonitor() = default;

  // `done` of `total` samples of the current pass are finished. false: stop now. Once it has said
  // stop it keeps saying so, so every later pass of the same run stops at once too.
  bool keep_going(Eigen::Index done, Eigen::Index total) {
    if (!stopped_ && !poll(done, total)) stopped_ = true;
    return !stopped_;
  }
  bool stopped() const { return stopped_; }

 protected:
  virtual bool poll(Eigen::Index done, Eigen::Index total) = 0;

 private:
  bool stopped_ = false;
};

// True when the loop at sample k of `total` should stop (polls only every RunMonitor::interval).
inline bool stop_requested(RunMonitor* monitor, Eigen::Index k, Eigen::Index total) {
  return monitor != nullptr && k % RunMonitor::interval == 0 && !monitor->keep_going(k, total);
}

}  // namespace skyreach::sim
