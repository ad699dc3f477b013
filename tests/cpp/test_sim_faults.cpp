// Fault injection (sim/faults.hpp): each kind acts where faults.hpp says, on exactly the samples
// start <= t_k < start + duration, bit for bit; a run without faults is unchanged; the table is
// refused with the entry and field named; the rig's loop does not allocate with faults on.
#include <skyreach/sim/simulation.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "check.hpp"
#include "malloc_counter.hpp"

using namespace skyreach;
using namespace skyreach::sim;

namespace {

FaultConfig fault(FaultKind kind, FaultChannel channel, double start, double duration, double value = 0.0,
                  int index = 0) {
  FaultConfig f;
  f.kind = kind;
  f.channel = channel;
  f.index = index;
  f.start = start;
  f.duration = duration;
  f.value = value;
  return f;
}

// The error of validate_faults() for one table, at 10 kHz on 1 DOF / 1 actuator, a 25-s run.
ConfigStatus check(const std::vector<FaultConfig>& t) { return validate_faults(t, 1, 1, 1e4, 250000.0); }

bool refused(const std::vector<FaultConfig>& t, const char* field, const char* words) {
  const ConfigStatus s = check(t);
  const bool ok = !s.ok() && std::strcmp(s.field, field) == 0 && std::strstr(s.message, words) != nullptr;
  if (!ok) std::fprintf(stderr, "  expected %s (%s), got %s: %s\n", field, words, s.field, s.message);
  return ok;
}

void test_validation_names_the_entry_and_field() {
  using K = FaultKind;
  using C = FaultChannel;
  const FaultConfig good = fault(K::Bias, C::Gap, 1.0, 0.5, 1e-4);
  CHECK(check({good, fault(K::Spike, C::Geophone, 2.0, 1e-4, 1e-3), fault(K::Saturation, C::Actuator, 1.2, 0.1, -1.0),
               fault(K::Dropout, C::Gap, 1.5, 0.1), fault(K::Gain, C::Geophone, 3.0, 1.0, 0.0)})
            .ok());
  FaultConfig bad = good;
  bad.kind = static_cast<K>(9);
  CHECK(refused({good, bad}, "faults[1].kind", "dropout, stuck"));
  bad = good;
  bad.channel = static_cast<C>(7);
  CHECK(refused({bad}, "faults[0].channel", "gap, geophone or actuator"));
  CHECK(refused({good, fault(K::Bias, C::Geophone, 1.0, 0.5, 1.0, 1)}, "faults[1].index", "DOF 0..0"));
  CHECK(refused({fault(K::Dropout, C::Actuator, 1.0, 0.5, 0.0, -1)}, "faults[0].index", "actuators 0..0"));
  CHECK(refused({fault(K::Dropout, C::Gap, -1.0, 0.5)}, "faults[0].start", ">= 0"));
  CHECK(refused({fault(K::Dropout, C::Gap, std::nan(""), 0.5)}, "faults[0].start", ">= 0"));
  CHECK(refused({fault(K::Dropout, C::Gap, 25.0, 0.5)}, "faults[0].start", "end of the run"));
  CHECK(refused({fault(K::Dropout, C::Gap, 1.0, 0.0)}, "faults[0].duration", "> 0"));
  CHECK(refused({fault(K::Dropout, C::Gap, 1.0, INFINITY)}, "faults[0].duration", "> 0"));
  // 1.00002 s + 2e-5 s holds no sample t_k = k / 10 kHz.
  CHECK(refused({fault(K::Stuck, C::Gap, 1.00002, 2e-5)}, "faults[0].duration", "covers no control sample"));
  CHECK(refused({fault(K::Spike, C::Gap, 1.0, 2e-4, 1e-5)}, "faults[0].duration", "one control sample"));
  CHECK(refused({fault(K::Dropout, C::Gap, 1.0, 0.5, 1.0)}, "faults[0].value", "takes no value"));
  CHECK(refused({fault(K::Bias, C::Geophone, 1.0, 0.5, 0.0)}, "faults[0].value", "m/s"));
  CHECK(refused({fault(K::Gain, C::Gap, 1.0, 0.5, std::nan(""))}, "faults[0].value", "factor"));
  CHECK(refused({fault(K::Saturation, C::Actuator, 1.0, 0.5, 0.5)}, "faults[0].value", "+1"));
  // Overlap on one channel is refused (the later entry named); other channels may overlap, and
  // back to back is not an overlap.
  CHECK(refused({good, fault(K::Stuck, C::Gap, 1.4999, 0.2)}, "faults[1].start", "overlaps faults[0]"));
  CHECK(check({good, fault(K::Stuck, C::Gap, 1.5, 0.2), fault(K::Stuck, C::Geophone, 1.2, 0.2)}).ok());
  std::vector<FaultConfig> many(256, fault(K::Dropout, C::Actuator, 0.0, 1e-4));
  for (std::size_t i = 0; i < many.size(); ++i) many[i].start = 1e-4 * static_cast<double>(i);
  CHECK(refused(many, "faults", "at most 255"));
  many.pop_back();
  CHECK(check(many).ok());
  // The run's length is checked where it is known.
  CHECK(validate_faults({fault(K::Dropout, C::Gap, 30.0, 0.5)}, 1, 1, 1e4, std::nan("")).ok());
  SimulationConfig c = SimulationConfig::paper_10hz();
  c.faults = {good, fault(K::Dropout, C::Gap, 1.2, 0.1)};
  const ConfigStatus s = c.validate();
  CHECK(!s.ok() && std::strcmp(s.field, "faults[1].start") == 0);
  // The spans: t_k >= start (the engage_at rounding), a spike one sample.
  c.faults = {fault(K::Bias, C::Gap, 1.0, 0.5, 1e-4), fault(K::Spike, C::Gap, 2.00005, 1e-4, 1e-5)};
  const std::vector<FaultSpan> spans = c.fault_spans();
  CHECK_EQ(spans[0].first, 10000);
  CHECK_EQ(spans[0].end, 15000);
  CHECK_EQ(spans[1].first, 20001);
  CHECK_EQ(spans[1].end, 20002);
}

// The injector against its definitions, on a 16-bit +/-10 V converter with a sensor of gain 2e4.
void test_injector_semantics() {
  const Converter adc(16, 10.0);
  const double g = 2e4;
  FaultInjector inj;
  const std::vector<FaultConfig> table = {
      fault(FaultKind::Stuck, FaultChannel::Gap, 1e-3, 5e-4),                   // samples 10..14
      fault(FaultKind::Bias, FaultChannel::Gap, 2e-3, 2e-4, 1e-3),              // 20..21: beyond full scale
      fault(FaultKind::Gain, FaultChannel::Geophone, 1e-3, 3e-4, -0.5),         // 10..12
      fault(FaultKind::Saturation, FaultChannel::Geophone, 2e-3, 1e-4, -1.0),   // 20
      fault(FaultKind::Spike, FaultChannel::Gap, 3e-3, 1e-4, 3e-5),             // 30
      fault(FaultKind::Dropout, FaultChannel::Actuator, 1e-3, 2e-4),            // 10..11
      fault(FaultKind::Saturation, FaultChannel::Actuator, 1.5e-3, 1e-4, 1.0),  // 15
  };
  CHECK(inj.configure(table, 1, 1, 1e4).ok());
  const Converter dac(14, 10.0);
  inj.restart();
  double stuck = 0.0;
  for (Eigen::Index k = 0; k < 40; ++k) {
    inj.at(k);
    const double a = 1e-5 * std::sin(0.3 * static_cast<double>(k)), v = 2e-4 * std::cos(0.2 * static_cast<double>(k));
    const double d = inj.reading(FaultChannel::Gap, 0, a, adc, g);
    const double w = inj.reading(FaultChannel::Geophone, 0, v, adc, 5e3);
    const double u = inj.drive(0, 0.25 * static_cast<double>(k % 7) - 0.7, dac);
    const double d0 = adc(g * a) / g, w0 = adc(5e3 * v) / 5e3, u0 = dac(0.25 * static_cast<double>(k % 7) - 0.7);
    if (k == 10) stuck = d0;
    CHECK_EQ(d, k >= 10 && k < 15    ? stuck
                : k == 20 || k == 21 ? (adc.range() - adc.lsb()) / g
                : k == 30            ? adc(g * (a + 3e-5)) / g
                                     : d0);
    CHECK_EQ(w, k >= 10 && k < 13 ? adc(5e3 * (v * -0.5)) / 5e3 : k == 20 ? -adc.range() / 5e3 : w0);
    CHECK_EQ(u, k == 10 || k == 11 ? 0.0 : k == 15 ? dac.range() - dac.lsb() : u0);
    // The record's code: 1 + the lowest table index active.
    const int code = inj.active();
    CHECK_EQ(code, k >= 10 && k < 15 ? 1 : k == 15 ? 7 : k == 20 || k == 21 ? 2 : k == 30 ? 5 : 0);
  }
  CHECK(stuck != 0.0);
  // An empty table: the plain converters, bit for bit.
  FaultInjector none;
  CHECK(none.configure({}, 2, 1, 1e4).ok() && !none.enabled());
  none.at(5);
  CHECK_EQ(none.reading(FaultChannel::Geophone, 1, 1.234e-4, adc, 5e3), adc(5e3 * 1.234e-4) / 5e3);
  CHECK_EQ(none.drive(0, 3.3, dac), dac(3.3));
  CHECK_EQ(none.active(), 0);
}

SimulationConfig short_paper() {
  SimulationConfig c = SimulationConfig::paper_10hz();
  c.duration = 0.5;
  c.engage_at = 0.1;
  return c;
}

// Through run(): before a fault the records are those of the fault-free run bit for bit; on its
// samples the readings and the DAC are what faults.hpp defines; `fault` names the entry.
void test_closed_loop() {
  SimulationResult clean, faulty;
  const SimulationConfig base = short_paper();
  CHECK(run(base, clean).ok());
  SimulationConfig c = base;
  c.faults = {fault(FaultKind::Dropout, FaultChannel::Gap, 0.2, 0.01),                 // samples 2000..2099
              fault(FaultKind::Stuck, FaultChannel::Geophone, 0.25, 0.02),             // 2500..2699
              fault(FaultKind::Saturation, FaultChannel::Actuator, 0.3, 0.005, 1.0)};  // 3000..3049
  const ConfigStatus s = run(c, faulty);
  if (!CHECK(s.ok())) std::fprintf(stderr, "refused: %s: %s\n", s.field, s.message);
  if (faulty.t.size() != clean.t.size()) return;
  const Eigen::Index N = clean.t.size();
  // Up to the first fault, nothing differs.
  CHECK(faulty.measured_relative_displacement.topRows(2000) == clean.measured_relative_displacement.topRows(2000));
  CHECK(faulty.control.topRows(2000) == clean.control.topRows(2000));
  CHECK(faulty.measured_velocity.topRows(2000) == clean.measured_velocity.topRows(2000));
  CHECK((faulty.measured_relative_displacement.middleRows(2000, 100).array() == 0.0).all());
  CHECK(faulty.measured_relative_displacement(1999, 0) != 0.0 && faulty.measured_relative_displacement(2100, 0) != 0.0);
  CHECK((faulty.measured_velocity.middleRows(2500, 200).array() == faulty.measured_velocity(2500, 0)).all());
  CHECK(faulty.measured_velocity(2700, 0) != faulty.measured_velocity(2500, 0));
  const double rail = c.sensors.dac().range() - c.sensors.dac().lsb();
  CHECK((faulty.applied_control.middleRows(3000, 50).array() == rail).all());
  CHECK(faulty.applied_control(2999, 0) != rail && faulty.applied_control(3050, 0) != rail);
  // The `fault` channel: 1 + the index, on exactly the fault's samples.
  int mismatches = 0;
  for (Eigen::Index k = 0; k < N; ++k) {
    const int want = k >= 2000 && k < 2100 ? 1 : k >= 2500 && k < 2700 ? 2 : k >= 3000 && k < 3050 ? 3 : 0;
    mismatches += faulty.fault(k) != want;
    mismatches += clean.fault(k) != 0;
  }
  CHECK_EQ(mismatches, 0);
  // The saturation burst moves the platform: the rig really received it.
  CHECK(std::abs(faulty.platform_displacement(3100, 0) - clean.platform_displacement(3100, 0)) > 1e-5);
}

// The rig's per-sample loop with a fault table allocates nothing.
void test_no_allocation() {
  SimulationConfig c = short_paper();
  c.faults = {fault(FaultKind::Stuck, FaultChannel::Gap, 0.01, 0.01),
              fault(FaultKind::Bias, FaultChannel::Geophone, 0.015, 0.01, 1e-4),
              fault(FaultKind::Gain, FaultChannel::Actuator, 0.02, 0.01, 0.5)};
  Rig rig;
  CHECK(rig.configure(c.rig()).ok());
  const double x = 0.0, v = 0.0;
  double u = 0.5;
  rig.start(&x, &v);
  skyreach_test::start_counting();
  double sum = 0.0;
  for (int k = 0; k < 400; ++k) {
    rig.sense(&x, &v);
    sum += rig.gap()(0) + rig.geophone()(0) + rig.active_fault();
    rig.actuate(&u);
    rig.advance(&x, &v, &x, &v);
  }
  CHECK_EQ(skyreach_test::stop_counting(), 0u);
  CHECK(std::isfinite(sum));
  CHECK_EQ(rig.sample(), 400);
}

}  // namespace

int main() {
  test_validation_names_the_entry_and_field();
  test_injector_semantics();
  test_closed_loop();
  test_no_allocation();
  return check_summary("test_sim_faults");
}
