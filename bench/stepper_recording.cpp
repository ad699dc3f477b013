// record() for the SDOF instruction-count program (skyreach_instructions, the one the CI gate
// builds): the paper-10hz closed loop run sample by sample with the stepper (plant_stepper.hpp) and
// the DynamicController that sim::run uses, instead of sim::run itself (recording.cpp), whose header
// costs about a minute of compile time. The latency benchmark checks on every run that this loop
// reproduces sim::run's paper-10hz record bit for bit. Linked instead of recording.cpp; SDOF only.
#include <chrono>
#include <cstdio>

#include <skyreach/controller.hpp>

#include "bench_cases.hpp"
#include "plant_stepper.hpp"

namespace skyreach_bench {

bool record(Family f, Recording& out, double duration_s) {
  if (f != Family::Sdof) {
    std::fprintf(stderr, "this program records the SDOF (paper-10hz) loop only\n");
    return false;
  }
  const LoopSettings settings = LoopSettings::paper_10hz();
  const Eigen::Index N = static_cast<Eigen::Index>(std::ceil(duration_s * settings.sample_rate_hz - 1e-6));
  const Eigen::Index engage = static_cast<Eigen::Index>(std::ceil(5.0 * settings.sample_rate_hz - 1e-6));
  PlantSensorStepper<1> plant;
  skyreach::ConfigStatus s = plant.configure(settings, N);
  skyreach::DynamicController ctl;
  if (s) s = ctl.configure(controller_config<Dynamic, Dynamic, Dynamic>(family_spec(f)));
  if (!s) {
    std::fprintf(stderr, "paper-10hz loop refused: %s: %s\n", s.field, s.message);
    return false;
  }
  out = Recording{};
  out.family = f;
  out.gap.resize(N, 1);
  out.geophone.resize(N, 1);
  out.control.resize(N, 1);
  out.engage = engage < N ? engage : -1;
  out.sample_rate_hz = settings.sample_rate_hz;
  const auto t0 = std::chrono::steady_clock::now();
  for (Eigen::Index k = 0; k < N; ++k) {
    plant.sense(k);
    if (k == engage) ctl.engage();
    const skyreach::StepStatus st = ctl.step(plant.gap(), plant.geophone());
    out.gap(k, 0) = plant.gap()(0);
    out.geophone(k, 0) = plant.geophone()(0);
    out.control(k, 0) = ctl.output()(0);
    out.engaged += ctl.engaged() ? 1 : 0;
    out.saturated += st == skyreach::StepStatus::Saturated ? 1 : 0;
    out.faults += skyreach::is_fault(st) ? 1 : 0;
    if (k + 1 < N) {
      const double u = ctl.output()(0);
      plant.actuate(k, &u);
    }
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return true;
}

}  // namespace skyreach_bench
