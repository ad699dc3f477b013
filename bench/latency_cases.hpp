// The timed cases of the latency benchmark (latency_bench.cpp): run_family<F>() times every case of
// one family. Each family is instantiated in its own translation unit (latency_<family>.cpp), with
// its instruction-count cases (instruction_count.hpp), so that each of the twelve controller types
// is compiled once for both programs and the families compile in parallel.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include <pthread.h>
#include <sched.h>

#include <atomic>

#include <skyreach/telemetry.hpp>

#include "bench_cases.hpp"
#include "bench_timing.hpp"

namespace skyreach_bench {

struct Options {
  std::size_t samples = 10000000;  // timed samples per case
  std::string cases;               // substring filter
  int cpu = -2;                    // -2: the last CPU; -1: no pinning
  std::string json;
  int priority = 80;  // SCHED_FIFO priority while timing; 0: SCHED_OTHER
  bool quick = false;
  bool wants(const char* name) const { return cases.empty() || std::string(name).find(cases) != std::string::npos; }
};

struct CaseResult {
  CaseInfo info{};
  Eigen::Index dofs = 0, parameters = 0;
  std::size_t passes = 0;
  Summary summary;
  Histogram histogram;
  double batch_mean_ns = 0;
  double engage_step_ns = 0;  // median over passes of the engage sample's step
  long status_counts[6] = {0, 0, 0, 0, 0, 0};
  double replay_max_diff = 0, replay_max_output = 0;
  double worst_at_s = 0;  // time in the record of the slowest step
  std::size_t worst_pass = 0;
};

// The whole timing protocol of one case (see latency_bench.cpp).
inline std::size_t passes_for(std::size_t samples, Eigen::Index per_pass) {
  return (samples + static_cast<std::size_t>(per_pass) - 1) / static_cast<std::size_t>(per_pass);
}

template <typename Ctl>
bool run_case(const CaseInfo& info, const Recording& rec, const Options& opt, double tpn, CaseResult& out) {
  using Scalar = typename ControllerTraits<Ctl>::Scalar;
  const Stream<Scalar> s = stream_of<Scalar>(rec);
  std::unique_ptr<Ctl> ctl = make_controller<Ctl>(info);
  if (!ctl) return false;
  const Eigen::Index N = s.samples, ke = s.engage;
  if (ke < 0 || ke >= N) {
    std::fprintf(stderr, "%s: the record is never engaged\n", info.name);
    return false;
  }
  out.info = info;
  out.dofs = ctl->dofs();
  out.parameters = ctl->parameters();

  // Warm-up pass, untimed: the record's controller outputs, replayed.
  const Eigen::MatrixXd& recorded_u = rec.control;
  ctl->reset();
  for (Eigen::Index k = 0; k < N; ++k) {
    if (k == ke) ctl->engage();
    step_at(*ctl, s, k);
    for (Eigen::Index j = 0; j < ctl->actuators(); ++j) {
      const double u = static_cast<double>(ctl->output()(j));
      out.replay_max_diff = std::max(out.replay_max_diff, std::abs(u - recorded_u(k, j)));
      out.replay_max_output = std::max(out.replay_max_output, std::abs(recorded_u(k, j)));
    }
  }

  // Timed passes.
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const Eigen::Index per_pass = N - ke;
  out.passes = passes_for(opt.samples, per_pass);
  std::vector<std::uint32_t> ticks(opt.samples);
  std::memset(ticks.data(), 0, ticks.size() * sizeof(std::uint32_t));  // touch every page before timing
  std::vector<std::uint32_t> engage_ticks;
  std::size_t i = 0;
  for (std::size_t p = 0; p < out.passes && i < ticks.size(); ++p) {
    // Between passes (untimed) give the CPU away for a while. Under SCHED_FIFO the kernel throttles
    // a real-time task that runs more than sched_rt_runtime_us (950 ms) of every second for the rest
    // of that second: a pass is 25-60 ms of work, so 10 ms of sleep keeps the duty cycle below that
    // and no timed call is stretched by a 50 ms throttle (it also lets the CPU's other work run).
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ctl->reset();
    for (Eigen::Index k = 0; k < ke; ++k) step_at(*ctl, s, k);
    ctl->engage();
    for (Eigen::Index k = ke; k < N && i < ticks.size(); ++k, ++i) {
      const std::uint64_t t0 = ticks_begin();
      const skyreach::StepStatus st = step_at(*ctl, s, k);
      const std::uint64_t t1 = ticks_end();
      ticks[i] = clamp_ticks(t1 - t0);
      ++out.status_counts[static_cast<int>(st)];
    }
    engage_ticks.push_back(ticks[p * static_cast<std::size_t>(per_pass)]);
  }
  out.summary = summarise(ticks, tpn, &out.histogram);
  out.worst_pass = out.summary.argmax / static_cast<std::size_t>(per_pass);
  out.worst_at_s =
      static_cast<double>(ke + static_cast<Eigen::Index>(out.summary.argmax % static_cast<std::size_t>(per_pass))) /
      rec.sample_rate_hz;
  out.engage_step_ns = summarise(engage_ticks, tpn).p50_ns;

  // Batch pass: the engaged segment timed as a whole.
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ctl->reset();
  for (Eigen::Index k = 0; k < ke; ++k) step_at(*ctl, s, k);
  ctl->engage();
  const std::uint64_t b0 = ticks_begin();
  for (Eigen::Index k = ke; k < N; ++k) step_at(*ctl, s, k);
  const std::uint64_t b1 = ticks_end();
  out.batch_mean_ns = static_cast<double>(b1 - b0) / tpn / static_cast<double>(per_pass);
  return true;
}

// Every case of family F selected by opt.cases, appended to out; false if one could not run.
template <Family F>
bool run_family(const Recording& rec, const Options& opt, double ticks_per_ns, std::vector<CaseResult>& out) {
  bool ok = true;
  for_each_case_in<F>([&](auto tag, const CaseInfo& info) {
    if (!ok || !opt.wants(info.name)) return;
    using Ctl = typename decltype(tag)::type;
    CaseResult r;
    if (!run_case<Ctl>(info, rec, opt, ticks_per_ns, r)) {
      ok = false;
      return;
    }
    out.push_back(std::move(r));
  });
  return ok;
}

// The denormal case (issue 8): the same engaged segment with every sample scaled down to the
// subnormal range (gap ~1e-310 m in double, ~1e-40 m in float), against the normal stream, in the
// same run, passes interleaved; per-step batch means (the minimum over passes) and their ratio. A
// fixed-cost step() gives a ratio near 1.
struct DenormalResult {
  const char* name = "";
  double scale = 0.0;
  double normal_ns = 0.0, tiny_ns = 0.0;
  long tiny_faults = 0;
};

template <typename Ctl>
DenormalResult run_denormal(const CaseInfo& info, const Recording& rec, double tpn, int passes) {
  using Scalar = typename ControllerTraits<Ctl>::Scalar;
  DenormalResult out;
  out.name = info.name;
  out.scale = std::is_same<Scalar, float>::value ? 1e-35 : 1e-305;
  const Stream<Scalar> normal = stream_of<Scalar>(rec);
  Stream<Scalar> tiny = normal;
  for (auto& v : tiny.gap) v = static_cast<Scalar>(static_cast<double>(v) * out.scale);
  for (auto& v : tiny.geophone) v = static_cast<Scalar>(static_cast<double>(v) * out.scale);
  std::unique_ptr<Ctl> ctl = make_controller<Ctl>(info);
  if (!ctl) return out;
  const Eigen::Index N = normal.samples, ke = normal.engage;
  auto pass = [&](const Stream<Scalar>& s, long* faults) {
    ctl->reset();
    for (Eigen::Index k = 0; k < ke; ++k) step_at(*ctl, s, k);
    ctl->engage();
    long f = 0;
    const std::uint64_t t0 = ticks_begin();
    for (Eigen::Index k = ke; k < N; ++k) f += skyreach::is_fault(step_at(*ctl, s, k)) ? 1 : 0;
    const std::uint64_t t1 = ticks_end();
    if (faults) *faults += f;
    return static_cast<double>(t1 - t0) / tpn / static_cast<double>(N - ke);
  };
  out.normal_ns = out.tiny_ns = 1e300;
  for (int p = 0; p < passes; ++p) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    out.normal_ns = std::min(out.normal_ns, pass(normal, nullptr));
    out.tiny_ns = std::min(out.tiny_ns, pass(tiny, &out.tiny_faults));
  }
  return out;
}

