// Eq. (17) against Routh-Hurwitz and against the roots of the manifold quartic, over a grid of
// targets and geophones; transmissibilities at their limits.
#include <cmath>

#include <skyreach/design/stability.hpp>
#include <skyreach/skyhook_target.hpp>

#include "check.hpp"

using namespace skyreach;

int main() {
  // The paper's pair: 1.2 Hz / 0.7 target, 0.5 Hz / 0.7 corrected geophone: ratio 2.4 > bound 2.
  const SkyhookTarget t = SkyhookTarget::from_hz(1.2, 0.7);
  const GeophoneStability paper = geophone_stability(t, 2 * pi * 0.5, 0.7);
  CHECK_REL(paper.ratio, 2.4, 1e-12);
  CHECK_REL(paper.bound, 2.0, 1e-12);
  CHECK(paper.stable());
  const GeophoneStability raw = geophone_stability(t, 2 * pi * 5.0, 0.7);
  CHECK_REL(raw.ratio, 0.24, 1e-12);
  CHECK(!raw.stable());
  CHECK(routh_hurwitz_stable<5>(manifold_characteristic_polynomial(t, 2 * pi * 0.5, 0.7)));
  CHECK(!routh_hurwitz_stable<5>(manifold_characteristic_polynomial(t, 2 * pi * 5.0, 0.7)));

  // Grid: eq. (17), Routh-Hurwitz and the roots agree everywhere away from the boundary.
  int agree = 0, total = 0, unstable = 0;
  for (double fs_hz : {0.5, 1.2, 3.0, 10.0})
    for (double zs : {0.2, 0.5, 0.7, 1.0})
      for (double ratio = 0.1; ratio < 6.0; ratio *= 1.21)
        for (double zg : {0.3, 0.7, 1.0}) {
          const SkyhookTarget tg = SkyhookTarget::from_hz(fs_hz, zs);
          const double wg = tg.omega / ratio;
          const GeophoneStability g = geophone_stability(tg, wg, zg);
          if (std::abs(g.ratio / g.bound - 1.0) < 1e-6) continue;
          const bool rh = routh_hurwitz_stable<5>(manifold_characteristic_polynomial(tg, wg, zg));
          const auto roots = manifold_poles(tg, wg, zg);
          const bool by_roots = roots.real().maxCoeff() < 0.0;
          ++total;
          if (rh == g.stable() && by_roots == g.stable()) ++agree;
          if (!g.stable()) ++unstable;
        }
  CHECK_EQ(agree, total);
  CHECK(unstable > 50);  // the grid really crosses the boundary
  CHECK(total - unstable > 50);

  // Routh-Hurwitz on known polynomials.
  Eigen::Matrix<double, 4, 1> cubic;
  cubic << 1.0, 6.0, 11.0, 6.0;  // (s+1)(s+2)(s+3)
  CHECK(routh_hurwitz_stable<4>(cubic));
  cubic << 1.0, 0.0, 1.0, 1.0;
  CHECK(!routh_hurwitz_stable<4>(cubic));
  cubic << 1.0, -6.0, 11.0, -6.0;
  CHECK(!routh_hurwitz_stable<4>(cubic));

  // Transmissibility: 1 at DC, the skyhook's -40 dB/decade roll-off, classical -20 dB/decade.
  CHECK_REL(std::abs(t.transmissibility(1e-4)), 1.0, 1e-6);
  CHECK_REL(std::abs(t.transmissibility(120.0)), t.kbar() / std::pow(2 * pi * 120.0, 2), 2e-3);
  CHECK_REL(std::abs(classical_transmissibility(t.omega, 0.7, 120.0)), t.cbar() / (2 * pi * 120.0), 2e-3);
  // On the manifold with the corrected geophone: differs near 1 Hz, close to ideal above 3 Hz
  // (the notes: +8.4 dB at 1 Hz, < 0.15 dB above 3 Hz).
  const double db1 = 20 * std::log10(std::abs(manifold_transmissibility(t, 2 * pi * 0.5, 0.7, 1.0)) /
                                     std::abs(t.transmissibility(1.0)));
  CHECK_NEAR(db1, 8.4, 0.1);
  for (double f : {3.0, 10.0, 30.0}) {
    const double db =
        20 * std::log10(std::abs(manifold_transmissibility(t, 2 * pi * 0.5, 0.7, f)) / std::abs(t.transmissibility(f)));
    CHECK_NEAR(db, 0.0, 0.15);
  }
  return check_summary("skyhook_target");
}
