// The simulator's speed on one core, every array recorded (issue 9's targets).
//
//   closed loop   sim::run(paper_10hz(), SimulationResult&): every channel of every sample into
//                 memory, with the exact integrator (the default; target >= 1e7 control samples/s)
//                 and with the rk4 reference (10 RK4 steps per sample)
//   cost split    the parts of that loop timed in isolation over the same paper-10hz samples, each
//                 checked to reproduce the closed loop's record bit for bit (so that what is timed is
//                 what the loop does):
//                   base motion  BaseMotion::next(), the sine + band-limited ambient
//                   controller   the loop's controller (sim::detail::make_loop_controller: the
//                                DynamicController behind the loop's virtual interface) on the
//                                record's sensor stream
//                   rig          Rig::sense + actuate + advance on the record's commands (plant,
//                                friction, sensors, noise, converters, delay, target, base sensor);
//                                and the same rig with one feature taken out at a time (friction,
//                                noise, target, base sensor, quantisation): what each one costs
//                   recording    the rows: run() into a sink that drops them, with every row
//                                assembled (record_every = 1) minus with one row (record_every = N);
//                                the store: run() into memory minus run() into that sink
//                   loop glue    the rest of the loop's time (calls, copies, the monitor check)
//                 and, per call (rdtsc, the timer's own cost reported, not subtracted), the rig's
//                 sense / actuate / advance
//   open loop     open_loop_rig_config() (bench_simulation.hpp) stepped by the exact integrator
//                 with u = 0: the rig side of the scipy.signal.lsim comparison of python_bench.py
//
// Every figure is a distribution over `repeats` repetitions, interleaved so that a change in the
// machine's load reaches all of them alike. The figures are per second of the thread's CPU time
// (the median; what a sample costs on one core), with the wall-clock ones beside them: the two
// agree on an idle core and differ by the time the thread waited when other processes share it.
// The process is pinned to one CPU.
//
// Usage: skyreach_sim_bench [--quick] [--repeats R (11; --quick 3)] [--duration S (25)]
//                           [--cpu K|-1] [--json FILE]
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <skyreach/sim/base_motion.hpp>
#include <skyreach/sim/simulation.hpp>

#include "bench_simulation.hpp"
#include "bench_timing.hpp"

using namespace skyreach_bench;
namespace sim = skyreach::sim;

namespace {

constexpr double paper_target = 1e7;  // control samples/s, paper-10hz (issue 9)

struct Options {
  bool quick = false;
  int repeats = 0;  // 0: 11, --quick 3
  double duration_s = 25.0;
  int cpu = -2;  // -2: the last CPU
  std::string json;
};

double thread_cpu_s() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
double wall_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// Quantiles of a small sample (linear interpolation between order statistics).
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] + f * (v[i + 1] - v[i]) : v[i];
}

// One timed thing: per repeat, the wall and CPU seconds of `samples` control samples.
struct Series {
  std::string name;
  double samples = 0;
  std::vector<double> wall, cpu;

  void add(double w, double c) {
    wall.push_back(w);
    cpu.push_back(c);
  }
  // Thread CPU time by default: on an idle core it equals the wall time; on a shared machine it
  // leaves out the time the thread waited for the core.
  double ns_per_sample(bool use_cpu = true, double q = 0.5) const {
    return 1e9 * quantile(use_cpu ? cpu : wall, q) / samples;
  }
  double samples_per_s(bool use_cpu = true, double q = 0.5) const {
    return samples / quantile(use_cpu ? cpu : wall, q);
  }
};

// Times f() once into s.
template <class F>
void timed(Series& s, F&& f) {
  const double w0 = wall_s(), c0 = thread_cpu_s();
  f();
  const double c1 = thread_cpu_s(), w1 = wall_s();
  s.add(w1 - w0, c1 - c0);
}

// Drops every row: what run() costs without storing its records.
class NullSink final : public sim::RecordSink {
 public:
  bool begin(const sim::RecordLayout&, Eigen::Index) override { return true; }
  bool write(Eigen::Index, const double* v) override {
    last_ = v[0];
    return true;
  }
  void end(Eigen::Index) override {}
  double last_ = 0;
};

