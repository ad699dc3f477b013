// Issue 8, class 3: a controller validates its configuration in its own precision, and whenever
// step() returns a fault the output is exactly the safe output, in float and in double.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include <Eigen/Core>

#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>

#include "check.hpp"
#include "controller_fixtures.hpp"

using namespace skyreach;

namespace {

// Configures a fresh controller of type Ctl with cfg edited by `edit`; returns the status.
template <typename Ctl, typename Cfg, typename Edit>
ConfigStatus configure_with(Cfg cfg, Edit edit) {
  edit(cfg);
  Ctl c;
  return c.configure(cfg);
}

bool mentions(const ConfigStatus& s, const char* text) { return std::strstr(s.message, text) != nullptr; }

template <typename Ctl, typename Cfg, typename Edit>
void expect_float_refuses(const char* what, const Cfg& base, const char* field, Edit edit) {
  const ConfigStatus s = configure_with<Ctl>(base, edit);
  if (!CHECK(!s.ok())) {
    std::fprintf(stderr, "float accepted %s\n", what);
    return;
  }
  if (!CHECK(std::strcmp(s.field, field) == 0))
    std::fprintf(stderr, "%s: field '%s', expected '%s'\n", what, s.field, field);
  if (!CHECK(mentions(s, "float"))) std::fprintf(stderr, "%s: message does not name float: %s\n", what, s.message);
}

template <typename Ctl, typename Cfg, typename Edit>
void expect_accepts(const char* what, const Cfg& base, Edit edit) {
  const ConfigStatus s = configure_with<Ctl>(base, edit);
  if (!CHECK(s.ok())) std::fprintf(stderr, "refused %s: %s: %s\n", what, s.field, s.message);
}

// Every faulted step leaves exactly the safe output, whatever the arithmetic did before it failed.
template <typename Ctl>
void safe_output_holds(const char* name, SdofConfig cfg, long& faults) {
  const skyreach_test::InputStream in(20000, 1, 1e4);
  for (FaultOutput mode : {FaultOutput::Zero, FaultOutput::HoldLast}) {
    cfg.fault_output = mode;
    Ctl c;
    if (!CHECK(c.configure(cfg).ok())) return;
    c.engage();
    using V = Vector<double, 1>;
    bool safe = true;
    for (int k = 0; k < 20000; ++k) {
      const auto last_good = c.last_good_output();
      // Every 997th sample a large but plausible one (0.5 m, 5 m/s): T P Y^T sigma then overflows.
      const bool spike = k % 997 == 500;
      const StepStatus st = c.step(V::Constant(spike ? 0.5 : in.d(k, 0)), V::Constant(spike ? 5.0 : in.g(k, 0)));
      if (is_fault(st)) {
        ++faults;
        const auto expected = mode == FaultOutput::Zero ? decltype(last_good)::Zero() : last_good;
        safe = safe && c.output()(0) == expected(0) && c.last_good_output()(0) == last_good(0);
      }
      safe = safe && std::isfinite(static_cast<double>(c.output()(0))) && c.all_states_finite();
    }
    if (!CHECK(safe))
      std::fprintf(stderr, "%s: a fault left an unsafe output (mode %d)\n", name, static_cast<int>(mode));
  }
}

}  // namespace

