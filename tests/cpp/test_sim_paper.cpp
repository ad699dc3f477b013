// The paper-10hz scenario end to end (section III, Figs. 4 and 8): the passive platform amplifies the
// 10 Hz base motion about 3 x; after engaging, its 10 Hz velocity reaches the ideal skyhook's; sigma is
// 0 at engage; the stiffness estimate ends near the plant's. And with the raw 5 Hz geophone (eq. 17
// violated) the loop diverges.
#include <skyreach/sim/simulation.hpp>

#include <cmath>
#include <cstdio>

#include "check.hpp"
#include "phasor.hpp"

using namespace skyreach;
using namespace skyreach::sim;
using skyreach::testing::phasor;
using skyreach::testing::tone_amplitude;

namespace {

double rms(const Eigen::MatrixXd& m, double t0, double t1, double fs) {
  const Eigen::Index k0 = static_cast<Eigen::Index>(t0 * fs), k1 = static_cast<Eigen::Index>(t1 * fs);
  return std::sqrt(m.col(0).segment(k0, k1 - k0).squaredNorm() / static_cast<double>(k1 - k0));
}

void test_paper_10hz() {
  const SimulationConfig cfg = SimulationConfig::paper_10hz();
  SimulationResult r;
  if (!CHECK(run(cfg, r).ok())) return;
  const double fs = cfg.control_rate_hz();
  CHECK_EQ(r.t.size(), 250000);
  CHECK_EQ(r.engage_index, 50000);

  // Before engage (after the start-up transient): ~3 x the base's 10 Hz velocity.
  const double pre = tone_amplitude(r.platform_velocity, 0, 10.0, fs, 2.0, 5.0) /
                     tone_amplitude(r.base_velocity, 0, 10.0, fs, 2.0, 5.0);
  CHECK(pre > 2.7 && pre < 3.3);

  // From 10 s after engage: the platform's 10 Hz velocity amplitude within 5 % of the skyhook's.
  const double post = tone_amplitude(r.platform_velocity, 0, 10.0, fs, 15.0, 25.0) /
                      tone_amplitude(r.target_velocity, 0, 10.0, fs, 15.0, 25.0);
  CHECK_NEAR(post, 1.0, 0.05);
  // ... read after convergence (within 5 % from 5 s after engage): each half holds on its own and
  // the two agree, so the window is not a transient crossing 1.
  const double first = tone_amplitude(r.platform_velocity, 0, 10.0, fs, 15.0, 20.0) /
                       tone_amplitude(r.target_velocity, 0, 10.0, fs, 15.0, 20.0);
  const double second = tone_amplitude(r.platform_velocity, 0, 10.0, fs, 20.0, 25.0) /
                        tone_amplitude(r.target_velocity, 0, 10.0, fs, 20.0, 25.0);
  CHECK_NEAR(first, 1.0, 0.05);
  CHECK_NEAR(second, 1.0, 0.05);
  CHECK_NEAR(second, first, 0.02);

  // sigma = 0 exactly at engage (the manifold is seated), and the loop ran clean.
  CHECK_EQ(r.sigma(r.engage_index, 0), 0.0);
  Eigen::Index faults = 0, saturated = 0;
  for (Eigen::Index k = 0; k < r.status.size(); ++k) {
    const StepStatus st = static_cast<StepStatus>(r.status(k));
    faults += is_fault(st);
    saturated += st == StepStatus::Saturated;
  }
  CHECK_EQ(faults, 0);
  CHECK_EQ(saturated, 0);

  // Stiffness estimate within 15 % of the plant's k = m (2 pi 12)^2 = 5685 N/m at the end.
  const double k_hat = r.params(r.params.rows() - 1, 0);
  CHECK_NEAR(k_hat / r.true_params(0), 1.0, 0.15);

  std::printf("paper-10hz: pre-engage x'/x0' at 10 Hz = %.3f, post-engage |x'|/|xs'| = %.4f (15-20 s %.4f, 20-25 s "
              "%.4f), k-hat = %.1f N/m (%+.1f %%), a-hat = [%.1f, %.2f, %.3f, %.4f]\n",
              pre, post, first, second, k_hat, 100.0 * (k_hat / r.true_params(0) - 1.0),
              r.params(r.params.rows() - 1, 0), r.params(r.params.rows() - 1, 1), r.params(r.params.rows() - 1, 2),
              r.params(r.params.rows() - 1, 3));
}

// Raw geophone: the dynamics on the manifold have poles at +7.9 +/- 13.2j rad/s (eq. 17: 1.2/5 =
// 0.24 < 2). The platform leaves the skyhook and grows until the DAC saturates.
void test_raw_geophone_diverges() {
  SimulationConfig cfg = SimulationConfig::paper_10hz();
  cfg.controller.geophone_correction = false;
  cfg.controller.allow_unstable_geophone = true;
  cfg.duration = 10.0;
  SimulationResult r;
  if (!CHECK(run(cfg, r).ok())) return;
  const double fs = cfg.control_rate_hz();
  const double before = rms(r.platform_velocity, 4.0, 5.0, fs);
  const double after = rms(r.platform_velocity, 8.0, 10.0, fs);
  const double target = rms(r.target_velocity, 8.0, 10.0, fs);
  CHECK(after > 30.0 * before);
  CHECK(after > 1e4 * target);
  Eigen::Index saturated = 0;
  for (Eigen::Index k = 80000; k < r.status.size(); ++k)
    saturated += r.status(k) == static_cast<std::uint8_t>(StepStatus::Saturated);
  CHECK(saturated > 10000);  // most of the last 2 s
  // The same scenario with the correction network stays on the skyhook.
  cfg.controller.geophone_correction = true;
  SimulationResult ok;
  if (!CHECK(run(cfg, ok).ok())) return;
  CHECK(rms(ok.platform_velocity, 8.0, 10.0, fs) < 0.1 * before);
  std::printf("raw geophone: platform rms velocity %.3g m/s before engage, %.3g m/s at 8-10 s (corrected: %.3g)\n",
              before, after, rms(ok.platform_velocity, 8.0, 10.0, fs));
}

}  // namespace

int main() {
  test_paper_10hz();
  test_raw_geophone_diverges();
  return check_summary("test_sim_paper");
}