bool check(const skyreach::ConfigStatus& s, const char* what) {
  if (!s) std::fprintf(stderr, "%s refused: %s: %s\n", what, s.field, s.message);
  return static_cast<bool>(s);
}

// The record's row k of a channel as a vector (n or r columns).
void row(const Eigen::MatrixXd& m, Eigen::Index k, Eigen::VectorXd& out) {
  for (Eigen::Index j = 0; j < m.cols(); ++j) out(j) = m(k, j);
}

// ---------------------------------------------------------------- the parts in isolation
// Each returns the largest |difference| from the closed loop's record (0: bit for bit).

double time_base(const sim::SimulationConfig& cfg, const sim::SimulationResult& rec, Series& s) {
  sim::BaseMotion base;
  base.configure(cfg.excitation, cfg.plant.dofs(), cfg.control_rate_hz(), cfg.seed);
  const Eigen::Index N = rec.samples, n = cfg.plant.dofs();
  std::vector<double> x(static_cast<std::size_t>(N * n)), v(x.size());
  timed(s, [&] {
    for (Eigen::Index k = 0; k < N; ++k) base.next(x.data() + k * n, v.data() + k * n);
  });
  double diff = 0;
  for (Eigen::Index k = 0; k < N; ++k)
    for (Eigen::Index i = 0; i < n; ++i)
      diff = std::max({diff, std::abs(x[static_cast<std::size_t>(k * n + i)] - rec.base_displacement(k, i)),
                       std::abs(v[static_cast<std::size_t>(k * n + i)] - rec.base_velocity(k, i))});
  return diff;
}

double time_controller(const sim::SimulationConfig& cfg, const sim::SimulationResult& rec, Series& s) {
  std::unique_ptr<sim::detail::LoopController> ctl;
  if (!check(sim::detail::make_loop_controller(cfg, ctl), "controller")) return INFINITY;
  const Eigen::Index N = rec.samples, n = cfg.plant.dofs(), r = cfg.plant.actuators();
  Eigen::VectorXd d(n), g(n), b(n);
  std::vector<double> u(static_cast<std::size_t>(N * r));
  // The inputs are copied into the loop's vectors inside the timed loop, as the rig's readings are.
  timed(s, [&] {
    for (Eigen::Index k = 0; k < N; ++k) {
      row(rec.measured_relative_displacement, k, d);
      row(rec.measured_velocity, k, g);
      row(rec.measured_base_velocity, k, b);
      if (k == rec.engage_index) ctl->engage();
      ctl->step(d, g, b);
      for (Eigen::Index j = 0; j < r; ++j) u[static_cast<std::size_t>(k * r + j)] = ctl->output(j);
    }
  });
  double diff = 0;
  for (Eigen::Index k = 0; k < N; ++k)
    for (Eigen::Index j = 0; j < r; ++j)
      diff = std::max(diff, std::abs(u[static_cast<std::size_t>(k * r + j)] - rec.control(k, j)));
  return diff;
}

// The rig over the record's commands and base motion: sense at t_k, actuate, advance [t_k, t_k+1).
double time_rig(const sim::RigConfig& rc, const sim::SimulationResult& rec, const BaseSamples& base, Series& s) {
  sim::Rig rig;
  if (!check(rig.configure(rc), "rig")) return INFINITY;
  const Eigen::Index N = rec.samples, n = rig.dofs(), r = rig.actuators();
  std::vector<double> gap(static_cast<std::size_t>(N * n)), geo(gap.size()), u(static_cast<std::size_t>(N * r));
  for (Eigen::Index k = 0; k < N; ++k)
    for (Eigen::Index j = 0; j < r; ++j) u[static_cast<std::size_t>(k * r + j)] = rec.control(k, j);
  timed(s, [&] {
    rig.start(base.x(0), base.v(0));
    for (Eigen::Index k = 0; k < N; ++k) {
      rig.sense(base.x(k), base.v(k));
      for (Eigen::Index i = 0; i < n; ++i) {
        gap[static_cast<std::size_t>(k * n + i)] = rig.gap()(i);
        geo[static_cast<std::size_t>(k * n + i)] = rig.geophone()(i);
      }
      rig.actuate(u.data() + k * r);
      if (k + 1 < N) rig.advance(base.x(k), base.v(k), base.x(k + 1), base.v(k + 1));
    }
  });
  double diff = 0;
  for (Eigen::Index k = 0; k < N; ++k)
    for (Eigen::Index i = 0; i < n; ++i)
      diff =
          std::max({diff, std::abs(gap[static_cast<std::size_t>(k * n + i)] - rec.measured_relative_displacement(k, i)),
                    std::abs(geo[static_cast<std::size_t>(k * n + i)] - rec.measured_velocity(k, i))});
  return diff;
}

