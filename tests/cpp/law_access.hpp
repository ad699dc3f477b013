// Both adaptive laws behind one interface, for the tests that run either: LawAccess<Ctl> gives the
// controller's Config, whether it is the model-reference law, its shared ControllerConfig, and
// step(ctl, d, g, v0), where the model-reaching law ignores the base velocity v0.
#pragma once

#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>

namespace skyreach_test {

template <class Ctl>
struct LawAccess;

template <typename S, int N, int R, int P>
struct LawAccess<skyreach::Controller<S, N, R, P>> {
  using Config = skyreach::ControllerConfig<N, R, P>;
  static constexpr bool model_reference = false;
  static Config& law(Config& c) { return c; }
  static const Config& law(const Config& c) { return c; }
  template <class V>
  static skyreach::StepStatus step(skyreach::Controller<S, N, R, P>& ctl, const V& d, const V& g, const V&) {
    return ctl.step(d, g);
  }
};

template <typename S, int N, int R, int P>
struct LawAccess<skyreach::ModelReferenceController<S, N, R, P>> {
  using Config = skyreach::ModelReferenceConfig<N, R, P>;
  static constexpr bool model_reference = true;
  static skyreach::ControllerConfig<N, R, P>& law(Config& c) { return c.law; }
  static const skyreach::ControllerConfig<N, R, P>& law(const Config& c) { return c.law; }
  template <class V>
  static skyreach::StepStatus step(skyreach::ModelReferenceController<S, N, R, P>& ctl, const V& d, const V& g,
                                   const V& v0) {
    return ctl.step(d, g, v0);
  }
};

}  // namespace skyreach_test
