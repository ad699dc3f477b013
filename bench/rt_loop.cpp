// The controller in a 10 kHz periodic real-time loop against the simulated plant, cyclictest-style.
//
// Each period of T = 100 us (absolute deadlines: clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME),
// the release times t_k = t_0 + k T, never drifting):
//
//   wake         wake-up latency = time read after the sleep - t_k
//   read         the simulated sensors at t_k (sim::Rig::sense: anti-aliasing outputs, ADC)
//   compute      SdofController::step() (timed on its own)
//   write        the output into the DAC (Rig::actuate: delay line, DAC); it must be there before
//                t_k + T (else a deadline miss: the DAC would be written in the next period)
//   physics      the simulated rig over [t_k, t_k + T) (Rig::advance with the simulator's default
//                integrator): stands in for the real plant, so it costs this CPU time the real
//                system would not spend; a cycle whose physics also ends after t_k + T is an
//                overrun (the next wake-up is then late)
//
// Set up as a real-time task would be: mlockall(MCL_CURRENT | MCL_FUTURE), every buffer touched
// before the loop, the thread pinned to one CPU, SCHED_FIFO at --priority. Where a step is not
// permitted the loop falls back (SCHED_OTHER, unlocked memory) and says so in its output.
//
// The rig and its base motion are the simulator's own (sim::Rig, sim::BaseMotion, the one
// implementation that simulate() drives; the base motion generated before the loop) with
// SimulationConfig::paper_10hz()'s settings; the
// controller is SdofController with SdofConfig::paper(). It engages at min(5 s, duration / 5), so the
// record includes the engage and the adapting controller. At the end the platform's rms velocity
// before the engage and over the last fifth shows that the loop really isolated.
//
// Usage: skyreach_rt_loop [--duration S (60)] [--quick (5 s)] [--priority P (80)] [--cpu K|-1]
//                         [--period-us U (100)] [--json FILE]
#include <sched.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <skyreach/controller.hpp>

#include "bench_simulation.hpp"
#include "bench_timing.hpp"

using namespace skyreach_bench;