int main() {
  using F = SdofControllerF;
  using D = SdofController;
  const SdofConfig paper = SdofConfig::paper();

  // ---- float refuses what overflows or underflows float, naming the field ----
  expect_float_refuses<F>("kd = 1e39", paper, "kd", [](SdofConfig& c) { c.kd(0, 0) = 1e39; });
  expect_float_refuses<F>("P = 1e300", paper, "P", [](SdofConfig& c) { c.P(0, 0) = 1e300; });
  expect_float_refuses<F>("P = 1e-50 (T P underflows)", paper, "P", [](SdofConfig& c) { c.P(3, 3) = 1e-50; });
  expect_float_refuses<F>("initial_estimates = 1e300", paper, "initial_estimates",
                          [](SdofConfig& c) { c.initial_estimates(0) = 1e300; });
  expect_float_refuses<F>("initial_estimates = 3e38 (within 2^10 of overflow)", paper, "initial_estimates",
                          [](SdofConfig& c) { c.initial_estimates(0) = 3e38; });
  expect_float_refuses<F>("output_max = 1e39", paper, "output_max", [](SdofConfig& c) { c.output_max(0) = 1e39; });
  expect_float_refuses<F>("B = 1e-39 (B+ overflows)", paper, "B", [](SdofConfig& c) { c.B(0, 0) = 1e-39; });
  expect_float_refuses<F>("corrected_frequency_hz = 1e-20 (C overflows)", paper, "corrected_frequency_hz",
                          [](SdofConfig& c) {
                            c.corrected_frequency_hz(0) = 1e-20;
                            c.allow_unstable_geophone = true;
                          });
  expect_float_refuses<F>("max_relative_displacement = 1e39", paper, "max_relative_displacement",
                          [](SdofConfig& c) { c.max_relative_displacement(0) = 1e39; });
  expect_float_refuses<F>("max_geophone_velocity = 1e-40", paper, "max_geophone_velocity",
                          [](SdofConfig& c) { c.max_geophone_velocity(0) = 1e-40; });
  {
    const ConfigStatus s = configure_with<F>(paper, [](SdofConfig& c) { c.kd(0, 0) = 1e39; });
    CHECK(s.code == ConfigCode::NotFinite);
    CHECK(mentions(s, "3.40282e+38"));  // the float limit, quoted
  }
  // The model-reference controller names its law's fields.
  {
    auto m = SdofModelReferenceConfig::paper();
    expect_float_refuses<SdofModelReferenceControllerF>("law.kd = 1e39", m, "law.kd",
                                                        [](SdofModelReferenceConfig& c) { c.law.kd(0, 0) = 1e39; });
    expect_float_refuses<SdofModelReferenceControllerF>(
        "law.max_base_velocity = 1e39", m, "law.max_base_velocity",
        [](SdofModelReferenceConfig& c) { c.law.max_base_velocity(0) = 1e39; });
  }

  // Each end of the actuator range is rounded inward to float, never to the nearest float outside
  // it (the fuzz harness's find: -0.0071267252787947655 against a bound of -0.0071267252250466076).
  {
    const double lo = -0.0071267252250466076, hi = 0.0031267252250466076;
    CHECK(static_cast<double>(static_cast<float>(lo)) < lo);  // nearest rounding lands outside
    SdofConfig cfg = paper;
    cfg.output_min(0) = lo;
    cfg.output_max(0) = hi;
    F c;
    CHECK(c.configure(cfg).ok());
    c.engage();
    Vector<double, 1> d, g;
    bool below = false, above = false, reached = false;
    for (int k = 0; k < 4000; ++k) {  // a large square wave: the output saturates at both ends
      d(0) = (k / 500) % 2 ? 5e-4 : -5e-4;
      g(0) = 0.0;
      c.step(d, g);
      const double u = static_cast<double>(c.output()(0));
      below = below || u < lo;
      above = above || u > hi;
      reached = reached || u <= lo + 1e-9 || u >= hi - 1e-9;
    }
    CHECK(!below && !above);
    CHECK(reached);  // the clamp was exercised
  }
  expect_float_refuses<F>("output range with no float strictly inside", paper, "output_max", [](SdofConfig& c) {
    c.output_min(0) = 0.0;
    c.output_max(0) = 1e-320;
  });

  // ---- double accepts the same values, and refuses what overflows double ----
  expect_accepts<D>("kd = 1e39 in double", paper, [](SdofConfig& c) { c.kd(0, 0) = 1e39; });
  expect_accepts<D>("P = 1e300 in double", paper, [](SdofConfig& c) { c.P(0, 0) = 1e300; });
  expect_accepts<D>("output_max = 1e39 in double", paper, [](SdofConfig& c) { c.output_max(0) = 1e39; });
  expect_accepts<F>("output_max = inf in float (no clamp)", paper,
                    [](SdofConfig& c) { c.output_max(0) = std::numeric_limits<double>::infinity(); });
  {
    const ConfigStatus s = configure_with<D>(paper, [](SdofConfig& c) { c.P(3, 3) = 1e-320; });
    CHECK(!s.ok() && std::strcmp(s.field, "P") == 0 && mentions(s, "double"));
    // fs = 1e40 Hz: every discretised coefficient ~ omega T is subnormal in float.
    const ConfigStatus r = configure_with<F>(paper, [](SdofConfig& c) { c.sample_rate_hz = 1e40; });
    CHECK(!r.ok() && r.code == ConfigCode::InvalidRange && mentions(r, "float"));
  }
  // Bounds: positive, finite, one per DOF (or empty for Dynamic).
  {
    CHECK(configure_with<D>(paper, [](SdofConfig& c) { c.max_relative_displacement(0) = 0.0; }).code ==
          ConfigCode::NotPositive);
    CHECK(configure_with<D>(paper, [](SdofConfig& c) {
            c.max_geophone_velocity(0) = std::numeric_limits<double>::quiet_NaN();
          }).code == ConfigCode::NotFinite);
    DynamicConfig dyn = DynamicConfig::paper(2);
    CHECK(dyn.max_relative_displacement.size() == 0);  // the default on every DOF
    DynamicController dc;
    CHECK(dc.configure(dyn).ok());
    CHECK(dc.max_relative_displacement().size() == 2 && dc.max_relative_displacement()(1) == 1.0);
    dyn.max_geophone_velocity = Eigen::VectorXd::Constant(3, 1.0);
    const ConfigStatus s = dc.configure(dyn);
    CHECK(s.code == ConfigCode::SizeMismatch && std::strcmp(s.field, "max_geophone_velocity") == 0);
  }

  // ---- the safe output holds on every fault, in float and double ----
  // Adaptation gains that overflow the law sooner or later (not frozen by saturation): every faulted
  // sample must show exactly the safe output, never the u computed before the update failed.
  long faults = 0;
  {
    SdofConfig c = paper;
    c.freeze_adaptation_when_saturated = false;
    c.P.diagonal() << 1e300, 1e300, 1e300, 1e300;
    safe_output_holds<D>("double, P = 1e300", c, faults);
    SdofConfig f = paper;
    f.freeze_adaptation_when_saturated = false;
    f.P.diagonal() << 1e37, 1e37, 1e37, 1e37;  // T P = 1e33: representable, but a-hat overflows float
    safe_output_holds<F>("float, P = 1e37", f, faults);
  }
  std::printf("faulted samples checked for the safe output: %ld\n", faults);
  CHECK(faults > 0);  // the gains really did overflow the law
  return skyreach_test::check_summary("config_precision");
}
