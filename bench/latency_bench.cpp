// Per-call latency of Controller::step(), and the per-sample cost of the simulated plant and sensors.
//
// For every case of bench_cases.hpp (SDOF, 3-DOF diagonal, 6-DOF symmetric; double and float; fixed
// and dynamic sizes) the controller is driven with its family's closed-loop record (25 s at 10 kHz,
// engaged at 5 s):
//
//   warm-up   one whole untimed pass: for the double cases it reproduces the record's controller
//             outputs exactly, which shows the replayed stream is the closed loop's
//   timed     passes of: reset(), the 5 s before the engage untimed (filters settle), engage(),
//             then every step() of the engaged 20 s timed individually (the engage sample, where the
//             manifold is seated, first) until the requested number of timed samples is reached
//   batch     one more pass timed as a whole: the mean step without the timer's cost
//
// After the SDOF and 6-DOF families, their telemetry cases (telemetry_sdof_double_fixed,
// telemetry_6dof_sym_double_fixed; run_telemetry in latency_cases.hpp): what publish() of
// telemetry.hpp adds to step(), step() alone and step() + publish() (and with a reader thread on
// another CPU) timed per call in the same run, passes interleaved, half --samples each.
//
// After the SDOF family, the denormal case: the same engaged segment scaled into the subnormal range
// (inputs near 1e-310 in double), timed against the normal stream in the same run; the ratio shows
// step()'s cost does not depend on the magnitude of its inputs (--cases denormal selects it).
//
// Reported per case: min, p50, p90, p99, p99.9, p99.99, max, mean, a histogram, the batch mean and
// the step statuses (Ok = engaged and adapting). The timer's own cost (an empty begin/end pair) is
// measured and printed: every per-call figure includes it; nothing is subtracted.
//
// The process runs as a real-time task would (mlockall, pinned to one CPU, SCHED_FIFO where
// permitted, else SCHED_OTHER and the output says so), so the tail shows step() plus what the
// machine itself does (interrupts, the hypervisor), not other processes. Between passes it sleeps
// 10 ms (untimed) so that a SCHED_FIFO run stays below the kernel's real-time throttle (95% of
// each second) and does not starve the CPU's other work.
//
// Usage: skyreach_latency_bench [--samples N] [--quick] [--cases SUBSTRING] [--cpu K|-1]
//                               [--priority P (80; 0: SCHED_OTHER)] [--json FILE]
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "latency_cases.hpp"

using namespace skyreach_bench;

