// Sensor faults beyond NaN and range (issue 10 item 4; sensor_faults.hpp): each detector on a
// realistic stream (10 Hz motion with noise, as a rig's gap sensor and geophone see it), its own
// status and counters, the safe output and held a-hat during the fault, recovery (the manifold and
// d' re-seated), the trip after disengage_after_faults, both laws, both precisions, and the
// configuration errors.
#include <cmath>
#include <cstdint>
#include <random>

#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>

#include "check.hpp"
#include "law_access.hpp"
#include "status_checks.hpp"

using namespace skyreach;
using skyreach_test::refused_on;

namespace {

constexpr double fs = 10000.0;
constexpr double two_pi = 6.283185307179586;

// One sample of a live rig: 10 Hz, 5 um gap and 4e-6 m/s geophone, with noise of several LSB.
struct Stream {
  std::mt19937 rng{11};
  std::normal_distribution<double> noise{0.0, 1.0};
  double d(long k) { return -5e-6 * std::sin(two_pi * 10.0 * static_cast<double>(k) / fs) + 2e-8 * noise(rng); }
  double g(long k) { return 4e-6 * std::cos(two_pi * 10.0 * static_cast<double>(k) / fs) + 3e-8 * noise(rng); }
};

template <class Config = SdofConfig>
Config detecting_config() {
  Config c = Config::paper(1);
  const auto one = [](double v) { return Eigen::VectorXd::Constant(1, v); };
  c.max_relative_displacement = one(5e-4);  // the paper's gap sensor: +/-10 V at 2e4 V/m
  c.max_geophone_velocity = one(0.05);
  c.clip_samples = 5;
  c.frozen_samples = 20;
  c.max_displacement_slew = one(0.05);  // m/s: ~160x the 10 Hz signal's peak rate, >> the noise
  c.max_geophone_slew = one(5.0);       // m/s^2: ~10^4 x the signal's, ~10^4 x the noise's increments
  c.disconnect_samples = 200;
  c.disconnect_geophone_range = 1e-8;  // m/s: below a live geophone's noise (3e-8 rms)
  c.disconnect_gap_range = 1e-6;       // m: the gap moves
  return c;
}

// The one loop of these tests: ctl (engaged first) steps `samples` samples of the live stream;
// `edit(k, d, g)` may change sample k before its step, `observe(k, status)` sees each result.
// SDOF controllers of either law (the model-reference one also gets a 10 Hz, 1e-6 m/s base velocity).
template <class Ctl, class Edit, class Observe>
void drive(Ctl& ctl, long samples, Edit&& edit, Observe&& observe) {
  Stream s;
  ctl.engage();
  Eigen::Matrix<double, 1, 1> d, g, v0;
  for (long k = 0; k < samples; ++k) {
    d(0) = s.d(k);
    g(0) = s.g(k);
    edit(k, d(0), g(0));
    v0(0) = 1e-6 * std::cos(two_pi * 10.0 * static_cast<double>(k) / fs);
    observe(k, skyreach_test::LawAccess<Ctl>::step(ctl, d, g, v0));
  }
}

const auto no_edit = [](long, double&, double&) {};

// What a fault episode did, seen from outside.
struct Episode {
  long first_fault = -1, last_fault = -1, recovered = -1;
  StepStatus kind = StepStatus::Ok;
  double max_output_during = 0.0;
  double max_estimate_change = 0.0;
  bool wrong_kind = false;
};

// Runs `warmup` live samples, then `fault_len` samples from `faulty(k, d, g)`, then live samples
// until recovery (or `tail` samples). The controller is engaged from the start.
template <class Ctl, class Faulty>
Episode run_episode(Ctl& ctl, StepStatus expected, long warmup, long fault_len, long tail, Faulty faulty) {
  Episode e;
  Eigen::Vector4d a0 = Eigen::Vector4d::Zero();  // a-hat when the fault is first detected
  const auto edit = [&](long k, double& d, double& g) {
    if (k >= warmup && k < warmup + fault_len) faulty(k - warmup, d, g);
  };
  drive(ctl, warmup + fault_len + tail, edit, [&](long k, StepStatus st) {
    if (is_fault(st)) {
      if (st != expected) e.wrong_kind = true;
      if (e.first_fault < 0) {
        e.first_fault = k;
        a0 = ctl.estimates().template cast<double>();  // held from here on (the latency before adapts)
      }
      e.last_fault = k;
      e.kind = st;
      e.max_output_during = std::max(e.max_output_during, std::abs(static_cast<double>(ctl.output()(0))));
      e.max_estimate_change =
          std::max(e.max_estimate_change, (ctl.estimates().template cast<double>() - a0).cwiseAbs().maxCoeff());
    } else if (k >= warmup + fault_len && e.first_fault >= 0 && e.recovered < 0) {
      e.recovered = k;
    }
  });
  return e;
}

template <class Ctl>
void check_detectors(const char* name) {
  std::printf("-- %s\n", name);
  using Config = typename Ctl::Config;
  const Config c = detecting_config<Config>();
  const long warm = 3000;
  {  // a clipped ADC: full scale for 50 samples (the jump there is a spike too: slew test off here)
    Config clip = c;
    clip.max_displacement_slew.setZero();
    Ctl ctl;
    CHECK(ctl.configure(clip).ok());
    const Episode e =
        run_episode(ctl, StepStatus::ClippedInput, warm, 50, 500, [](long, double& d, double&) { d = 5e-4; });
    CHECK(!e.wrong_kind);
    CHECK_EQ(e.first_fault, warm + 4);  // the 5th sample at full scale
    CHECK_EQ(e.last_fault, warm + 49);
    CHECK_EQ(e.recovered, warm + 50);    // the first sample back
    CHECK_EQ(e.max_output_during, 0.0);  // fault_output = Zero
    CHECK_EQ(e.max_estimate_change, 0.0);
    CHECK_EQ(ctl.counters().count(StepStatus::ClippedInput), 46u);
    CHECK_EQ(ctl.counters().episodes_of(StepStatus::ClippedInput), 1u);
    CHECK(ctl.all_states_finite());
  }
  {  // a frozen geophone: its last value repeated for 100 samples
    Ctl ctl;
    CHECK(ctl.configure(c).ok());
    double held = 0.0;
    const Episode e = run_episode(ctl, StepStatus::FrozenInput, warm, 100, 500, [&](long k, double&, double& g) {
      if (k == 0) held = g;
      g = held;
    });
    CHECK(!e.wrong_kind);
    CHECK_EQ(e.first_fault, warm + 19);  // the 20th identical reading
    CHECK_EQ(e.recovered, warm + 100);
    CHECK_EQ(e.max_estimate_change, 0.0);
  }
  {  // a one-sample spike on the gap sensor, then a glitch of 30 samples on the geophone
    Ctl ctl;
    CHECK(ctl.configure(c).ok());
    const Episode e =
        run_episode(ctl, StepStatus::SpikeInput, warm, 1, 500, [](long, double& d, double&) { d += 1e-4; });
    CHECK(!e.wrong_kind);
    CHECK_EQ(e.first_fault, warm);
    CHECK_EQ(e.last_fault, warm);  // the next sample is within slew of the last accepted one
    CHECK_EQ(e.max_estimate_change, 0.0);
    Ctl ctl2;
    CHECK(ctl2.configure(c).ok());
    const Episode e2 =
        run_episode(ctl2, StepStatus::SpikeInput, warm, 30, 500, [](long, double&, double& g) { g += 0.02; });
    CHECK(!e2.wrong_kind);
    CHECK_EQ(e2.first_fault, warm);
    CHECK_EQ(e2.last_fault, warm + 29);  // 0.02 m/s is 40 samples of slew at 5 m/s^2: never accepted
    CHECK_EQ(e2.recovered, warm + 30);
  }
  {  // a disconnected geophone: it reads 0 (with no noise) while the gap keeps moving
    Ctl ctl;
    CHECK(ctl.configure(c).ok());
    const Episode e =
        run_episode(ctl, StepStatus::GeophoneDisconnected, warm, 2000, 1000, [](long, double&, double& g) { g = 0.0; });
    // g = 0 repeated is a frozen reading too: the frozen detector sees it first.
    CHECK(e.first_fault >= warm && e.first_fault <= warm + 19);
    CHECK(e.recovered > warm + 2000 && e.recovered <= warm + 2000 + 2 * c.disconnect_samples);
    CHECK(ctl.counters().count(StepStatus::FrozenInput) > 1900u);
    CHECK_EQ(e.max_estimate_change, 0.0);

    // With only the disconnection detector: a geophone that reads a flat bias with tiny noise
    // (not bit-identical: not frozen) while the gap moves.
    Config only = c;
    only.frozen_samples = 0;
    Ctl ctl2;
    CHECK(ctl2.configure(only).ok());
    std::mt19937 rng(5);
    std::normal_distribution<double> tiny(0.0, 1e-10);
    const Episode e2 = run_episode(ctl2, StepStatus::GeophoneDisconnected, warm, 2000, 1000,
                                   [&](long, double&, double& g) { g = 1e-7 + tiny(rng); });
    CHECK(!e2.wrong_kind);
    CHECK(e2.first_fault >= warm && e2.first_fault <= warm + 2 * only.disconnect_samples);
    CHECK(e2.recovered > warm + 2000 && e2.recovered <= warm + 2000 + 2 * only.disconnect_samples);
    CHECK_EQ(e2.max_estimate_change, 0.0);
  }
  {  // a live stream with every detector on: no false alarm in 5 s
    Ctl ctl;
    CHECK(ctl.configure(c).ok());
    const Episode e = run_episode(ctl, StepStatus::Ok, 50000, 0, 0, no_edit);
    CHECK_EQ(e.first_fault, -1L);
    CHECK_EQ(ctl.counters().steps, 50000u);
  }
}

// Recovery re-seats: sigma-hat = 0 and d' = 0 on the first good sample after a long fault.
void check_reseat_on_recovery() {
  SdofConfig c = detecting_config();
  SdofController ctl;
  CHECK(ctl.configure(c).ok());
  double frozen_d = 0.0;
  const auto freeze = [&](long k, double& d, double&) {
    if (k == 3000) frozen_d = d;
    if (k >= 3000 && k < 4000) d = frozen_d;
  };
  drive(ctl, 6000, freeze, [&](long k, StepStatus st) {
    if (k == 4000) {
      CHECK(!is_fault(st));
      CHECK_EQ(ctl.sigma()(0), 0.0);
      CHECK_EQ(ctl.relative_velocity()(0), 0.0);
    }
  });
  CHECK(ctl.counters().count(StepStatus::FrozenInput) == 1000u - 19u);
}

// recovery_samples: after a sensor fault the law waits that many good samples at the safe output,
// a-hat held, with the filters and manifold running; then it resumes seated (sigma-hat = 0).
void check_recovery_period() {
  for (FaultOutput mode : {FaultOutput::Zero, FaultOutput::HoldLast}) {
    SdofConfig c = detecting_config();
    c.recovery_samples = 500;
    c.fault_output = mode;
    SdofController ctl;
    CHECK(ctl.configure(c).ok());
    double held_output = 0.0;
    Eigen::Vector4d a_fault = Eigen::Vector4d::Zero();
    long recovering = 0, first_recovering = -1, resumed = -1;
    bool output_safe = true, estimates_held = true;
    const auto freeze = [](long k, double&, double& g) {
      if (k >= 3000 && k < 3100) g = 1e-6;  // frozen geophone for 100 samples
    };
    drive(ctl, 6000, freeze, [&](long k, StepStatus st) {
      if (!is_fault(st) && st != StepStatus::Recovering) held_output = ctl.output()(0);  // the last good one
      if (st == StepStatus::FrozenInput) a_fault = ctl.estimates();
      if (st == StepStatus::Recovering) {
        if (first_recovering < 0) first_recovering = k;
        ++recovering;
        output_safe &= ctl.output()(0) == (mode == FaultOutput::Zero ? 0.0 : held_output);
        estimates_held &= ctl.estimates() == a_fault;
      } else if (first_recovering >= 0 && resumed < 0) {
        resumed = k;
        CHECK(!is_fault(st));
        CHECK_EQ(ctl.sigma()(0), 0.0);  // seated on the first sample after the recovery
      }
    });
    CHECK_EQ(first_recovering, 3100L);
    CHECK_EQ(recovering, 500L);
    CHECK_EQ(resumed, 3600L);
    CHECK(output_safe);
    CHECK(estimates_held);
    CHECK_EQ(ctl.counters().count(StepStatus::Recovering), 500u);
    CHECK(!is_fault(StepStatus::Recovering));
  }
  // A fault during the recovery restarts it; refused values name the field.
  SdofConfig c = detecting_config();
  c.recovery_samples = -1;
  SdofController ctl;
  CHECK(refused_on(ctl.configure(c), "recovery_samples"));
}

// disengage_after_faults: a long fault trips the law; engage() re-arms it.
void check_trip() {
  SdofConfig c = detecting_config();
  c.disengage_after_faults = 50;
  for (FaultOutput mode : {FaultOutput::Zero, FaultOutput::HoldLast}) {
    c.fault_output = mode;
    SdofController ctl;
    CHECK(ctl.configure(c).ok());
    double last_good = 0.0;
    long tripped_at = -1;
    const auto clip = [](long k, double& d, double&) {
      if (k >= 3000 && k < 3500) d = 5e-4;  // clipped for 500 samples (a spike first: the jump)
    };
    drive(ctl, 5000, clip, [&](long k, StepStatus st) {
      if (k == 2999) last_good = ctl.output()(0);
      if (k == 3010 && mode == FaultOutput::HoldLast) CHECK_EQ(ctl.output()(0), last_good);
      if (tripped_at < 0 && !ctl.engaged()) tripped_at = k;
      if (k > 3600) CHECK(st == StepStatus::Disengaged);
    });
    CHECK_EQ(tripped_at, 3000L + 49);  // the 50th faulted sample (spike, then clipped)
    CHECK_EQ(ctl.counters().trips, 1u);
    CHECK_EQ(ctl.output()(0), 0.0);
    ctl.engage();
    CHECK(!is_fault(ctl.step(Vector<double, 1>::Constant(1e-6), Vector<double, 1>::Zero())) && ctl.engaged());
    std::uint64_t total = 0;
    for (std::uint64_t n : ctl.counters().samples) total += n;
    CHECK_EQ(total, ctl.counters().steps);
    CHECK_EQ(ctl.counters().steps, 5001u);
  }
  // A law disengaged during a fault is not tripped by the rest of it (the fuzz harness's find).
  {
    SdofController ctl;
    CHECK(ctl.configure(c).ok());
    const auto clip = [&](long k, double& d, double&) {
      if (k >= 3000) d = 5e-4;
      if (k == 3020) ctl.disengage();  // 20 faulted samples, then disengaged by the user
    };
    drive(ctl, 3400, clip, [](long, StepStatus) {});
    CHECK_EQ(ctl.counters().trips, 0u);
    CHECK(!ctl.engaged());
  }
}

// The model-reference law: the same detectors on its gap sensor and geophone.
void check_model_reference() {
  ModelReferenceConfig<1, 1, 4> c = ModelReferenceConfig<1, 1, 4>::paper();
  c.law = detecting_config();
  c.law.max_displacement_slew.setZero();
  ModelReferenceController<double, 1, 1, 4> ctl;
  const ConfigStatus cs = ctl.configure(c);
  if (!CHECK(cs.ok())) std::printf("%s: %s\n", cs.field, cs.message);
  long first = -1;
  const auto clip = [](long k, double& d, double&) {
    if (k >= 3000 && k < 3100) d = -5e-4;
  };
  drive(ctl, 4000, clip, [&](long k, StepStatus st) {
    if (st == StepStatus::ClippedInput && first < 0) first = k;
  });
  CHECK_EQ(first, 3004L);
  CHECK_EQ(ctl.counters().count(StepStatus::ClippedInput), 96u);
  CHECK(ctl.all_states_finite());
}

void check_config_errors() {
  const SdofConfig base = detecting_config();
  SdofController ctl;
  struct Case {
    const char* field;
    void (*change)(SdofConfig&);
  };
  const Case cases[] = {
      {"clip_samples", [](SdofConfig& c) { c.clip_samples = -1; }},
      {"clip_fraction", [](SdofConfig& c) { c.clip_fraction = 1.5; }},
      {"clip_fraction", [](SdofConfig& c) { c.clip_fraction = std::nan(""); }},
      {"frozen_samples", [](SdofConfig& c) { c.frozen_samples = 1; }},
      {"max_displacement_slew", [](SdofConfig& c) { c.max_displacement_slew(0) = -1.0; }},
      {"max_geophone_slew", [](SdofConfig& c) { c.max_geophone_slew(0) = INFINITY; }},
      {"disconnect_samples", [](SdofConfig& c) { c.disconnect_samples = 1; }},
      {"disconnect_geophone_range", [](SdofConfig& c) { c.disconnect_geophone_range = 0.0; }},
      {"disconnect_gap_range", [](SdofConfig& c) { c.disconnect_gap_range = -1e-6; }},
      {"disengage_after_faults", [](SdofConfig& c) { c.disengage_after_faults = -3; }},
  };
  for (const Case& k : cases) {
    SdofConfig c = base;
    k.change(c);
    CHECK(refused_on(ctl.configure(c), k.field));
    CHECK(!ctl.configured());
  }
  // Dynamic sizes: a slew vector of the wrong length is refused; an empty one is off.
  DynamicConfig dc = DynamicConfig::paper(2);
  dc.max_displacement_slew = Eigen::VectorXd::Constant(3, 0.1);
  DynamicController dyn;
  CHECK(refused_on(dyn.configure(dc), "max_displacement_slew"));
  dc.max_displacement_slew.resize(0);
  CHECK(dyn.configure(dc).ok());
  // Float: a slew limit per sample that underflows float is refused.
  SdofConfig tiny = base;
  tiny.max_displacement_slew(0) = 1e-300;
  SdofControllerF f;
  CHECK(refused_on(f.configure(tiny), "max_displacement_slew"));
}

}  // namespace

int main() {
  check_detectors<SdofController>("double");
  check_detectors<SdofControllerF>("float");
  check_detectors<DynamicController>("dynamic");
  check_reseat_on_recovery();
  check_recovery_period();
  check_trip();
  check_model_reference();
  check_config_errors();
  return skyreach_test::check_summary("test_sensor_faults");
}
