// The closed-loop runner: the computation delay really delays, seeds reproduce runs, the controller
// engages at the right sample with sigma = 0, result shapes, recorded records, and the dotted field
// names of configuration errors.
#include <skyreach/sim/simulation.hpp>

#include <cmath>
#include <cstring>
#include <string>

#include "check.hpp"

using namespace skyreach;
using namespace skyreach::sim;

namespace {

SimulationConfig short_paper(double duration = 0.6, double engage_at = 0.2) {
  SimulationConfig c = SimulationConfig::paper_10hz();
  c.duration = duration;
  c.engage_at = engage_at;
  return c;
}

Eigen::Index first_nonzero(const Eigen::MatrixXd& m) {
  for (Eigen::Index k = 0; k < m.rows(); ++k)
    if (m(k, 0) != 0.0) return k;
  return -1;
}

void test_delay() {
  SimulationConfig off = short_paper();
  off.engage_at = -1.0;
  SimulationResult passive;
  if (!CHECK(run(off, passive).ok())) return;
  for (int d : {0, 1, 3}) {
    SimulationConfig c = short_paper();
    c.sensors.delay_samples = d;
    SimulationResult r;
    if (!CHECK(run(c, r).ok())) return;
    // The command applied over [t_k, t_k+1) is the DAC of the one computed at t_{k-d}.
    const Converter dac = c.sensors.dac();
    double mismatch = 0.0;
    for (Eigen::Index k = 0; k < r.t.size(); ++k) {
      const double expected = k >= d ? dac(r.control(k - d, 0)) : 0.0;
      mismatch = std::max(mismatch, std::abs(r.applied_control(k, 0) - expected));
    }
    CHECK_EQ(mismatch, 0.0);
    // The first non-zero command reaches the DAC d samples later ...
    const Eigen::Index kc = first_nonzero(r.control), ka = first_nonzero(r.applied_control);
    CHECK(kc >= r.engage_index);
    CHECK_EQ(ka - kc, d);
    // ... and the plant: identical to the never-engaged run up to t_{ka}, different from t_{ka+1}.
    CHECK_EQ((r.platform_velocity.topRows(ka + 1) - passive.platform_velocity.topRows(ka + 1)).cwiseAbs().maxCoeff(),
             0.0);
    CHECK(r.platform_velocity(ka + 1, 0) != passive.platform_velocity(ka + 1, 0));
  }
}

bool same(const SimulationResult& a, const SimulationResult& b) {
  return a.t == b.t && a.base_displacement == b.base_displacement && a.base_velocity == b.base_velocity &&
         a.platform_displacement == b.platform_displacement && a.platform_velocity == b.platform_velocity &&
         a.measured_velocity == b.measured_velocity && a.corrected_velocity == b.corrected_velocity &&
         a.measured_relative_displacement == b.measured_relative_displacement && a.sigma == b.sigma &&
         a.control == b.control && a.applied_control == b.applied_control && a.params == b.params &&
         a.target_velocity == b.target_velocity && a.engaged == b.engaged && a.status == b.status;
}

void test_seeds() {
  SimulationConfig c = short_paper();
  SimulationResult a, b, other;
  if (!CHECK(run(c, a).ok() && run(c, b).ok())) return;
  CHECK(same(a, b));
  c.seed = 2;
  if (!CHECK(run(c, other).ok())) return;
  CHECK(!same(a, other));
  CHECK((a.measured_velocity - other.measured_velocity).cwiseAbs().maxCoeff() > 0.0);  // sensor noise
  CHECK((a.base_displacement - other.base_displacement).cwiseAbs().maxCoeff() > 0.0);  // ambient
  // The seed drives only the random parts: without them two seeds give the same run.
  SimulationConfig q = short_paper();
  q.excitation.ambient_rms = 0.0;
  q.sensors.gap_noise_density = q.sensors.geophone_noise_density = 0.0;
  SimulationResult q1, q2;
  q.seed = 5;
  CHECK(run(q, q1).ok());
  q.seed = 6;
  CHECK(run(q, q2).ok());
  CHECK(same(q1, q2));
  // Streams are independent: the sensor noise level does not change the base-motion realisation.
  SimulationConfig n = short_paper();
  n.sensors.gap_noise_density *= 3.0;
  SimulationResult r3;
  CHECK(run(n, r3).ok());
  CHECK(r3.base_displacement == a.base_displacement);
}

void test_engage() {
  const double fs = 1e4;
  struct Case {
    double engage_at;
    Eigen::Index expected;
  };
  const Case cases[] = {{0.25, 2500}, {0.25003, 2501}, {0.0, 0}, {-1.0, -1}, {0.7, -1}, {0.6, -1}, {0.59995, 6000 - 0}};
  for (const Case& cs : cases) {
    SimulationConfig c = short_paper(0.6, cs.engage_at);
    SimulationResult r;
    if (!CHECK(run(c, r).ok())) return;
    CHECK_EQ(r.t.size(), 6000);
    const Eigen::Index expected = cs.expected >= r.t.size() ? -1 : cs.expected;
    CHECK_EQ(r.engage_index, expected);
    for (Eigen::Index k = 0; k < r.t.size(); ++k) {
      const bool on = expected >= 0 && k >= expected;
      if (r.engaged(k) != on) {
        CHECK(false);
        break;
      }
      const StepStatus st = static_cast<StepStatus>(r.status(k));
      if (on ? st == StepStatus::Disengaged : st != StepStatus::Disengaged) {
        CHECK(false);
        break;
      }
    }
    if (expected > 0) {
      CHECK_EQ(r.sigma(expected, 0), 0.0);  // seated: sigma = 0 exactly at engage
      CHECK(r.sigma(expected - 1, 0) != 0.0);
      CHECK_NEAR(r.t(expected), static_cast<double>(expected) / fs, 1e-15);
      CHECK(r.t(expected) >= cs.engage_at && r.t(expected - 1) < cs.engage_at);
      CHECK_EQ(r.control.topRows(expected).cwiseAbs().maxCoeff(), 0.0);  // nothing before
    }
  }
}

void test_shapes() {
  SimulationConfig c = short_paper(0.00015, -1.0);  // 1.5 samples: t_k < duration
  SimulationResult r;
  if (!CHECK(run(c, r).ok())) return;
  CHECK_EQ(r.t.size(), 2);
  c = short_paper(0.3);
  if (!CHECK(run(c, r).ok())) return;
  const Eigen::Index N = 3000;
  for (const Eigen::MatrixXd* m :
       {&r.base_displacement, &r.base_velocity, &r.platform_displacement, &r.platform_velocity, &r.measured_velocity,
        &r.corrected_velocity, &r.relative_displacement, &r.measured_relative_displacement, &r.sigma,
        &r.target_displacement, &r.target_velocity, &r.control, &r.applied_control}) {
    CHECK_EQ(m->rows(), N);
    CHECK_EQ(m->cols(), 1);
    CHECK(m->allFinite());
  }
  CHECK_EQ(r.params.rows(), N);
  CHECK_EQ(r.params.cols(), 4);
  CHECK_EQ(r.engaged.size(), N);
  CHECK_EQ(r.status.size(), N);
  CHECK(r.param_names.size() == 4 && r.param_names[0] == "k" && r.param_names[3] == "f");
  CHECK_REL(r.true_params(0), 1.0 * std::pow(2 * pi * 12.0, 2), 1e-12);
  CHECK_REL(r.true_params(1), 2 * 0.03 * 2 * pi * 12.0, 1e-12);
  CHECK_EQ(r.true_params(2), 1.0);
  CHECK_EQ(r.true_params(3), 0.004);
  CHECK_NEAR(r.t(N - 1), (N - 1) / 1e4, 1e-15);
  // Rows hold the values at t_k: the relative displacement is x - x0 at the same instant.
  CHECK_EQ((r.relative_displacement - (r.platform_displacement - r.base_displacement)).cwiseAbs().maxCoeff(), 0.0);
  // Platform and target start moving with the base.
  CHECK_EQ(r.platform_velocity(0, 0), r.base_velocity(0, 0));
  CHECK_EQ(r.target_displacement(0, 0), r.base_displacement(0, 0));
}

void test_recorded() {
  SimulationConfig c = SimulationConfig::paper_10hz();
  c.excitation.kind = ExcitationKind::Recorded;
  c.engage_at = 0.5;
  const Eigen::Index N = 12000;
  Eigen::MatrixXd rec(N, 1);
  for (Eigen::Index k = 0; k < N; ++k) rec(k, 0) = 5e-6 * std::sin(2 * pi * 10.0 * static_cast<double>(k) / 1e4);
  SimulationResult r;
  if (!CHECK(run(c, r, &rec).ok())) return;
  CHECK_EQ(r.t.size(), N);  // the record sets the length, not duration
  CHECK_EQ(r.engage_index, 5000);
  CHECK_NEAR((r.base_displacement - rec).cwiseAbs().maxCoeff(), 0.0, 2e-7);  // + ambient
  // The same motion generated as a sine gives the same run (ambient and noise seeds included).
  SimulationConfig s = SimulationConfig::paper_10hz();
  s.duration = 1.2;
  s.engage_at = 0.5;
  SimulationResult rs;
  if (!CHECK(run(s, rs).ok())) return;
  CHECK_NEAR((r.platform_velocity - rs.platform_velocity).cwiseAbs().maxCoeff(), 0.0, 1e-12);
  CHECK_NEAR((r.base_velocity - rs.base_velocity).cwiseAbs().maxCoeff(), 0.0, 1e-12);
}

bool field_is(const ConfigStatus& s, const char* field, const char* in_message = nullptr) {
  const bool ok = !s.ok() && std::strcmp(s.field, field) == 0 && std::strlen(s.message) > 10 &&
                  (in_message == nullptr || std::strstr(s.message, in_message) != nullptr);
  if (!ok) std::fprintf(stderr, "expected an error on %s, got '%s: %s'\n", field, s.field, s.message);
  return ok;
}

void test_validation() {
  SimulationResult r;
  SimulationConfig c = SimulationConfig::paper_10hz();
  CHECK(c.validate().ok());
  c.controller.kd(0, 0) = -1.0;
  CHECK(field_is(run(c, r), "controller.kd"));
  CHECK_EQ(r.t.size(), 0);
  c = SimulationConfig::paper_10hz();
  c.controller.geophone_correction = false;  // raw 5 Hz geophone violates eq. (17)
  CHECK(field_is(c.validate(), "controller.geophone_frequency_hz", "(17)"));
  c.controller.allow_unstable_geophone = true;
  CHECK(c.validate().ok());
  c = SimulationConfig::paper_10hz();
  c.controller = DynamicConfig::paper(2);
  CHECK(field_is(c.validate(), "controller.target_frequency_hz"));
  c = SimulationConfig::paper_10hz();
  c.plant.B = Eigen::MatrixXd::Ones(1, 2);
  CHECK(field_is(c.validate(), "controller.B"));
  c = SimulationConfig::paper_10hz();
  c.plant.M(0, 0) = 0.0;
  CHECK(field_is(c.validate(), "plant.M"));
  c = SimulationConfig::paper_10hz();
  c.substeps = 0;
  CHECK(field_is(c.validate(), "simulation.substeps"));
  c.substeps = 2;
  CHECK(c.validate().ok());  // the exact integrator takes no RK4 steps on paper-10hz
  c.integrator = Integrator::Rk4;
  CHECK(field_is(c.validate(), "simulation.substeps", "substeps >= 4"));
  c.substeps = 4;
  CHECK(c.validate().ok());
  c = SimulationConfig::paper_10hz();
  c.plant.friction_model = FrictionModel::Stribeck;
  c.plant.smoothing_velocity = 1e-9;  // a stiff regularisation needs a finer step
  CHECK(field_is(c.validate(), "simulation.substeps", "smoothing_velocity"));
  c = SimulationConfig::paper_10hz();
  c.duration = 0.0;
  CHECK(field_is(c.validate(), "simulation.duration"));
  c.duration = 1e9;
  CHECK(field_is(c.validate(), "simulation.duration"));
  c = SimulationConfig::paper_10hz();
  c.engage_at = std::nan("");
  CHECK(field_is(c.validate(), "simulation.engage_at"));
  c = SimulationConfig::paper_10hz();
  c.excitation.frequency_hz = 5000.0;
  CHECK(field_is(c.validate(), "excitation.frequency_hz"));
  c = SimulationConfig::paper_10hz();
  c.sensors.dac_bits = 64;
  CHECK(field_is(c.validate(), "sensors.dac_bits"));
  // Recorded arrays.
  c = SimulationConfig::paper_10hz();
  Eigen::MatrixXd rec = Eigen::MatrixXd::Zero(100, 1);
  CHECK(field_is(run(c, r, &rec), "base_displacement", "recorded"));
  c.excitation.kind = ExcitationKind::Recorded;
  CHECK(field_is(run(c, r), "base_displacement"));
  CHECK(field_is(run(c, r, nullptr, &rec), "base_displacement"));
  Eigen::MatrixXd vel = Eigen::MatrixXd::Zero(99, 1);
  CHECK(field_is(run(c, r, &rec, &vel), "base_velocity"));
  rec(3, 0) = std::nan("");
  CHECK(field_is(run(c, r, &rec), "base_displacement"));
}

}  // namespace

int main() {
  test_delay();
  test_seeds();
  test_engage();
  test_shapes();
  test_recorded();
  test_validation();
  return check_summary("test_sim_runner");
}
