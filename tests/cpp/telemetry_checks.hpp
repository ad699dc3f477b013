// Shared by tests/cpp/test_telemetry.cpp and tests/cpp/tsan/telemetry.cpp: a controller driven by a
// generated input stream in one thread, a reader hammering its telemetry channel in another, and the
// checks on what the reader saw.
//
// What is checked, per frame read: it is self-consistent (sample_index = counters.steps = the sum of
// the per-status sample counts, the frame's own status counted, engaged and u agree with the status,
// every value finite), sample indices and publications never go backwards. After the run, the
// controller is replayed on the same stream in this thread and a spread sample of the frames read is
// compared with its state at the same sample, bit for bit: a frame is exactly the state after one
// step, not a mixture of two.
#pragma once

#include <atomic>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include <skyreach/controller.hpp>
#include <skyreach/telemetry.hpp>

#include "check.hpp"

namespace skyreach_test {

// A uniform number in [-1, 1) from a sample index (splitmix64): the stream needs no storage, so 1e7
// samples cost no memory and the replay regenerates them exactly.
inline double hashed_uniform(std::uint64_t k) {
  std::uint64_t z = k + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

// Sample k of the stream and what the control task does before stepping it: 10 Hz base motion
// through the gap sensor and geophone with noise; engaged from 0.1 s, disengaged for 0.2 s of every
// 5 s (re-engaged, seated, after it); a NaN every 100 003 samples (input fault) and a geophone spike
// every 200 011 (saturation).
struct GeneratedStream {
  double fs = 10000.0;

  template <typename Ctl>
  skyreach::StepStatus drive(Ctl& c, std::uint64_t k) const {
    using Vec = skyreach::Vector<double, 1>;
    const std::uint64_t period = static_cast<std::uint64_t>(5.0 * fs);
    if (k == static_cast<std::uint64_t>(0.1 * fs) || (k > period && k % period == static_cast<std::uint64_t>(0.2 * fs)))
      c.engage();
    if (k > period && k % period == 0) c.disengage();
    const double t = static_cast<double>(k) / fs, w = 2.0 * 3.14159265358979323846 * 10.0;
    double d = -5e-6 * std::sin(w * t) + 2e-8 * hashed_uniform(2 * k);
    double g = 4e-6 * std::cos(w * t) + 3e-8 * hashed_uniform(2 * k + 1);
    if (k % 100003 == 50000) d = std::numeric_limits<double>::quiet_NaN();
    if (k % 200011 == 90000) g = 0.05;
    return c.step(Vec::Constant(d), Vec::Constant(g));
  }
};

// A frame that makes sense on its own. Names the first thing that does not (nullptr: it is fine).
template <typename Frame>
const char* frame_inconsistency(const Frame& f) {
  using skyreach::StepStatus;
  if (f.sample_index != f.counters.steps) return "sample_index != counters.steps";
  std::uint64_t total = 0;
  for (int s = 0; s < skyreach::step_status_count; ++s) {
    total += f.counters.samples[s];
    if (f.counters.episodes[s] > f.counters.samples[s]) return "more episodes than samples of a status";
  }
  if (total != f.counters.steps) return "the per-status sample counts do not add up to counters.steps";
  const int st = static_cast<int>(f.status);
  if (st < 0 || st >= skyreach::step_status_count) return "status out of range";
  if (f.counters.steps > 0 && f.counters.samples[st] == 0) return "the frame's status is not counted";
  if ((f.status == StepStatus::Ok || f.status == StepStatus::Saturated) && !f.engaged) return "Ok but not engaged";
  if (f.status == StepStatus::Disengaged && (f.engaged || !f.output().isZero(0.0)))
    return "Disengaged but engaged or u != 0";
  for (std::size_t j = 0; j < f.value_count(); ++j)
    if (!std::isfinite(static_cast<double>(f.values[j]))) return "a value is not finite";
  return nullptr;
}

// True if frame f is exactly controller c's state (what publish(c) writes).
template <typename Frame, typename Ctl>
bool frame_equals(const Frame& f, const Ctl& c) {
  if (f.sample_index != c.counters().steps || f.status != c.status() || f.engaged != c.engaged()) return false;
  if (std::memcmp(&f.counters, &c.counters(), sizeof f.counters) != 0) return false;
  if (f.estimates().size() != c.estimates().size() || f.sigma().size() != c.sigma().size() ||
      f.output().size() != c.output().size())
    return false;
  // Bit for bit (the frame and the controller share the scalar type).
  const std::size_t b = sizeof(f.values[0]);
  return std::memcmp(f.estimates().data(), c.estimates().data(), b * f.estimates().size()) == 0 &&
         std::memcmp(f.sigma().data(), c.sigma().data(), b * f.sigma().size()) == 0 &&
         std::memcmp(f.output().data(), c.output().data(), b * f.output().size()) == 0;
}

struct HammerResult {
  std::uint64_t steps = 0;
  std::uint64_t reads_ok = 0, reads_empty = 0, reads_busy = 0;
  std::uint64_t retries = 0, max_retries = 0;
  std::uint64_t distinct_frames = 0;  // reads that found a newer publication than the last one
  std::uint64_t mid_run_frames = 0;   // distinct frames read while the writer was still stepping
  std::uint64_t inconsistent = 0, backwards = 0;
  const char* first_inconsistency = nullptr;
  std::uint64_t compared = 0, mismatched = 0;             // frames replayed bit for bit
  std::uint64_t kinds[skyreach::step_status_count] = {};  // statuses seen in frames read
  double writer_wall_s = 0, writer_cpu_s = 0, replay_wall_s = 0;
};

inline double thread_cpu_seconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Runs `steps` samples of `stream` (a GeneratedStream, or a type whose drive(c, k) steps the same
// samples) through c (configured; reset first) in a writer thread that
// publishes into ch after every step, while this thread reads ch back to back; then replays
// the stream on a fresh controller configured with cfg and compares up to `keep` of the frames read
// in the first `replay_steps` samples (spread over them).
template <typename Ctl, typename Channel, typename Config, typename Stream = GeneratedStream>
HammerResult hammer(Ctl& c, const Config& cfg, Channel& ch, const Stream& stream, std::uint64_t steps, std::size_t keep,
                    std::uint64_t replay_steps) {
  using Frame = typename Channel::Frame;
  HammerResult r;
  r.steps = steps;
  c.reset();
  std::vector<Frame> kept(keep);
  std::size_t n_kept = 0;
  if (replay_steps > steps) replay_steps = steps;
  const std::uint64_t stride = keep > 0 ? replay_steps / keep + 1 : 0;
  std::uint64_t next_keep = 0;

  std::atomic<bool> writer_done{false};
  std::thread writer([&]() {
    const auto w0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_seconds();
    for (std::uint64_t k = 0; k < steps; ++k) {
      stream.drive(c, k);
      ch.publish(c);
    }
    r.writer_cpu_s = thread_cpu_seconds() - c0;
    r.writer_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    writer_done.store(true, std::memory_order_release);
  });

  Frame f;
  std::uint64_t last_index = 0, last_publication = 0;
  for (;;) {
    const bool done = writer_done.load(std::memory_order_acquire);
    const skyreach::TelemetryReadResult res = ch.read(f, 1000);
    r.retries += res.retries;
    if (res.retries > r.max_retries) r.max_retries = res.retries;
    if (res.status == skyreach::TelemetryRead::Empty) ++r.reads_empty;
    if (res.status == skyreach::TelemetryRead::Busy) ++r.reads_busy;
    if (res.ok()) {
      ++r.reads_ok;
      if (const char* why = frame_inconsistency(f)) {
        if (r.inconsistent++ == 0) r.first_inconsistency = why;
      }
      if (f.sample_index < last_index || res.publication < last_publication) ++r.backwards;
      if (res.publication != last_publication) {
        ++r.distinct_frames;
        if (!done) ++r.mid_run_frames;
        ++r.kinds[static_cast<int>(f.status) % skyreach::step_status_count];
        if (n_kept < keep && f.sample_index >= next_keep && f.sample_index <= replay_steps) {
          kept[n_kept++] = f;
          next_keep = f.sample_index + stride;
        }
      }
      last_index = f.sample_index;
      last_publication = res.publication;
    }
    if (done) break;
    // Busy: every attempt met a publish in progress, i.e. the writer was preempted in the middle of
    // one (more threads than cores): let it have the CPU.
    if (res.status == skyreach::TelemetryRead::Busy) std::this_thread::yield();
  }
  writer.join();

  // Replay: the same stream, the same configuration, one thread.
  const auto t_replay = std::chrono::steady_clock::now();
  auto replay = std::make_unique<Ctl>();
  if (!replay->configure(cfg).ok()) {
    r.mismatched = 1;
    return r;
  }
  std::uint64_t k = 0;
  for (std::size_t i = 0; i < n_kept; ++i) {
    while (k < kept[i].sample_index) stream.drive(*replay, k++);
    ++r.compared;
    if (!frame_equals(kept[i], *replay)) ++r.mismatched;
  }
  r.replay_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_replay).count();
  return r;
}

// The checks on a hammer() result; `name` labels the printout.
inline void check_hammer(const HammerResult& r, const char* name) {
  std::printf("%s: %llu steps; reads ok %llu (distinct %llu, mid-run %llu), empty %llu, busy %llu; retries %llu "
              "(max %llu in one read); inconsistent %llu%s%s, backwards %llu; replayed %llu frames, %llu differ\n",
              name, static_cast<unsigned long long>(r.steps), static_cast<unsigned long long>(r.reads_ok),
              static_cast<unsigned long long>(r.distinct_frames), static_cast<unsigned long long>(r.mid_run_frames),
              static_cast<unsigned long long>(r.reads_empty), static_cast<unsigned long long>(r.reads_busy),
              static_cast<unsigned long long>(r.retries), static_cast<unsigned long long>(r.max_retries),
              static_cast<unsigned long long>(r.inconsistent), r.first_inconsistency ? ": " : "",
              r.first_inconsistency ? r.first_inconsistency : "", static_cast<unsigned long long>(r.backwards),
              static_cast<unsigned long long>(r.compared), static_cast<unsigned long long>(r.mismatched));
  std::printf("  statuses in the frames read:");
  for (int s = 0; s < skyreach::step_status_count; ++s)
    if (r.kinds[s])
      std::printf(" %s %llu", skyreach::to_string(static_cast<skyreach::StepStatus>(s)),
                  static_cast<unsigned long long>(r.kinds[s]));
  std::printf("\n  writer thread: %.1f s wall, %.1f s CPU (%.0f ns per step + publish); replay %.1f s\n",
              r.writer_wall_s, r.writer_cpu_s, 1e9 * r.writer_cpu_s / static_cast<double>(r.steps), r.replay_wall_s);
  CHECK(r.reads_ok > 0);
  CHECK(r.mid_run_frames > 0);  // the reader really ran while the controller did
  CHECK_EQ(r.inconsistent, 0u);
  CHECK_EQ(r.backwards, 0u);
  CHECK(r.compared > 0);
  CHECK_EQ(r.mismatched, 0u);
}

// The run both telemetry tests make: the paper's SdofController and its channel, hammer()ed with
// `stream` for `steps` samples, then check_hammer()ed under `name`.
template <typename Stream = GeneratedStream>
HammerResult hammer_paper_sdof(const Stream& stream, std::uint64_t steps, std::size_t keep, std::uint64_t replay_steps,
                               const char* name) {
  using namespace skyreach;
  const SdofConfig cfg = SdofConfig::paper();
  auto c = std::make_unique<SdofController>();
  CHECK(c->configure(cfg).ok());
  auto ch = std::make_unique<TelemetryChannel<double, 1, 1, 4>>();
  CHECK(ch->configure_for(*c).ok());
  const HammerResult r = hammer(*c, cfg, *ch, stream, steps, keep, replay_steps);
  check_hammer(r, name);
  return r;
}

}  // namespace skyreach_test