// Per call (timer included) of the rig's three calls over the record.
struct RigCalls {
  Summary sense, actuate, advance;
};
bool rig_calls(const sim::SimulationConfig& cfg, const sim::SimulationResult& rec, const BaseSamples& base, double tpn,
               RigCalls& out) {
  sim::Rig rig;
  if (!check(rig.configure(cfg.rig()), "rig")) return false;
  const Eigen::Index N = rec.samples, r = cfg.plant.actuators();
  std::vector<std::uint32_t> a(static_cast<std::size_t>(N)), b(a.size()), c(a.size() - 1);
  std::vector<double> u(static_cast<std::size_t>(r));
  rig.start(base.x(0), base.v(0));
  for (Eigen::Index k = 0; k < N; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    for (Eigen::Index j = 0; j < r; ++j) u[static_cast<std::size_t>(j)] = rec.control(k, j);
    std::uint64_t t0 = ticks_begin();
    rig.sense(base.x(k), base.v(k));
    std::uint64_t t1 = ticks_end();
    a[kk] = clamp_ticks(t1 - t0);
    t0 = ticks_begin();
    rig.actuate(u.data());
    t1 = ticks_end();
    b[kk] = clamp_ticks(t1 - t0);
    if (k + 1 == N) break;
    t0 = ticks_begin();
    rig.advance(base.x(k), base.v(k), base.x(k + 1), base.v(k + 1));
    t1 = ticks_end();
    c[kk] = clamp_ticks(t1 - t0);
  }
  out.sense = summarise(a, tpn);
  out.actuate = summarise(b, tpn);
  out.advance = summarise(c, tpn);
  return true;
}

// The linear open loop, u = 0: the rig side of the lsim comparison.
double time_open_loop(const sim::RigConfig& rc, const BaseSamples& base, Series& s, double* checksum) {
  sim::Rig rig;
  if (!check(rig.configure(rc), "open-loop rig")) return -1;
  const Eigen::Index N = base.samples;
  const double zero = 0.0;
  double sum = 0;
  timed(s, [&] {
    rig.start(base.x(0), base.v(0));
    for (Eigen::Index k = 0; k < N; ++k) {
      rig.sense(base.x(k), base.v(k));
      sum += rig.gap()(0) + rig.geophone()(0);
      rig.actuate(&zero);
      if (k + 1 < N) rig.advance(base.x(k), base.v(k), base.x(k + 1), base.v(k + 1));
    }
  });
  *checksum = sum;
  return 0;
}

// ---------------------------------------------------------------- output
void print_series(const char* label, const Series& s) {
  std::printf("  %-40s %8.1f ns/sample %10.4g samples/s  (CPU min..max %.4g..%.4g; wall median %.4g, min..max "
              "%.4g..%.4g)\n",
              label, s.ns_per_sample(), s.samples_per_s(), s.samples_per_s(true, 1.0), s.samples_per_s(true, 0.0),
              s.samples_per_s(false), s.samples_per_s(false, 1.0), s.samples_per_s(false, 0.0));
}