// The denormal case of every fixed-size SDOF controller (latency_sdof.cpp).
std::vector<DenormalResult> run_denormal_sdof(const Recording& rec, double tpn, int passes);

extern template bool run_family<Family::Sdof>(const Recording&, const Options&, double, std::vector<CaseResult>&);
extern template bool run_family<Family::Dof3Diagonal>(const Recording&, const Options&, double,
                                                      std::vector<CaseResult>&);
extern template bool run_family<Family::Dof6Symmetric>(const Recording&, const Options&, double,
                                                       std::vector<CaseResult>&);

// What publishing telemetry adds to step() (telemetry.hpp, issue 10): the engaged record timed per
// call as step() alone, as step() followed by publish() into a TelemetryChannel, and as that with a
// reader thread on another CPU reading the channel back to back (the worst case for the writer: its
// stores then miss the lines the reader holds). The three passes alternate (A B C A B C ...), each
// with the latency protocol of run_case (reset, 5 s untimed, engage, every engaged call timed, 10 ms
// of sleep before it), so the machine's state drifts the same way for all three; each round also
// times one whole engaged pass of step() and of step() + publish() (batch means, no timer per
// call). The reader runs SCHED_OTHER, and sleeps outside the C passes.
struct TelemetryResult {
  const char* name = "";
  std::size_t words = 0;   // words one publish writes
  std::size_t passes = 0;  // per variant
  Summary step, step_publish, step_publish_reader;
  // One timer pair around each engaged pass (as run_case's batch mean), the minimum over passes:
  // the cost per step without the timer, step() and step() + publish().
  double batch_step_ns = 0, batch_step_publish_ns = 0;
  bool with_reader = false;  // false on a single CPU
  std::string reader_placement;
  std::uint64_t reader_reads = 0, reader_retries = 0, reader_busy = 0;
};

