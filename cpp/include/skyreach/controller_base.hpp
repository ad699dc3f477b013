// The public face the two adaptive controllers share (AdaptiveControllerBase): engagement, the
// results of the last step and the configuration facts, forwarded to their AdaptiveLaw.
#pragma once

#include <Eigen/Core>

#include "adaptation.hpp"
#include "adaptive_law.hpp"
#include "filters.hpp"
#include "regressor.hpp"
#include "skyhook_target.hpp"
#include "status.hpp"
#include "types.hpp"

namespace skyreach {

// Each controller derives from it and adds its own s (sigma()), configure(), reset() and step().
template <typename Scalar, int NDof, int NAct, int NPar>
class AdaptiveControllerBase {
 public:
  using DofVec = Vector<Scalar, NDof>;
  using ActVec = Vector<Scalar, NAct>;
  using ParamVec = Vector<Scalar, NPar>;

  bool configured() const { return law_.configured(); }

  // Engages the adaptive law at the next step(); the controller's composite error is seated so
  // that it is exactly 0 at that sample (the paper's transient guarantee).
  void engage() noexcept { law_.engage(); }
  // Output zero, estimates held; filters and the controller's own states keep running.
  void disengage() noexcept { law_.disengage(); }
  bool engaged() const { return law_.engaged(); }

  // ---- results of the last step ----
  const ActVec& output() const { return law_.output(); }  // u, actuator commands (clamped)
  // The last output applied while engaged and fault-free (what fault_output = HoldLast holds).
  const ActVec& last_good_output() const { return law_.last_good_output(); }
  const DofVec& corrected_velocity() const { return law_.corrected_velocity(); }        // v-hat
  const DofVec& relative_velocity() const { return law_.signals().relative_velocity; }  // estimated d'
  const ParamVec& estimates() const { return law_.estimates(); }  // a-hat (to change it: set_estimates())
  const RegressorSignals<Scalar, NDof>& regressor_signals() const { return law_.signals(); }
  StepStatus status() const { return law_.status(); }
  // Samples per status, runs of each, trips, and the sample index (status.hpp).
  const StepCounters& counters() const { return law_.counters(); }

  // ---- configuration facts ----
  Eigen::Index dofs() const { return law_.dofs(); }
  Eigen::Index actuators() const { return law_.actuators(); }
  Eigen::Index parameters() const { return law_.regressor().parameters(); }
  double sample_rate_hz() const { return law_.sample_rate_hz(); }
  const Regressor<Scalar, NDof, NPar>& regressor() const { return law_.regressor(); }
  // The update of eq. (12) with its robust options as configured (projection set, leakage).
  const GradientAdaptation<Scalar, NPar>& adaptation_law() const { return law_.adaptation_law(); }
  const Matrix<Scalar, NAct, NDof>& B_pinv() const { return law_.B_pinv(); }
  // Plausible input ranges as configured (the defaults filled in), per DOF, in Scalar.
  const DofVec& max_relative_displacement() const { return law_.max_relative_displacement(); }
  const DofVec& max_geophone_velocity() const { return law_.max_geophone_velocity(); }
  const DofVec& max_base_velocity() const { return law_.max_base_velocity(); }
  const FilterBank<Scalar, 2, NDof>& correction_filter() const { return law_.correction_filter(); }
  const FilterBank<Scalar, 1, NDof>& relative_velocity_estimator() const { return law_.relative_velocity_estimator(); }
  // The skyhook target of DOF i (the model-reference controller's reference model).
  const SkyhookTarget& target(Eigen::Index i) const { return law_.target(i); }

  // ---- warm start (snapshot helper's block; snapshot.hpp, README "Snapshots and warm start") ----
  // Sets a-hat, e.g. to estimates learned in an earlier run: p finite entries that fit Scalar and,
  // with a projection, lie in its set; refused otherwise (field "estimates", a-hat unchanged).
  // noexcept, no allocation. Set while disengaged, the next engage() is bumpless: the error is
  // seated at 0 (sigma-hat = 0), so the first engaged output is B+ Y a-hat, what the estimates imply.
  template <typename A>
  ConfigStatus set_estimates(const Eigen::MatrixBase<A>& a) noexcept {
    return law_.set_estimates(a);
  }

 protected:
  using Law = AdaptiveLaw<Scalar, NDof, NAct, NPar>;
  AdaptiveControllerBase() = default;
  // The shared law's states, for the controllers' visit_state().
  template <class V>
  void visit_law_state(V&& v) {
    law_.visit_state(v);
  }
  // ---- end of the snapshot block ----
  Law law_;
};

}  // namespace skyreach