namespace {

void print_case(const CaseResult& r, const Summary& overhead) {
  const Summary& s = r.summary;
  std::printf("\n%s  (%ld DOF, %ld parameters, %s, %s sizes)\n", r.info.name, static_cast<long>(r.dofs),
              static_cast<long>(r.parameters), r.info.scalar, r.info.fixed ? "fixed" : "dynamic");
  std::printf("  timed %zu step() calls (%zu passes over the engaged record)\n", s.count, r.passes);
  std::printf("  per call ns: min %.0f  p50 %.0f  p90 %.0f  p99 %.0f  p99.9 %.0f  p99.99 %.0f  max %.0f  mean %.1f\n",
              s.min_ns, s.p50_ns, s.p90_ns, s.p99_ns, s.p999_ns, s.p9999_ns, s.max_ns, s.mean_ns);
  std::printf("  (each includes the timer, p50 %.0f ns); batch mean without it %.1f ns; engage step %.0f ns\n",
              overhead.p50_ns, r.batch_mean_ns, r.engage_step_ns);
  std::printf("  slowest call: pass %zu at t = %.4f s of the record\n", r.worst_pass, r.worst_at_s);
  std::printf("  statuses: ok %ld, saturated %ld, disengaged %ld, faults %ld\n", r.status_counts[0], r.status_counts[1],
              r.status_counts[2], r.status_counts[3] + r.status_counts[4] + r.status_counts[5]);
  std::printf("  warm-up replay: max |u - recorded u| = %.3g V (max |u| %.3g V)\n", r.replay_max_diff,
              r.replay_max_output);
  print_histogram(stdout, r.histogram, s.count);
}

// What publish() adds to step(): the three variants of run_telemetry and their ratios to step().
void print_telemetry(const TelemetryResult& t) {
  std::printf("\ntelemetry of %s: step() alone vs step() + publish() into a TelemetryChannel (%zu words per frame), "
              "%zu passes each, interleaved; ns per call, timer included\n",
              t.name, t.words, t.passes);
  auto row = [&](const char* what, const Summary& s) {
    std::printf("  %-34s p50 %5.0f  p99 %6.0f  p99.99 %7.0f  max %8.0f  mean %6.1f", what, s.p50_ns, s.p99_ns,
                s.p9999_ns, s.max_ns, s.mean_ns);
    if (&s != &t.step)
      std::printf("   ratio p50 %.2f  p99.99 %.2f  max %.2f", s.p50_ns / t.step.p50_ns, s.p9999_ns / t.step.p9999_ns,
                  s.max_ns / t.step.max_ns);
    std::printf("\n");
  };
  row("step()", t.step);
  row("step() + publish()", t.step_publish);
  std::printf("  batch mean without the timer (min over passes): step() %.1f ns, step() + publish() %.1f ns: "
              "publish() adds %.1f ns, ratio %.2f\n",
              t.batch_step_ns, t.batch_step_publish_ns, t.batch_step_publish_ns - t.batch_step_ns,
              t.batch_step_publish_ns / t.batch_step_ns);
  if (t.with_reader) {
    row("step() + publish(), reader hammering", t.step_publish_reader);
    std::printf("  the reader (%s, SCHED_OTHER): %llu frames read, %llu retries, %llu gave up\n",
                t.reader_placement.c_str(), static_cast<unsigned long long>(t.reader_reads),
                static_cast<unsigned long long>(t.reader_retries), static_cast<unsigned long long>(t.reader_busy));
  }
}

// True if a case of family F passes the --cases filter (names only: no controller is instantiated).
template <Family F>
bool family_wanted(const Options& opt) {
  bool any = false;
  for_each_case_in<F>([&](auto, const CaseInfo& info) { any = any || opt.wants(info.name); });
  return any;
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--samples")
      o.samples = static_cast<std::size_t>(std::strtod(value(), nullptr));
    else if (a == "--quick")
      o.quick = true;
    else if (a == "--cases")
      o.cases = value();
    else if (a == "--cpu")
      o.cpu = std::atoi(value());
    else if (a == "--json")
      o.json = value();
    else if (a == "--priority")
      o.priority = std::atoi(value());
    else {
      std::fprintf(stderr,
                   "usage: %s [--samples N (default 1e7)] [--quick (2e5)] [--cases SUBSTRING] [--cpu K|-1] "
                   "[--priority P (80; 0: SCHED_OTHER)] [--json FILE]\n",
                   argv[0]);
      return false;
    }
  }
  if (o.quick && o.samples == 10000000) o.samples = 200000;
  if (o.samples < 1000) o.samples = 1000;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  if (!parse(argc, argv, opt)) return 2;