template <typename Ctl>
TelemetryResult run_telemetry(const CaseInfo& info, const Recording& rec, std::size_t samples, double tpn,
                              int reader_cpu) {
  using Tr = ControllerTraits<Ctl>;
  using Scalar = typename Tr::Scalar;
  using Channel = skyreach::TelemetryChannel<Scalar, Tr::dofs, Tr::actuators, Tr::parameters>;
  TelemetryResult out;
  out.name = info.name;
  const Stream<Scalar> s = stream_of<Scalar>(rec);
  std::unique_ptr<Ctl> ctl = make_controller<Ctl>(info);
  auto ch = std::make_unique<Channel>();
  if (!ctl || !ch->configure_for(*ctl).ok()) return out;
  out.words = ch->words_per_frame();
  const Eigen::Index N = s.samples, ke = s.engage;
  const Eigen::Index per_pass = N - ke;
  out.passes = passes_for(samples, per_pass);
  out.with_reader = std::thread::hardware_concurrency() >= 2;

  std::atomic<bool> reading{false}, quit{false};
  std::atomic<std::uint64_t> reads{0}, retries{0}, busy{0};
  std::string placement = "unpinned";
  std::thread reader;
  if (out.with_reader) {
    reader = std::thread([&]() {
      sched_param sp{};
      pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);  // not the benchmark's SCHED_FIFO
      typename Channel::Frame f;
      std::uint64_t n = 0, r = 0, b = 0;
      while (!quit.load(std::memory_order_relaxed)) {
        if (!reading.load(std::memory_order_relaxed)) {
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
          continue;
        }
        const skyreach::TelemetryReadResult res = ch->read(f, 1000);
        n += res.ok() ? 1 : 0;
        b += res.status == skyreach::TelemetryRead::Busy ? 1 : 0;
        r += res.retries;
      }
      reads = n;
      retries = r;
      busy = b;
    });
    if (reader_cpu >= 0) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(reader_cpu, &set);
      placement = pthread_setaffinity_np(reader.native_handle(), sizeof set, &set) == 0
                      ? "CPU " + std::to_string(reader_cpu)
                      : "unpinned (pinning failed)";
    }
  }
  out.reader_placement = placement;

  const std::size_t n_timed = out.passes * static_cast<std::size_t>(per_pass);
  std::vector<std::uint32_t> ticks[3];
  for (auto& t : ticks) t.assign(n_timed, 0);  // touched before timing
  std::size_t filled = 0;
  double batch[2] = {1e300, 1e300};
  for (std::size_t p = 0; p < out.passes; ++p) {
    // The batch passes (no reader), then the timed ones.
    reading.store(false, std::memory_order_relaxed);
    for (int v = 0; v < 2; ++v) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      ctl->reset();
      for (Eigen::Index k = 0; k < ke; ++k) {
        step_at(*ctl, s, k);
        if (v) ch->publish(*ctl);
      }
      ctl->engage();
      const std::uint64_t b0 = ticks_begin();
      if (v) {
        for (Eigen::Index k = ke; k < N; ++k) {
          step_at(*ctl, s, k);
          ch->publish(*ctl);
        }
      } else {
        for (Eigen::Index k = ke; k < N; ++k) step_at(*ctl, s, k);
      }
      const std::uint64_t b1 = ticks_end();
      batch[v] = std::min(batch[v], static_cast<double>(b1 - b0) / tpn / static_cast<double>(per_pass));
    }
    for (int v = 0; v < 3; ++v) {
      if (v == 2 && !out.with_reader) continue;
      const bool publish = v > 0;
      reading.store(v == 2, std::memory_order_relaxed);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));  // see run_case
      ctl->reset();
      for (Eigen::Index k = 0; k < ke; ++k) {
        step_at(*ctl, s, k);
        if (publish) ch->publish(*ctl);
      }
      ctl->engage();
      std::uint32_t* t = ticks[v].data() + filled;
      if (publish) {
        for (Eigen::Index k = ke; k < N; ++k) {
          const std::uint64_t t0 = ticks_begin();
          step_at(*ctl, s, k);
          ch->publish(*ctl);
          const std::uint64_t t1 = ticks_end();
          *t++ = clamp_ticks(t1 - t0);
        }
      } else {
        for (Eigen::Index k = ke; k < N; ++k) {
          const std::uint64_t t0 = ticks_begin();
          step_at(*ctl, s, k);
          const std::uint64_t t1 = ticks_end();
          *t++ = clamp_ticks(t1 - t0);
        }
      }
    }
    filled += static_cast<std::size_t>(per_pass);
  }
  reading.store(false);
  quit.store(true);
  if (reader.joinable()) reader.join();
  out.reader_reads = reads;
  out.reader_retries = retries;
  out.reader_busy = busy;
  out.batch_step_ns = batch[0];
  out.batch_step_publish_ns = batch[1];
  out.step = summarise(ticks[0], tpn);
  out.step_publish = summarise(ticks[1], tpn);
  if (out.with_reader) out.step_publish_reader = summarise(ticks[2], tpn);
  return out;
}