namespace {

struct Options {
  double duration_s = 60.0;
  int priority = 80;
  int cpu = -2;  // -2: the last CPU
  long period_ns = 100000;
  std::string json;
};

std::int64_t to_ns(const timespec& t) { return static_cast<std::int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec; }
timespec from_ns(std::int64_t ns) {
  timespec t;
  t.tv_sec = static_cast<time_t>(ns / 1000000000);
  t.tv_nsec = static_cast<long>(ns % 1000000000);
  return t;
}
std::int64_t now_ns() {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return to_ns(t);
}

// Touches `bytes` of stack so that the loop never faults a stack page in.
__attribute__((noinline)) void prefault_stack(std::size_t bytes) {
  volatile unsigned char buf[256 * 1024];
  for (std::size_t i = 0; i < bytes && i < sizeof buf; i += 4096) buf[i] = 0;
}

// Steal time of one CPU (or all, cpu < 0) from /proc/stat, in ms: time the hypervisor ran something
// else while this guest's virtual CPU wanted to run. -1 if not readable.
double steal_ms(int cpu) {
  std::FILE* f = std::fopen("/proc/stat", "r");
  if (!f) return -1.0;
  char want[16];
  if (cpu < 0)
    std::snprintf(want, sizeof want, "cpu ");
  else
    std::snprintf(want, sizeof want, "cpu%d ", cpu);
  char line[512];
  double result = -1.0;
  while (std::fgets(line, sizeof line, f)) {
    if (std::strncmp(line, want, std::strlen(want)) != 0) continue;
    unsigned long long v[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    if (std::sscanf(line + std::strlen(want), "%llu %llu %llu %llu %llu %llu %llu %llu", &v[0], &v[1], &v[2], &v[3],
                    &v[4], &v[5], &v[6], &v[7]) == 8)
      result = static_cast<double>(v[7]) * 1000.0 / static_cast<double>(sysconf(_SC_CLK_TCK));
    break;
  }
  std::fclose(f);
  return result;
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--duration" && has)
      o.duration_s = std::atof(argv[++i]);
    else if (a == "--quick")
      o.duration_s = 5.0;
    else if (a == "--priority" && has)
      o.priority = std::atoi(argv[++i]);
    else if (a == "--cpu" && has)
      o.cpu = std::atoi(argv[++i]);
    else if (a == "--period-us" && has)
      o.period_ns = std::lround(std::atof(argv[++i]) * 1000.0);
    else if (a == "--json" && has)
      o.json = argv[++i];
    else {
      std::fprintf(stderr,
                   "usage: %s [--duration S] [--quick] [--priority P] [--cpu K|-1] [--period-us U] [--json FILE]\n",
                   argv[0]);
      return false;
    }
  }
  return o.duration_s > 0.0 && o.period_ns > 0;
}

void print_summary(const char* what, const Summary& s, const char* unit, double scale) {
  std::printf("  %-30s min %8.2f  p50 %8.2f  p99 %8.2f  p99.9 %8.2f  p99.99 %8.2f  max %8.2f %s\n", what,
              s.min_ns * scale, s.p50_ns * scale, s.p99_ns * scale, s.p999_ns * scale, s.p9999_ns * scale,
              s.max_ns * scale, unit);
}

void json_summary(std::FILE* f, const char* key, const Summary& s) {
  std::fprintf(f, "  \"%s\": {", key);
  json_summary_fields(f, s, "");
  std::fprintf(f, "},\n");
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  if (!parse(argc, argv, opt)) return 2;
  const long cycles = std::lround(opt.duration_s * 1e9 / static_cast<double>(opt.period_ns));
  std::printf("skyreach 10 kHz real-time loop (controller + simulated plant)\n");
  print_machine(stdout);

  // ---- real-time setup, each step with its fallback ----
  std::string lock = "mlockall(MCL_CURRENT | MCL_FUTURE) ok";
  const bool locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  if (!locked)
    lock = std::string("mlockall refused (") + std::strerror(errno) + "): memory not locked, page faults possible";
  const int cpu = opt.cpu == -2 ? static_cast<int>(std::thread::hardware_concurrency()) - 1 : opt.cpu;
  std::string pin = "not pinned";
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    pin = sched_setaffinity(0, sizeof set, &set) == 0 ? "pinned to CPU " + std::to_string(cpu)
                                                      : std::string("pinning refused: ") + std::strerror(errno);
  }
  std::string sched = "SCHED_FIFO priority " + std::to_string(opt.priority);
  bool fifo = true;
  {
    sched_param sp{};
    sp.sched_priority = opt.priority;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
      fifo = false;
      sched = std::string("SCHED_FIFO refused (") + std::strerror(errno) +
              "): fell back to SCHED_OTHER; latencies are those of an ordinary process";
    }
  }
  const std::string rt_throttle = read_first_line("/proc/sys/kernel/sched_rt_runtime_us");
  std::printf("setup     %s\n          %s; %s\n", lock.c_str(), pin.c_str(), sched.c_str());
  if (fifo && !rt_throttle.empty())
    std::printf("          kernel RT throttling: sched_rt_runtime_us = %s (of 1000000)\n", rt_throttle.c_str());

  // ---- the rig and base motion (paper-10hz) and the controller ----
  const skyreach::sim::RigConfig cfg = paper_rig_config();
  const double sample_rate_hz = cfg.sample_rate_hz;
  const double engage_at = std::min(5.0, opt.duration_s / 5.0);
  skyreach::sim::Rig plant;
  BaseSamples base;  // generated before the loop (bench_simulation.hpp), as run() generates it
  skyreach::ConfigStatus st = plant.configure(cfg);
  if (st) st = paper_base_samples(cycles + 1, base);
  if (!st) {
    std::fprintf(stderr, "rig refused: %s: %s\n", st.field, st.message);
    return 1;
  }
  skyreach::SdofController ctl;
  st = ctl.configure(skyreach::SdofConfig::paper());
  if (!st) {
    std::fprintf(stderr, "controller refused: %s: %s\n", st.field, st.message);
    return 1;
  }
  const long engage_cycle = std::lround(engage_at * sample_rate_hz);
  if (std::abs(1e9 / sample_rate_hz - static_cast<double>(opt.period_ns)) > 1.0)
    std::printf("note      the period (%ld ns) is not the controller's sample period (%.0f ns): the plant is still "
                "simulated at %.0f Hz\n",
                opt.period_ns, 1e9 / sample_rate_hz, sample_rate_hz);

  const double tpn = calibrate_ticks_per_ns(50);
  std::vector<std::uint32_t> wake(static_cast<std::size_t>(cycles)), step_ticks(wake.size()), work(wake.size());
  std::vector<std::uint8_t> status(wake.size());
  std::vector<float> velocity(wake.size());
  std::fill(wake.begin(), wake.end(), 0u);
  std::fill(step_ticks.begin(), step_ticks.end(), 0u);
  std::fill(work.begin(), work.end(), 0u);
  std::fill(status.begin(), status.end(), std::uint8_t{0});
  std::fill(velocity.begin(), velocity.end(), 0.0f);
  prefault_stack(256 * 1024);
  plant.start(base.x(0), base.v(0));

  std::printf("loop      %ld cycles of %ld ns (%.1f s), engage at cycle %ld\n", cycles, opt.period_ns, opt.duration_s,
              engage_cycle);
  std::fflush(stdout);

  const double steal0 = steal_ms(cpu);
  long deadline_misses = 0, overruns = 0, late_wakeups = 0;
  std::int64_t next = now_ns() + 10 * opt.period_ns;
  for (long k = 0; k < cycles; ++k) {
    const timespec ts = from_ns(next);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    const std::int64_t woke = now_ns();
    const std::int64_t latency = woke - next;
    wake[static_cast<std::size_t>(k)] = latency < 0 ? 0u : clamp_ticks(static_cast<std::uint64_t>(latency));
    if (latency >= opt.period_ns) ++late_wakeups;

    plant.sense(base.x(k), base.v(k));  // read
    if (k == engage_cycle) ctl.engage();
    const std::uint64_t t0 = ticks_begin();
    const skyreach::StepStatus s = ctl.step(plant.gap(), plant.geophone());  // compute
    const std::uint64_t t1 = ticks_end();
    const double u = ctl.output()(0);
    plant.actuate(&u);  // write
    const std::int64_t written = now_ns();
    if (written > next + opt.period_ns) ++deadline_misses;
    if (k + 1 < cycles) plant.advance(base.x(k), base.v(k), base.x(k + 1), base.v(k + 1));  // physics of [t_k, t_k + T)
    const std::int64_t done = now_ns();
    if (done > next + opt.period_ns) ++overruns;

    step_ticks[static_cast<std::size_t>(k)] = clamp_ticks(t1 - t0);
    work[static_cast<std::size_t>(k)] = clamp_ticks(static_cast<std::uint64_t>(std::max<std::int64_t>(0, done - woke)));
    status[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(s);
    velocity[static_cast<std::size_t>(k)] = static_cast<float>(plant.platform_velocity(0));
    next += opt.period_ns;
  }
  const double steal = steal0 >= 0 ? steal_ms(cpu) - steal0 : -1.0;
  if (fifo) {
    sched_param sp{};
    sched_setscheduler(0, SCHED_OTHER, &sp);
  }

  // ---- report ----
  Histogram wake_hist;
  const Summary wake_s = summarise(wake, 1.0, &wake_hist);
  const Summary step_s = summarise(step_ticks, tpn);
  const Summary work_s = summarise(work, 1.0);
  long counts[6] = {0, 0, 0, 0, 0, 0};
  for (std::uint8_t v : status) ++counts[v < 6 ? v : 5];
  auto rms = [&](long from, long to) {
    double acc = 0;
    for (long k = from; k < to; ++k)
      acc += static_cast<double>(velocity[static_cast<std::size_t>(k)]) * velocity[static_cast<std::size_t>(k)];
    return to > from ? std::sqrt(acc / static_cast<double>(to - from)) : 0.0;
  };
  const double rms_before = rms(engage_cycle / 2, engage_cycle), rms_after = rms(cycles - cycles / 5, cycles);

  std::printf("\nresults (%s)\n", fifo ? "SCHED_FIFO" : "SCHED_OTHER fallback");
  print_summary("wake-up latency", wake_s, "us", 1e-3);
  print_summary("step() (incl. timer)", step_s, "us", 1e-3);
  print_summary("cycle work (read..physics)", work_s, "us", 1e-3);
  std::printf("  deadline misses (output after t_k + T): %ld of %ld cycles\n", deadline_misses, cycles);
  std::printf("  overruns (physics also past t_k + T):   %ld; wake-ups a full period late: %ld\n", overruns,
              late_wakeups);
  std::printf("  statuses: ok %ld, saturated %ld, disengaged %ld, faults %ld\n", counts[0], counts[1], counts[2],
              counts[3] + counts[4] + counts[5]);
  std::printf("  platform rms velocity: %.3g m/s before the engage, %.3g m/s over the last fifth (%.3gx)\n", rms_before,
              rms_after, rms_before > 0 ? rms_after / rms_before : 0.0);
  if (steal >= 0)
    std::printf("  hypervisor steal time during the loop: %.0f ms on %s (of %.1f s; /proc/stat, 10 ms ticks)\n", steal,
                cpu >= 0 ? "the loop's CPU" : "all CPUs", opt.duration_s);
  std::printf("  wake-up latency histogram:\n");
  print_histogram(stdout, wake_hist, wake_s.count);

  if (!opt.json.empty()) {
    std::FILE* f = std::fopen(opt.json.c_str(), "w");
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", opt.json.c_str());
      return 1;
    }
    std::fprintf(f, "{\n");
    json_machine(f, "  ");
    std::fprintf(f,
                 ",\n  \"setup\": {\"memory_lock\": \"%s\", \"affinity\": \"%s\", \"scheduler\": \"%s\", "
                 "\"sched_fifo\": %s, \"sched_rt_runtime_us\": \"%s\"},\n",
                 json_escape(lock).c_str(), json_escape(pin).c_str(), json_escape(sched).c_str(),
                 fifo ? "true" : "false", json_escape(rt_throttle).c_str());
    std::fprintf(f, "  \"period_ns\": %ld, \"cycles\": %ld, \"duration_s\": %s, \"engage_cycle\": %ld,\n",
                 opt.period_ns, cycles, json_number(opt.duration_s).c_str(), engage_cycle);
    json_summary(f, "wakeup_latency", wake_s);
    json_summary(f, "step", step_s);
    json_summary(f, "cycle_work", work_s);
    std::fprintf(f, "  \"deadline_misses\": %ld, \"overruns\": %ld, \"late_wakeups\": %ld,\n", deadline_misses,
                 overruns, late_wakeups);
    std::fprintf(f, "  \"statuses\": {\"ok\": %ld, \"saturated\": %ld, \"disengaged\": %ld, \"faults\": %ld},\n",
                 counts[0], counts[1], counts[2], counts[3] + counts[4] + counts[5]);
    std::fprintf(f, "  \"platform_rms_velocity_before_engage\": %s, \"platform_rms_velocity_last_fifth\": %s,\n",
                 json_number(rms_before).c_str(), json_number(rms_after).c_str());
    std::fprintf(f, "  \"steal_ms\": %s,\n", json_number(steal).c_str());
    std::fprintf(f, "  \"wakeup_histogram\": ");
    json_histogram(f, wake_hist);
    std::fprintf(f, "\n}\n");
    std::fclose(f);
    std::printf("\nwritten   %s\n", opt.json.c_str());
  }
  return 0;
}