  std::printf("skyreach step() latency benchmark\n");
  print_machine(stdout);
  std::string lock = "mlockall(MCL_CURRENT | MCL_FUTURE) ok";
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) lock = std::string("mlockall failed: ") + std::strerror(errno);
  int cpu = opt.cpu == -2 ? static_cast<int>(std::thread::hardware_concurrency()) - 1 : opt.cpu;
  std::string pin = "not pinned";
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    pin = sched_setaffinity(0, sizeof set, &set) == 0 ? "pinned to CPU " + std::to_string(cpu)
                                                      : std::string("pinning failed: ") + std::strerror(errno);
  }
  std::string sched = "SCHED_OTHER";
  if (opt.priority > 0) {
    sched_param sp{};
    sp.sched_priority = opt.priority;
    sched = sched_setscheduler(0, SCHED_FIFO, &sp) == 0
                ? "SCHED_FIFO priority " + std::to_string(opt.priority)
                : std::string("SCHED_FIFO refused (") + std::strerror(errno) + "): fell back to SCHED_OTHER";
  }
  std::printf("process   %s; %s; %s\n", lock.c_str(), pin.c_str(), sched.c_str());

  const double tpn = calibrate_ticks_per_ns();
  const Summary overhead = timer_overhead(tpn);
  const double resolution = timer_resolution_ns(tpn);
  std::printf("timer     %s, %.4f ticks/ns; back-to-back reads differ by %.1f ns (resolution)\n", timer_name(), tpn,
              resolution);
  std::printf("          empty begin/end pair: min %.1f  p50 %.1f  p99 %.1f  max %.0f ns (%zu pairs); included in "
              "every per-call figure below\n",
              overhead.min_ns, overhead.p50_ns, overhead.p99_ns, overhead.max_ns, overhead.count);

  // Per family with a selected case: its record, then its cases.
  const Family families[] = {Family::Sdof, Family::Dof3Diagonal, Family::Dof6Symmetric};
  bool (*const run_of[])(const Recording&, const Options&, double, std::vector<CaseResult>&) = {
      run_family<Family::Sdof>, run_family<Family::Dof3Diagonal>, run_family<Family::Dof6Symmetric>};
  bool (*const wanted_of[])(const Options&) = {family_wanted<Family::Sdof>, family_wanted<Family::Dof3Diagonal>,
                                               family_wanted<Family::Dof6Symmetric>};
  std::vector<CaseResult> results;
  std::vector<TelemetryResult> telemetry;
  std::unique_ptr<Recording> sdof_record;
  for (int fi = 0; fi < 3; ++fi) {
    const char* prefix = family_spec(families[fi]).name;
    const char* telemetry_case = families[fi] == Family::Sdof            ? "telemetry_sdof_double_fixed"
                                 : families[fi] == Family::Dof6Symmetric ? "telemetry_6dof_sym_double_fixed"
                                                                         : nullptr;
    const bool telemetry_wanted = telemetry_case && opt.wants(telemetry_case);
    const bool wanted =
        wanted_of[fi](opt) || (families[fi] == Family::Sdof && opt.wants("denormal")) || telemetry_wanted;
    if (!wanted) continue;
    auto rec = std::make_unique<Recording>();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // see the SCHED_FIFO note in latency_cases.hpp
    if (!record(families[fi], *rec)) return 1;
    std::printf("\nstream    %s: sim::run record of %ld samples x %ld DOF (%.2f s wall); engaged from sample %ld; "
                "in the loop: saturated %ld, faults %ld\n",
                prefix, static_cast<long>(rec->gap.rows()), static_cast<long>(rec->gap.cols()), rec->wall_s,
                static_cast<long>(rec->engage), rec->saturated, rec->faults);
    const std::size_t first = results.size();
    if (!run_of[fi](*rec, opt, tpn, results)) return 1;
    for (std::size_t c = first; c < results.size(); ++c) print_case(results[c], overhead);
    std::fflush(stdout);
    if (telemetry_wanted) {
      const std::size_t per_variant = opt.samples / 2;
      const int reader_cpu = cpu < 0 ? -1 : cpu == 0 ? 1 : cpu - 1;
      const std::vector<TelemetryResult> t =
          families[fi] == Family::Sdof
              ? run_telemetry_family<Family::Sdof>("sdof_double_fixed", *rec, per_variant, tpn, reader_cpu)
              : run_telemetry_family<Family::Dof6Symmetric>("6dof_sym_double_fixed", *rec, per_variant, tpn,
                                                            reader_cpu);
      for (const TelemetryResult& r : t) print_telemetry(r);
      telemetry.insert(telemetry.end(), t.begin(), t.end());
      std::fflush(stdout);
    }
    if (families[fi] == Family::Sdof) sdof_record = std::move(rec);
  }

  // Denormal inputs (issue 8): the SDOF fixed cases on the record scaled into the subnormal range.
  std::vector<DenormalResult> denormal;
  if (sdof_record && opt.wants("denormal")) {
    denormal = run_denormal_sdof(*sdof_record, tpn, opt.quick ? 3 : 10);
    std::printf("\ndenormal inputs: the engaged SDOF segment scaled into the subnormal range, vs the normal stream "
                "(same run, interleaved, min over passes of the per-step batch mean):\n");
    for (const DenormalResult& d : denormal)
      std::printf("  %-22s x %.0e: normal %.1f ns, subnormal %.1f ns per step, ratio %.2f (faults %ld)\n", d.name,
                  d.scale, d.normal_ns, d.tiny_ns, d.tiny_ns / d.normal_ns, d.tiny_faults);
  }

  PlantResult plant;
  bool have_plant = false;
  if (sdof_record) {
    have_plant = run_plant(*sdof_record, tpn, opt.quick, plant);
    if (!have_plant) return 1;
    std::printf("\nrig: plant + sensors (paper-10hz, sim::Rig, %s integrator), per call, timer included:\n",
                plant.integrator);
    std::printf("  sense   (anti-aliasing outputs, ADC, base sensor)           p50 %.0f  p99 %.0f  max %.0f ns\n",
                plant.sense.p50_ns, plant.sense.p99_ns, plant.sense.max_ns);
    std::printf("  actuate (delay line, DAC)                                    p50 %.0f  p99 %.0f  max %.0f ns\n",
                plant.actuate.p50_ns, plant.actuate.p99_ns, plant.actuate.max_ns);
    std::printf("  advance (plant, friction, filters, noise over [t_k, t_k+1)) p50 %.0f  p99 %.0f  max %.0f ns\n",
                plant.advance.p50_ns, plant.advance.p99_ns, plant.advance.max_ns);
    std::printf("  this loop vs sim::run over 25 s: max |dgap| %.3g m, |dgeophone| %.3g m/s, |du| %.3g V%s\n",
                plant.max_diff_gap, plant.max_diff_geo, plant.max_diff_u,
                plant.max_diff_u == 0.0 && plant.max_diff_gap == 0.0 ? " (bit for bit)" : "");
    std::printf("  sim::run(paper_10hz) whole loop incl. controller and result arrays: %.0f ns per sample, "
                "%.3g samples/s (median of %d)\n",
                plant.sim_run_ns_per_sample, plant.sim_run_samples_per_s, plant.sim_run_repeats);
  }

  if (!opt.json.empty()) {
    std::FILE* f = std::fopen(opt.json.c_str(), "w");
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", opt.json.c_str());
      return 1;
    }
    std::fprintf(f, "{\n");
    json_machine(f, "  ");
    std::fprintf(f, ",\n  \"process\": {\"memory_lock\": \"%s\", \"affinity\": \"%s\", \"scheduler\": \"%s\"},\n",
                 json_escape(lock).c_str(), json_escape(pin).c_str(), json_escape(sched).c_str());
    std::fprintf(f,
                 "  \"timer\": {\"source\": \"%s\", \"ticks_per_ns\": %s, \"resolution_ns\": %s,\n    \"overhead\": {",
                 timer_name(), json_number(tpn).c_str(), json_number(resolution).c_str());
    json_summary_fields(f, overhead, "");
    std::fprintf(f, "}},\n  \"cases\": [\n");
    for (std::size_t c = 0; c < results.size(); ++c) {
      const CaseResult& r = results[c];
      std::fprintf(f,
                   "    {\"name\": \"%s\", \"family\": \"%s\", \"scalar\": \"%s\", \"sizes\": \"%s\", \"dofs\": %ld, "
                   "\"parameters\": %ld, \"passes\": %zu,\n      ",
                   r.info.name, family_spec(r.info.family).name, r.info.scalar, r.info.fixed ? "fixed" : "dynamic",
                   static_cast<long>(r.dofs), static_cast<long>(r.parameters), r.passes);
      json_summary_fields(f, r.summary, "");
      std::fprintf(f,
                   ",\n      \"batch_mean_ns\": %s, \"engage_step_ns\": %s, \"worst_at_s\": %s, "
                   "\"statuses\": {\"ok\": %ld, \"saturated\": %ld, \"disengaged\": %ld, \"input_fault\": %ld, "
                   "\"numeric_fault\": %ld, \"not_configured\": %ld},\n",
                   json_number(r.batch_mean_ns).c_str(), json_number(r.engage_step_ns).c_str(),
                   json_number(r.worst_at_s).c_str(), r.status_counts[0], r.status_counts[1], r.status_counts[2],
                   r.status_counts[3], r.status_counts[4], r.status_counts[5]);
      std::fprintf(f, "      \"replay_max_abs_diff\": %s, \"histogram\": ", json_number(r.replay_max_diff).c_str());
      json_histogram(f, r.histogram);
      std::fprintf(f, "}%s\n", c + 1 < results.size() ? "," : "");
    }
    std::fprintf(f, "  ]");
    if (!telemetry.empty()) {
      std::fprintf(f, ",\n  \"telemetry\": [");
      for (std::size_t c = 0; c < telemetry.size(); ++c) {
        const TelemetryResult& t = telemetry[c];
        std::fprintf(f, "%s\n    {\"name\": \"%s\", \"words_per_frame\": %zu, \"passes_per_variant\": %zu, \"step\": {",
                     c ? "," : "", t.name, t.words, t.passes);
        json_summary_fields(f, t.step, "");
        std::fprintf(f, "},\n      \"step_publish\": {");
        json_summary_fields(f, t.step_publish, "");
        std::fprintf(f, "},\n      \"batch_step_ns\": %s, \"batch_step_publish_ns\": %s,",
                     json_number(t.batch_step_ns).c_str(), json_number(t.batch_step_publish_ns).c_str());
        std::fprintf(f, "\n      \"ratio\": {\"p50\": %s, \"p9999\": %s, \"max\": %s}",
                     json_number(t.step_publish.p50_ns / t.step.p50_ns).c_str(),
                     json_number(t.step_publish.p9999_ns / t.step.p9999_ns).c_str(),
                     json_number(t.step_publish.max_ns / t.step.max_ns).c_str());
        if (t.with_reader) {
          std::fprintf(f, ",\n      \"step_publish_reader\": {");
          json_summary_fields(f, t.step_publish_reader, "");
          std::fprintf(f,
                       "},\n      \"ratio_with_reader\": {\"p50\": %s, \"p9999\": %s, \"max\": %s},\n"
                       "      \"reader\": {\"placement\": \"%s\", \"reads\": %llu, \"retries\": %llu, \"busy\": %llu}",
                       json_number(t.step_publish_reader.p50_ns / t.step.p50_ns).c_str(),
                       json_number(t.step_publish_reader.p9999_ns / t.step.p9999_ns).c_str(),
                       json_number(t.step_publish_reader.max_ns / t.step.max_ns).c_str(),
                       json_escape(t.reader_placement).c_str(), static_cast<unsigned long long>(t.reader_reads),
                       static_cast<unsigned long long>(t.reader_retries),
                       static_cast<unsigned long long>(t.reader_busy));
        }
        std::fprintf(f, "}");
      }
      std::fprintf(f, "\n  ]");
    }
    if (!denormal.empty()) {
      std::fprintf(f, ",\n  \"denormal\": [");
      for (std::size_t c = 0; c < denormal.size(); ++c)
        std::fprintf(f,
                     "%s\n    {\"name\": \"%s\", \"scale\": %s, \"normal_ns\": %s, \"subnormal_ns\": %s, "
                     "\"ratio\": %s}",
                     c ? "," : "", denormal[c].name, json_number(denormal[c].scale).c_str(),
                     json_number(denormal[c].normal_ns).c_str(), json_number(denormal[c].tiny_ns).c_str(),
                     json_number(denormal[c].tiny_ns / denormal[c].normal_ns).c_str());
      std::fprintf(f, "\n  ]");
    }
    if (have_plant) {
      std::fprintf(
          f,
          ",\n  \"plant_sensor\": {\"integrator\": \"%s\", \"sense_p50_ns\": %s, \"sense_p99_ns\": %s, "
          "\"actuate_p50_ns\": %s, \"actuate_p99_ns\": %s,\n    \"advance_p50_ns\": %s, \"advance_p99_ns\": %s, "
          "\"advance_max_ns\": %s, \"per_sample_p50_ns\": %s, \"rig_vs_sim_max_abs_du\": %s,\n"
          "    \"sim_run_ns_per_sample\": %s, \"sim_run_samples_per_s\": %s}",
          plant.integrator, json_number(plant.sense.p50_ns).c_str(), json_number(plant.sense.p99_ns).c_str(),
          json_number(plant.actuate.p50_ns).c_str(), json_number(plant.actuate.p99_ns).c_str(),
          json_number(plant.advance.p50_ns).c_str(), json_number(plant.advance.p99_ns).c_str(),
          json_number(plant.advance.max_ns).c_str(),
          json_number(plant.sense.p50_ns + plant.actuate.p50_ns + plant.advance.p50_ns).c_str(),
          json_number(plant.max_diff_u).c_str(), json_number(plant.sim_run_ns_per_sample).c_str(),
          json_number(plant.sim_run_samples_per_s).c_str());
    }
    std::fprintf(f, "\n}\n");
    std::fclose(f);
    std::printf("\nwritten   %s\n", opt.json.c_str());
  }
  return 0;
}
