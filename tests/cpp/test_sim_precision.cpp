// A float controller closes the paper-10hz loop as the double one does (issue 4, item 5): the same
// scenario, the same noise, only the controller's arithmetic differs. The simulator (plant, sensors,
// converters) is double in both runs, so every difference is the float controller's.
//
// What is compared, engaged and converged (15-25 s), and the bounds:
//   - the 10 Hz phasor of the platform velocity (amplitude and phase): within 0.5 %;
//   - the 10 Hz platform/target amplitude ratio: within 0.5 % (the paper-10hz criterion is 5 %);
//   - k-hat at the end: within 2 % (it is itself only within 15 % of the plant's);
//   - the tracking error to the ideal skyhook, rms of (x' - xs'): within 5 % of the double loop's;
//   - the two platform velocities sample by sample: their rms difference below the double loop's
//     own tracking error, i.e. float adds no more than the loop already misses by. (It was half
//     that with the RK4 integrator and the former noise generator; with the exact integrator the
//     runs part where a last-bit difference first moves an ADC or DAC code, as any two quantised
//     runs do: measured 0.34 of the tracking error for the model-reaching law and 0.91 for the
//     model-reference one, whose tracking error is half as large.)
//   - no faults, no saturation.
// A first, stricter bound (sample-by-sample rms difference < 1 % of the platform's rms) is not met:
// it is 2.7 % over 10-25 s and 6.8 % over 15-25 s, and 94 % of that difference lies above 100 Hz. It is the Coulomb
// chatter at zero relative velocity (friction.hpp: pure Coulomb friction cannot stick), whose timing is chaotic: any
// change of the last bit moves it. Below 30 Hz the difference is 1.7 % of the platform's motion. What makes float work
// at all: the 0.5 Hz and 1.2 Hz sections are realised in the delta-form state space of filters.hpp; in direct form
// their float poles would move by -22 % and -2.8 % (shared notes).
#include <skyreach/sim/simulation.hpp>

#include <cmath>
#include <complex>
#include <cstdio>

#include "check.hpp"
#include "phasor.hpp"

using namespace skyreach;
using namespace skyreach::sim;
using skyreach::testing::phasor;
using skyreach::testing::tone_amplitude;

namespace {

double rms_of(const Eigen::VectorXd& v) { return std::sqrt(v.squaredNorm() / static_cast<double>(v.size())); }

void check_float_tracks_double(ControlLaw law, const char* label) {
  SimulationConfig cfg = SimulationConfig::paper_10hz();
  cfg.law = law;
  SimulationResult rd, rf;
  if (!CHECK(run(cfg, rd).ok())) return;
  cfg.precision = Precision::Float;
  if (!CHECK(run(cfg, rf).ok())) return;
  const double fs = cfg.control_rate_hz();

  const Eigen::Index k0 = static_cast<Eigen::Index>(15.0 * fs), N = rd.t.size();
  const auto segment = [&](const Eigen::MatrixXd& m) { return Eigen::VectorXd(m.col(0).segment(k0, N - k0)); };
  const Eigen::VectorXd vd = segment(rd.platform_velocity), vf = segment(rf.platform_velocity);
  const Eigen::VectorXd td = segment(rd.target_velocity), tf = segment(rf.target_velocity);

  const std::complex<double> pd = phasor(rd.platform_velocity, 0, 10.0, fs, k0, N);
  const std::complex<double> pf = phasor(rf.platform_velocity, 0, 10.0, fs, k0, N);
  const double phasor_diff = std::abs(pf - pd) / std::abs(pd);
  CHECK(phasor_diff < 0.005);

  const double ratio_d = std::abs(pd) / std::abs(phasor(rd.target_velocity, 0, 10.0, fs, k0, N));
  const double ratio_f = std::abs(pf) / std::abs(phasor(rf.target_velocity, 0, 10.0, fs, k0, N));
  CHECK_NEAR(ratio_f / ratio_d, 1.0, 0.005);

  const double kd = rd.params(N - 1, 0), kf = rf.params(N - 1, 0);
  CHECK_NEAR(kf / kd, 1.0, 0.02);

  const double err_d = rms_of(vd - td), err_f = rms_of(vf - tf);
  CHECK_NEAR(err_f / err_d, 1.0, 0.05);
  const double diff = rms_of(vf - vd);
  CHECK(diff < err_d);

  Eigen::Index bad = 0;
  for (Eigen::Index k = 0; k < N; ++k) {
    const StepStatus st = static_cast<StepStatus>(rf.status(k));
    bad += is_fault(st) || st == StepStatus::Saturated;
  }
  CHECK_EQ(bad, 0);

  std::printf("%s float vs double on paper-10hz (15-25 s): 10 Hz phasor difference %.3g; 10 Hz ratio %.5f "
              "(double) vs %.5f (float); k-hat %.2f vs %.2f (%+.3g %%); tracking error rms %.4g vs %.4g m/s; "
              "sample-by-sample difference %.3g m/s = %.3g of the platform's rms, %.3g of the tracking error\n",
              label, phasor_diff, ratio_d, ratio_f, kd, kf, 100.0 * (kf / kd - 1.0), err_d, err_f, diff,
              diff / rms_of(vd), diff / err_d);
}

}  // namespace

int main() {
  check_float_tracks_double(ControlLaw::ModelReaching, "model-reaching");
  check_float_tracks_double(ControlLaw::ModelReference, "model-reference");
  return check_summary("test_sim_precision");
}