void json_series(std::FILE* f, const char* key, const Series& s, const char* indent, bool last = false) {
  auto list = [&](const std::vector<double>& v) {
    std::string o = "[";
    for (std::size_t i = 0; i < v.size(); ++i) o += (i ? ", " : "") + json_number(v[i]);
    return o + "]";
  };
  std::fprintf(f,
               "%s\"%s\": {\"samples\": %.0f, \"samples_per_s\": %s, \"ns_per_sample\": %s,\n"
               "%s  \"samples_per_s_min\": %s, \"samples_per_s_p25\": %s, \"samples_per_s_p75\": %s, "
               "\"samples_per_s_max\": %s,\n"
               "%s  \"wall_samples_per_s\": %s, \"wall_ns_per_sample\": %s, \"wall_s\": %s, \"cpu_s\": %s}%s\n",
               indent, key, s.samples, json_number(s.samples_per_s()).c_str(), json_number(s.ns_per_sample()).c_str(),
               indent, json_number(s.samples_per_s(true, 1.0)).c_str(),
               json_number(s.samples_per_s(true, 0.75)).c_str(), json_number(s.samples_per_s(true, 0.25)).c_str(),
               json_number(s.samples_per_s(true, 0.0)).c_str(), indent, json_number(s.samples_per_s(false)).c_str(),
               json_number(s.ns_per_sample(false)).c_str(), list(s.wall).c_str(), list(s.cpu).c_str(), last ? "" : ",");
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--quick")
      o.quick = true;
    else if (a == "--repeats" && has)
      o.repeats = std::atoi(argv[++i]);
    else if (a == "--duration" && has)
      o.duration_s = std::atof(argv[++i]);
    else if (a == "--cpu" && has)
      o.cpu = std::atoi(argv[++i]);
    else if (a == "--json" && has)
      o.json = argv[++i];
    else {
      std::fprintf(stderr, "usage: %s [--quick] [--repeats R] [--duration S] [--cpu K|-1] [--json FILE]\n", argv[0]);
      return false;
    }
  }
  if (o.repeats <= 0) o.repeats = o.quick ? 3 : 11;
  return o.duration_s > 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  if (!parse(argc, argv, opt)) return 2;
  std::printf("skyreach simulator speed (one core, every array recorded)\n");
  print_machine(stdout);
  const int cpu = opt.cpu == -2 ? static_cast<int>(std::thread::hardware_concurrency()) - 1 : opt.cpu;
  std::string pin = "not pinned";
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    pin = sched_setaffinity(0, sizeof set, &set) == 0 ? "pinned to CPU " + std::to_string(cpu)
                                                      : std::string("pinning refused: ") + std::strerror(errno);
  }
  double load[3] = {-1, -1, -1};
  if (getloadavg(load, 3) < 1) load[0] = -1;
  std::printf("process   %s; load average %.2f at start\n", pin.c_str(), load[0]);

  // ---- the scenarios ----
  sim::SimulationConfig exact = sim::SimulationConfig::paper_10hz();
  exact.duration = opt.duration_s;
  exact.engage_at = std::min(exact.engage_at, opt.duration_s / 5.0);
  sim::SimulationConfig rk4 = exact;
  rk4.integrator = sim::Integrator::Rk4;
  sim::SimulationConfig one_row = exact;  // every row but the first skipped
  one_row.record_every = static_cast<long long>(exact.samples());
  const Eigen::Index N = exact.samples();
  const double Nd = static_cast<double>(N);
  std::printf("scenario  paper-10hz, %g s at %g Hz = %ld control samples, engaged at %g s; %d repeats%s\n",
              opt.duration_s, exact.control_rate_hz(), static_cast<long>(N), exact.engage_at, opt.repeats,
              opt.quick ? " (--quick)" : "");

  // Reference records (also warm the caches and the allocator).
  sim::SimulationResult rec, rec_rk4;
  if (!check(sim::run(exact, rec), "paper-10hz (exact)") || !check(sim::run(rk4, rec_rk4), "paper-10hz (rk4)"))
    return 1;
  BaseSamples base;
  if (!check(base_samples(exact, N, base), "base motion")) return 1;
  const sim::RigConfig open_cfg = open_loop_rig_config();

  // run()'s fixed cost (validation, the controller's design, the rig's exponentials): a 100-sample run.
  sim::SimulationConfig brief = exact;
  brief.duration = 100.0 / exact.control_rate_hz();
  Series setup{"run() of 100 samples", 100.0, {}, {}};
  Series loop_exact{"closed loop, exact", Nd, {}, {}}, loop_rk4{"closed loop, rk4", Nd, {}, {}};
  Series loop_null{"closed loop, exact, rows dropped", Nd, {}, {}};
  Series loop_none{"closed loop, exact, one row", Nd, {}, {}};
  Series base_s{"base motion", Nd, {}, {}}, ctl_s{"controller", Nd, {}, {}}, rig_s{"rig (exact)", Nd, {}, {}};
  Series rig_rk4_s{"rig (rk4)", Nd, {}, {}}, open_s{"open loop (exact, linear)", Nd, {}, {}};
  double diff_base = 0, diff_ctl = 0, diff_rig = 0, diff_rig_rk4 = 0, open_sum = 0;
  // The rig's cost by feature: the same rig and commands with one feature taken out.
  struct Ablation {
    const char* key;
    const char* what;
    sim::RigConfig config;
  };
  std::vector<Ablation> ablations;
  {
    sim::RigConfig c = exact.rig();
    c.plant.friction.setZero();
    ablations.push_back({"friction", "Coulomb friction (stick/slip events)", c});
    c = exact.rig();
    c.sensors.gap_noise_density = c.sensors.geophone_noise_density = 0.0;
    ablations.push_back({"sensor_noise", "sensor noise", c});
    c = exact.rig();
    c.target_frequency_hz.resize(0);
    c.target_damping.resize(0);
    ablations.push_back({"skyhook_target", "ideal skyhook target", c});
    c = exact.rig();
    c.base_sensor = false;
    ablations.push_back({"base_sensor", "base-velocity sensor", c});
    c = exact.rig();
    c.sensors.quantise = false;
    ablations.push_back({"quantisation", "ADC/DAC quantisation", c});
  }
  std::vector<Series> ablation_s;
  for (const Ablation& a : ablations) ablation_s.push_back(Series{a.key, Nd, {}, {}});
  for (int rep = 0; rep < opt.repeats; ++rep) {
    {
      sim::SimulationResult r;
      timed(loop_exact, [&] { sim::run(exact, r); });
    }
    {
      sim::SimulationResult r;
      timed(loop_rk4, [&] { sim::run(rk4, r); });
    }
    {
      NullSink sink;
      sim::RunInfo info;
      timed(loop_null, [&] { sim::run(exact, sink, info); });
    }
    {
      NullSink sink;
      sim::RunInfo info;
      timed(loop_none, [&] { sim::run(one_row, sink, info); });
    }
    {
      sim::SimulationResult r;
      timed(setup, [&] { sim::run(brief, r); });
    }
    diff_base = std::max(diff_base, time_base(exact, rec, base_s));
    diff_ctl = std::max(diff_ctl, time_controller(exact, rec, ctl_s));
    diff_rig = std::max(diff_rig, time_rig(exact.rig(), rec, base, rig_s));
    diff_rig_rk4 = std::max(diff_rig_rk4, time_rig(rk4.rig(), rec_rk4, base, rig_rk4_s));
    for (std::size_t a = 0; a < ablations.size(); ++a) time_rig(ablations[a].config, rec, base, ablation_s[a]);
    if (time_open_loop(open_cfg, base, open_s, &open_sum) < 0) return 1;
  }
  const double tpn = calibrate_ticks_per_ns(50);
  const Summary overhead = timer_overhead(tpn, 200000);
  RigCalls calls;
  if (!rig_calls(exact, rec, base, tpn, calls)) return 1;

  // ---- the split (medians of wall time per sample) ----
  const double t_loop = loop_exact.ns_per_sample(), t_null = loop_null.ns_per_sample(),
               t_none = loop_none.ns_per_sample();
  struct Part {
    const char* name;
    double ns;
  } parts[] = {
      {"controller step (incl. the loop's virtual call)", ctl_s.ns_per_sample()},
      {"rig: plant + sensors + noise (sense, actuate, advance)", rig_s.ns_per_sample()},
      {"base motion generation", base_s.ns_per_sample()},
      {"recording: row assembly", t_null - t_none},
      {"recording: storing the row (SimulationResult)", t_loop - t_null},
      {"loop glue (the rest)", t_none - ctl_s.ns_per_sample() - rig_s.ns_per_sample() - base_s.ns_per_sample()},
  };

  std::printf("\nclosed loop, paper-10hz, median CPU time of %d repeats (every channel of every sample into memory)\n",
              opt.repeats);
  print_series("exact integrator (default)", loop_exact);
  print_series("rk4 reference (10 RK4 steps per sample)", loop_rk4);
  std::printf("  run()'s fixed cost (a run of 100 samples): %.2f ms, %.1f%% of a %g s run\n",
              1e3 * quantile(setup.cpu, 0.5), 100.0 * quantile(setup.cpu, 0.5) / quantile(loop_exact.cpu, 0.5),
              opt.duration_s);
  std::printf("  exact / rk4: %.2fx (wall %.2fx); exact: %.0fx real time\n",
              loop_exact.samples_per_s() / loop_rk4.samples_per_s(),
              loop_exact.samples_per_s(false) / loop_rk4.samples_per_s(false),
              loop_exact.samples_per_s() / exact.control_rate_hz());
  std::printf("\ncost per control sample (CPU time), exact, each part timed in isolation over the same samples:\n");
  for (const Part& p : parts) std::printf("  %-56s %8.1f ns  %5.1f%%\n", p.name, p.ns, 100.0 * p.ns / t_loop);
  std::printf("  %-56s %8.1f ns\n", "closed loop", t_loop);
  std::printf("  rig (rk4) in isolation %.1f ns per sample\n", rig_rk4_s.ns_per_sample());
  std::printf("  the rig's %.1f ns by feature (the rig without it is that much faster):", rig_s.ns_per_sample());
  for (std::size_t a = 0; a < ablations.size(); ++a)
    std::printf("%s %s %.1f", a ? "," : "", ablations[a].what, rig_s.ns_per_sample() - ablation_s[a].ns_per_sample());
  std::printf(" ns; the linear core (none of them) %.1f ns\n", open_s.ns_per_sample());
  std::printf("  the isolated parts reproduce the loop's record: max |diff| base %.3g, controller %.3g V, rig %.3g "
              "(rk4 %.3g)%s\n",
              diff_base, diff_ctl, diff_rig, diff_rig_rk4,
              diff_base == 0 && diff_ctl == 0 && diff_rig == 0 && diff_rig_rk4 == 0 ? " (bit for bit)" : "");
  std::printf("  rig per call (timer included, empty pair p50 %.1f ns): sense p50 %.0f p99 %.0f, actuate p50 %.0f "
              "p99 %.0f, advance p50 %.0f p99 %.0f max %.0f ns\n",
              overhead.p50_ns, calls.sense.p50_ns, calls.sense.p99_ns, calls.actuate.p50_ns, calls.actuate.p99_ns,
              calls.advance.p50_ns, calls.advance.p99_ns, calls.advance.max_ns);
  std::printf("\nopen loop (linear plant + sensors, u = 0; lsim's counterpart): ");
  print_series("", open_s);

  // ---- targets ----
  const double measured = loop_exact.samples_per_s(), measured_wall = loop_exact.samples_per_s(false);
  std::printf("\ntarget    paper-10hz >= %.0e samples/s: %s\n", paper_target,
              measured >= paper_target ? "met" : "MISSED");
  if (measured < paper_target) {
    std::printf("          measured %.3g (wall %.3g), %.1fx short: %.0f ns per sample against a budget of %.0f; "
                "largest costs:",
                measured, measured_wall, paper_target / measured, t_loop, 1e9 / paper_target);
    std::vector<Part> sorted(std::begin(parts), std::end(parts));
    std::sort(sorted.begin(), sorted.end(), [](const Part& a, const Part& b) { return a.ns > b.ns; });
    for (int i = 0; i < 3; ++i)
      std::printf("%s %s %.0f ns", i ? "," : "", sorted[static_cast<std::size_t>(i)].name,
                  sorted[static_cast<std::size_t>(i)].ns);
    std::printf("\n");
  }
  if (getloadavg(load, 3) < 1) load[0] = -1;

  if (!opt.json.empty()) {
    std::FILE* f = std::fopen(opt.json.c_str(), "w");
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", opt.json.c_str());
      return 1;
    }
    std::fprintf(f, "{\n");
    json_machine(f, "  ");
    std::fprintf(f, ",\n  \"process\": {\"affinity\": \"%s\", \"load_average_1min_at_end\": %s},\n",
                 json_escape(pin).c_str(), json_number(load[0]).c_str());
    std::fprintf(f,
                 "  \"scenario\": \"paper-10hz\", \"duration_s\": %s, \"samples\": %ld, \"repeats\": %d, "
                 "\"quick\": %s,\n",
                 json_number(opt.duration_s).c_str(), static_cast<long>(N), opt.repeats, opt.quick ? "true" : "false");
    std::fprintf(f, "  \"closed_loop\": {\n");
    json_series(f, "exact", loop_exact, "    ");
    json_series(f, "rk4", loop_rk4, "    ");
    json_series(f, "exact_rows_dropped", loop_null, "    ");
    json_series(f, "exact_one_row", loop_none, "    ");
    json_series(f, "exact_100_samples", setup, "    ", true);
    std::fprintf(f, "  },\n  \"components\": {\n");
    json_series(f, "base_motion", base_s, "    ");
    json_series(f, "controller", ctl_s, "    ");
    json_series(f, "rig", rig_s, "    ");
    json_series(f, "rig_rk4", rig_rk4_s, "    ", true);
    std::fprintf(f, "  },\n  \"rig_without\": {\n");
    for (std::size_t a = 0; a < ablations.size(); ++a)
      json_series(f, ablations[a].key, ablation_s[a], "    ", a + 1 == ablations.size());
    std::fprintf(f,
                 "  },\n  \"split_ns_per_sample\": {\"controller\": %s, \"rig\": %s, \"base_motion\": %s, "
                 "\"recording_rows\": %s, \"recording_store\": %s, \"loop_glue\": %s, \"closed_loop\": %s},\n",
                 json_number(parts[0].ns).c_str(), json_number(parts[1].ns).c_str(), json_number(parts[2].ns).c_str(),
                 json_number(parts[3].ns).c_str(), json_number(parts[4].ns).c_str(), json_number(parts[5].ns).c_str(),
                 json_number(t_loop).c_str());
    std::fprintf(f, "  \"rig_calls\": {\"timer_overhead_p50_ns\": %s, \"sense\": {",
                 json_number(overhead.p50_ns).c_str());
    json_summary_fields(f, calls.sense, "");
    std::fprintf(f, "},\n    \"actuate\": {");
    json_summary_fields(f, calls.actuate, "");
    std::fprintf(f, "},\n    \"advance\": {");
    json_summary_fields(f, calls.advance, "");
    std::fprintf(f,
                 "}},\n  \"reproduces_record_max_abs_diff\": {\"base_motion\": %s, \"controller\": %s, \"rig\": %s, "
                 "\"rig_rk4\": %s},\n",
                 json_number(diff_base).c_str(), json_number(diff_ctl).c_str(), json_number(diff_rig).c_str(),
                 json_number(diff_rig_rk4).c_str());
    std::fprintf(f, "  \"open_loop\": {\n");
    json_series(f, "exact", open_s, "    ", true);
    std::fprintf(f, "  },\n  \"target\": {\"paper_10hz_samples_per_s\": %s, \"met\": %s}\n}\n",
                 json_number(paper_target).c_str(), measured >= paper_target ? "true" : "false");
    std::fclose(f);
    std::printf("\nwritten   %s\n", opt.json.c_str());
  }
  return 0;
}
