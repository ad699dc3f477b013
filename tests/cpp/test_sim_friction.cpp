// Friction laws of the simulated plant: the Coulomb level, the Stribeck peak and its decay to the
// Coulomb level, and LuGre's presliding spring, steady-state force and stiction on the plant.
#include <skyreach/sim/friction.hpp>
#include <skyreach/sim/plant.hpp>
#include <skyreach/sim/rk4.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "check.hpp"
#include "plant_oracle.hpp"

using namespace skyreach;
using namespace skyreach::sim;

namespace {

void test_coulomb() {
  FrictionLaw law;  // Coulomb
  CHECK_EQ(law.memoryless(1e-9), 1.0);
  CHECK_EQ(law.memoryless(3.0), 1.0);
  CHECK_EQ(law.memoryless(-1e-12), -1.0);
  CHECK_EQ(law.memoryless(0.0), 0.0);  // sgn(0) = 0, as the controller's regressor uses
  CHECK(!law.has_state());

  PlantConfig c = PlantConfig::sdof(1.0, 12.0, 0.03, 0.004);
  skyreach_test::PlantOracle p;
  CHECK(p.configure(c).ok());
  CHECK_EQ(p.friction_force(0, 2e-4, 0.0), 0.004);
  CHECK_EQ(p.friction_force(0, -5.0, 0.0), -0.004);

  // In the plant's acceleration: a = -F sgn(x' - x0') / m with the spring and damper at rest.
  c.C.setZero();
  CHECK(p.configure(c).ok());
  const double x = 0.0, v = 1e-3, x0 = 0.0, v0 = 0.0, au = 0.0;
  double a = 0.0;
  p.derivative(&x, &v, nullptr, &x0, &v0, &au, &a, nullptr);
  CHECK_NEAR(a, -0.004, 1e-18);
  const double v0b = 2e-3;  // base faster than the platform: friction pushes the platform forward
  p.derivative(&x, &v, nullptr, &x0, &v0b, &au, &a, nullptr);
  CHECK_NEAR(a, 0.004, 1e-18);

  CHECK(std::string(to_string(FrictionModel::LuGre)) == "lugre");
  FrictionModel m = FrictionModel::Coulomb;
  CHECK(parse_friction_model("stribeck", m) && m == FrictionModel::Stribeck);
  CHECK(!parse_friction_model("dahl", m) && m == FrictionModel::Stribeck);
}

void test_stribeck() {
  FrictionLaw law;
  law.model = FrictionModel::Stribeck;
  law.static_ratio = 1.5;
  law.stribeck_velocity = 1e-4;
  law.smoothing_velocity = 1e-6;
  // Sweep |v| over 1e-9 .. 1e-1 m/s.
  double peak = 0.0, v_peak = 0.0, asymmetry = 0.0;
  for (int i = 0; i <= 8000; ++i) {
    const double v = std::pow(10.0, -9.0 + 8.0 * i / 8000.0);
    const double f = law.memoryless(v);
    asymmetry = std::max(asymmetry, std::abs(law.memoryless(-v) + f));
    if (f > peak) peak = f, v_peak = v;
  }
  CHECK_EQ(asymmetry, 0.0);  // odd
  // The peak is the static level F_s (less the regularisation), reached at a few v_eps.
  CHECK(peak < 1.5);
  CHECK(peak > 1.5 * 0.995);
  CHECK(v_peak > 1e-6 && v_peak < 1e-4);
  // The Stribeck curve: 1 + (r - 1)/e at v_s, the Coulomb level far above it.
  CHECK_NEAR(law.memoryless(1e-4), 1.0 + 0.5 / std::exp(1.0), 1e-12);
  CHECK_NEAR(law.memoryless(1e-2), 1.0, 1e-12);
  // Continuous through zero, with the regularised slope F_s / v_eps.
  CHECK_EQ(law.memoryless(0.0), 0.0);
  CHECK_REL(law.memoryless(1e-9) / 1e-9, 1.5 / 1e-6, 1e-5);
  CHECK_EQ(law.steady_state(3e-3), law.memoryless(3e-3));
}

// Integrates the bristle state alone for a prescribed relative-velocity history v(t).
template <typename V>
double integrate_bristle(const FrictionLaw& law, double z, double t_end, double h, V velocity) {
  Rk4Workspace w;
  w.resize(1);
  std::vector<double> y = {z};
  const int steps = static_cast<int>(std::lround(t_end / h));
  auto f = [&](int, double t, const double* s, double* ds) { ds[0] = law.lugre_rate(velocity(t), s[0]); };
  for (int i = 0; i < steps; ++i) rk4_step(f, i * h, h, y.data(), w);
  return y[0];
}

void test_lugre() {
  FrictionLaw law;
  law.model = FrictionModel::LuGre;
  law.static_ratio = 1.5;
  law.stribeck_velocity = 1e-4;
  law.bristle_stiffness = 1e5;
  law.bristle_damping = 300.0;
  CHECK(law.has_state());

  // Steady state at constant sliding velocity: z = g(v)/sigma0 sgn(v), phi = g(v) sgn(v).
  for (double v : {-1e-3, -3e-5, 2e-5, 1e-4, 5e-3}) {
    const double tau = law.stribeck_curve(v) / (law.bristle_stiffness * std::abs(v));  // bristle time constant
    const double z = integrate_bristle(law, 0.0, 30.0 * tau, tau / 200.0, [v](double) { return v; });
    double rate = 0.0;
    const double phi = law.force(v, z, rate);
    CHECK_REL(phi, (v > 0 ? 1.0 : -1.0) * law.stribeck_curve(v), 1e-9);
    CHECK_REL(phi, law.steady_state(v), 1e-9);
    CHECK_NEAR(rate, 0.0, 1e-9 * std::abs(v));
  }
  // Stribeck effect in the steady state: more force at low speed.
  CHECK(law.steady_state(1e-6) > 1.49);
  CHECK_NEAR(law.steady_state(1e-2), 1.0, 1e-12);

  // Presliding: a displacement of 0.1 um from rest (far below F_s/sigma0 = 15 um) loads the bristles
  // as a spring of stiffness sigma0 (per N of F). At constant v > 0 the deflection is exactly
  // z = (g/sigma0) (1 - exp(-sigma0 v t / g)), g = g(v): ~ v t for sigma0 v t << g.
  const double vp = 1e-6, dt = 0.1;  // 0.1 um at 1 um/s
  const double g = law.stribeck_curve(vp);
  const double z1 = integrate_bristle(law, 0.0, dt, 1e-4, [vp](double) { return vp; });
  CHECK_REL(z1, g / law.bristle_stiffness * -std::expm1(-law.bristle_stiffness * vp * dt / g), 1e-10);
  CHECK_REL(z1, vp * dt, 5e-3);  // follows the displacement (spring-like)
  double rate = 0.0;
  const double phi = law.force(vp, z1, rate);
  CHECK_REL(phi, law.bristle_stiffness * z1 + law.bristle_damping * rate, 1e-12);
  CHECK_REL(phi, law.bristle_stiffness * vp * dt + law.bristle_damping * vp, 5e-3);
  CHECK(phi < 0.02 * g);  // ~1% of the breakaway force: nothing slides
  // Moving back unloads the bristles almost elastically (presliding hysteresis ~ (sigma0 z/g)^2).
  const double z2 = integrate_bristle(law, z1, dt, 1e-4, [vp](double) { return -vp; });
  CHECK_NEAR(z2, 0.0, 1e-2 * z1);
}

// LuGre on the plant: a block on a frictional contact (no spring) pushed with half the Coulomb force
// sticks at the presliding deflection u / (sigma0 F); pushed with twice the static force it slides.
void test_lugre_plant() {
  PlantConfig c = PlantConfig::sdof(1.0, 12.0, 0.0, 0.1);
  c.K.setZero();
  c.C = Eigen::MatrixXd::Constant(1, 1, 0.5);
  c.friction_model = FrictionModel::LuGre;
  skyreach_test::PlantOracle p;
  CHECK(p.configure(c).ok());
  CHECK(p.has_bristle_state());
  const double F = c.friction(0), sigma0 = c.bristle_stiffness;
  for (double push : {0.5 * F, 2.0 * 1.5 * F}) {
    std::vector<double> y = {0.0, 0.0, 0.0};  // x, x', z
    Rk4Workspace w;
    w.resize(3);
    const double zero = 0.0;
    double au = 0.0;
    const double u = push;
    p.actuator_acceleration(&u, &au);
    auto f = [&](int, double, const double* s, double* ds) {
      ds[0] = s[1];
      p.derivative(&s[0], &s[1], &s[2], &zero, &zero, &au, &ds[1], &ds[2]);
    };
    const double h = 1e-5;
    double x_late = 0.0;
    for (int i = 0; i < 100000; ++i) {  // 1 s
      rk4_step(f, i * h, h, y.data(), w);
      if (i == 79999) x_late = y[0];  // the ringing has decayed by e^-12
    }
    if (push < F) {
      // Stuck: the bristles carry the push and the block has stopped, without creep, after a
      // microscopic excursion (the step rings the bristle mode, sqrt(sigma0 F/m) = 100 rad/s, and
      // its overshoot yields the bristles a little: x ends above z).
      CHECK_REL(y[2], push / (sigma0 * F), 1e-3);
      CHECK_REL(p.friction_force(0, y[1], y[2]), push, 1e-3);
      CHECK_NEAR(y[1], 0.0, 1e-9);
      CHECK_NEAR(y[0], x_late, 1e-10);
      CHECK(y[0] > 0.0 && y[0] < 5.0 * push / (sigma0 * F));
    } else {
      // Sliding at |v| >> v_s: m x'' = u - F_c - c x', so x' = (u - F_c)/c (1 - exp(-c t/m)).
      const double cc = c.C(0, 0), vt = (push - F) / cc, t = 1.0;
      CHECK_REL(y[1], vt * -std::expm1(-cc * t), 2e-3);
      CHECK_REL(y[0], vt * (t + std::expm1(-cc * t) / cc), 1e-2);  // less the breakaway at F_s
    }
  }
}

}  // namespace

int main() {
  test_coulomb();
  test_stribeck();
  test_lugre();
  test_lugre_plant();
  return check_summary("test_sim_friction");
}