// The telemetry case `name` of family F, through run_telemetry(); reader_cpu < 0: the reader is
// not pinned. Compiled, as run_family, in the family's own unit (latency_sdof.cpp: sdof_double_fixed,
// latency_6dof.cpp: 6dof_sym_double_fixed).
template <Family F>
std::vector<TelemetryResult> run_telemetry_family(const char* name, const Recording& rec, std::size_t samples,
                                                  double tpn, int reader_cpu) {
  std::vector<TelemetryResult> out;
  for_each_case_in<F>([&](auto tag, const CaseInfo& info) {
    if (std::string(info.name) == name)
      out.push_back(run_telemetry<typename decltype(tag)::type>(info, rec, samples, tpn, reader_cpu));
  });
  return out;
}
extern template std::vector<TelemetryResult> run_telemetry_family<Family::Sdof>(const char*, const Recording&,
                                                                                std::size_t, double, int);
extern template std::vector<TelemetryResult> run_telemetry_family<Family::Dof6Symmetric>(const char*, const Recording&,
                                                                                         std::size_t, double, int);

// Per-call cost of the simulator's rig, sense / actuate / advance (bench_simulation.cpp).
struct PlantResult {
  const char* integrator = "";
  Summary sense, actuate, advance;
  double max_diff_u = 0, max_diff_gap = 0, max_diff_geo = 0;
  double sim_run_ns_per_sample = 0, sim_run_samples_per_s = 0;
  int sim_run_repeats = 0;
};
bool run_plant(const Recording& sdof, double ticks_per_ns, bool quick, PlantResult& out);

}  // namespace skyreach_bench
