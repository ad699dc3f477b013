// Wait-free telemetry (telemetry.hpp, issue 10): what a frame holds, the size checks at set-up, no
// allocation on either side, and concurrent readers that never see a torn or stale-going-backwards
// frame, on a synthetic source whose every value is a function of the sample index (any mixture of
// two frames is detected) and on a real SdofController (frames replayed bit for bit).
// The same hammer under ThreadSanitizer with 10^7 steps: tests/cpp/tsan/telemetry.cpp.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>
#include <skyreach/telemetry.hpp>

#include "check.hpp"
#include "malloc_counter.hpp"
#include "status_checks.hpp"
#include "telemetry_checks.hpp"

using namespace skyreach;
using namespace skyreach_test;

namespace {

// A stand-in for a controller whose every published value is a function of its step count k, so a
// reader can tell exactly which sample a frame describes and whether any word of it came from
// another one. 3 DOF, 3 actuators, 24 parameters: a 55-word frame, several cache lines.
struct IndexedSource {
  static constexpr int N = 3, R = 3, P = 24;
  using DofVec = Vector<double, N>;
  using ActVec = Vector<double, R>;
  using ParamVec = Vector<double, P>;
  StepCounters k{};
  DofVec s = DofVec::Zero();
  ActVec u = ActVec::Zero();
  ParamVec a = ParamVec::Zero();

  void step() {
    ++k.steps;
    k.samples[0] = k.steps;
    k.episodes[0] = 1;
    k.trips = k.steps / 7;
    const double x = static_cast<double>(k.steps);
    for (int j = 0; j < P; ++j) a(j) = x + j / 64.0;
    for (int i = 0; i < N; ++i) s(i) = -x - i;
    for (int i = 0; i < R; ++i) u(i) = 0.5 * x + i;
  }
  bool configured() const { return true; }
  Eigen::Index dofs() const { return N; }
  Eigen::Index actuators() const { return R; }
  Eigen::Index parameters() const { return P; }
  const StepCounters& counters() const { return k; }
  StepStatus status() const { return StepStatus::Ok; }
  bool engaged() const { return true; }
  const ParamVec& estimates() const { return a; }
  const DofVec& sigma() const { return s; }
  const ActVec& output() const { return u; }
};

using IndexedChannel = TelemetryChannel<double, 3, 3, 24>;

// True if f is exactly IndexedSource's state after f.sample_index steps.
bool indexed_frame_ok(const IndexedChannel::Frame& f) {
  const std::uint64_t n = f.sample_index;
  if (f.counters.steps != n || f.counters.samples[0] != n || f.counters.episodes[0] != 1 || f.counters.trips != n / 7)
    return false;
  if (f.status != StepStatus::Ok || !f.engaged || f.dofs != 3 || f.actuators != 3 || f.parameters != 24) return false;
  const double x = static_cast<double>(n);
  for (int j = 0; j < 24; ++j)
    if (f.estimates()(j) != x + j / 64.0) return false;
  for (int i = 0; i < 3; ++i)
    if (f.sigma()(i) != -x - i || f.output()(i) != 0.5 * x + i) return false;
  return true;
}

struct ReaderTally {
  std::uint64_t ok = 0, distinct = 0, torn = 0, backwards = 0, busy = 0, retries = 0;
};

// One writer publishing back to back (the worst case for readers: a publish every few ns) and two
// readers, for `seconds` of wall time.
void indexed_source_under_two_readers(double seconds) {
  auto ch = std::make_unique<IndexedChannel>();
  IndexedSource src;
  std::atomic<bool> stop{false};
  ReaderTally tally[2];
  auto reader = [&](ReaderTally& t) {
    IndexedChannel::Frame f;
    std::uint64_t last_index = 0, last_pub = 0;
    while (!stop.load(std::memory_order_acquire)) {
      const TelemetryReadResult r = ch->read(f, 100);
      t.retries += r.retries;
      if (r.status == TelemetryRead::Busy) ++t.busy;
      if (!r.ok()) {
        std::this_thread::yield();  // the writer was preempted in the middle of a publish: let it run
        continue;
      }
      ++t.ok;
      if (!indexed_frame_ok(f)) ++t.torn;
      if (f.sample_index < last_index || r.publication < last_pub) ++t.backwards;
      if (r.publication != last_pub) ++t.distinct;
      // The publication number and the sample index agree: publish k follows step k.
      if (r.publication != f.sample_index) ++t.torn;
      last_index = f.sample_index;
      last_pub = r.publication;
    }
  };
  std::thread r0(reader, std::ref(tally[0])), r1(reader, std::ref(tally[1]));
  const auto t0 = std::chrono::steady_clock::now();
  std::uint64_t published = 0;
  for (;;) {
    src.step();
    ch->publish(src);
    ++published;
    if ((published & 1023) == 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > seconds)
      break;
  }
  stop.store(true, std::memory_order_release);
  r0.join();
  r1.join();
  CHECK_EQ(ch->publications(), published);
  for (const ReaderTally& t : tally) {
    std::printf("indexed source: %llu publishes; a reader: %llu reads ok (%llu distinct), %llu busy, %llu retries, "
                "%llu torn, %llu backwards\n",
                static_cast<unsigned long long>(published), static_cast<unsigned long long>(t.ok),
                static_cast<unsigned long long>(t.distinct), static_cast<unsigned long long>(t.busy),
                static_cast<unsigned long long>(t.retries), static_cast<unsigned long long>(t.torn),
                static_cast<unsigned long long>(t.backwards));
    CHECK(t.distinct > 0);
    CHECK_EQ(t.torn, 0u);
    CHECK_EQ(t.backwards, 0u);
  }
}

// Single thread: what a frame holds, Empty before the first publish, no allocation.
void frame_contents_sdof() {
  const SdofConfig cfg = SdofConfig::paper();
  auto c = std::make_unique<SdofController>();
  CHECK(c->configure(cfg).ok());
  TelemetryChannel<double, 1, 1, 4> ch;
  TelemetryChannel<double, 1, 1, 4>::Frame f;
  TelemetryReadResult r = ch.read(f);
  CHECK(r.status == TelemetryRead::Empty);
  CHECK(!r.ok());
  CHECK_EQ(ch.publications(), 0u);
  CHECK(ch.configure_for(*c).ok());
  const GeneratedStream stream;
  std::uint64_t k = 0;
  for (; k < 3000; ++k) stream.drive(*c, k);  // engaged at 1000
  {
    AllocationGuard guard;
    ch.publish(*c);
    r = ch.read(f);
    CHECK_EQ(guard.count(), 0u);
  }
  CHECK(r.ok());
  CHECK_EQ(r.retries, 0u);
  CHECK_EQ(r.publication, 1u);
  CHECK(frame_equals(f, *c));
  CHECK_EQ(f.sample_index, 3000u);
  CHECK(f.engaged);
  CHECK(f.status == StepStatus::Ok || f.status == StepStatus::Saturated);
  CHECK(frame_inconsistency(f) == nullptr);
  CHECK(!f.estimates().isZero(0.0));  // adapting since sample 1000
  // The frame follows the controller, not the other way round: a later publish replaces it.
  for (; k < 50001; ++k) stream.drive(*c, k);  // through the NaN at 50 000
  ch.publish(*c);
  CHECK(ch.read(f).ok());
  CHECK(frame_equals(f, *c));
  CHECK(f.status == StepStatus::InputFault);
  CHECK_EQ(f.counters.count(StepStatus::InputFault), 1u);
  CHECK(frame_inconsistency(f) == nullptr);
  CHECK_EQ(ch.publications(), 2u);
  // configure() clears the channel.
  CHECK(ch.configure_for(*c).ok());
  CHECK(ch.read(f).status == TelemetryRead::Empty);
}

// Dynamic sizes: the capacity is checked at set-up (named field), never in publish().
void dynamic_sizes_and_capacity() {
  const DynamicConfig cfg = DynamicConfig::paper(3);
  auto c = std::make_unique<DynamicController>();
  CHECK(c->configure(cfg).ok());
  auto ch = std::make_unique<TelemetryChannel<double, Dynamic, Dynamic, Dynamic>>();
  CHECK_EQ(ch->parameters(), 0);
  CHECK(ch->configure_for(*c).ok());
  CHECK_EQ(ch->dofs(), 3);
  CHECK_EQ(ch->parameters(), c->parameters());
  for (int k = 0; k < 2000; ++k) {
    if (k == 500) c->engage();
    c->step(Eigen::Vector3d(1e-6 * std::sin(0.01 * k), 2e-6, -1e-6), Eigen::Vector3d(1e-6, 0.0, 3e-6));
  }
  TelemetryChannel<double, Dynamic, Dynamic, Dynamic>::Frame f;
  {
    AllocationGuard guard;
    ch->publish(*c);
    CHECK(ch->read(f).ok());
    CHECK_EQ(guard.count(), 0u);
  }
  CHECK(frame_equals(f, *c));
  CHECK(frame_inconsistency(f) == nullptr);
  // Only the configured prefix is copied: 25 words of header and counters plus 12 + 3 + 3 values.
  CHECK_EQ(ch->words_per_frame(), (offsetof(decltype(f), values) + 18 * sizeof(double)) / sizeof(std::uintptr_t));

  // 12 + 3 + 3 values do not fit a frame of 8.
  TelemetryChannel<double, Dynamic, Dynamic, Dynamic, 8> small;
  CHECK(refused_on(small.configure_for(*c), "telemetry"));
  // A fixed-size channel refuses other sizes.
  TelemetryChannel<double, 1, 1, 4> sdof;
  CHECK(refused_on(sdof.configure_for(*c), "telemetry"));
  CHECK(refused_on(sdof.configure(1, 1, 0), "telemetry"));
  // An unconfigured controller has no sizes yet.
  DynamicController unconfigured;
  CHECK(refused_on(ch->configure_for(unconfigured), "telemetry"));
}

// The model-reference controller publishes its composite error s as sigma-hat.
void model_reference_frames() {
  using MrCtl = ModelReferenceController<double, 1, 1, 4>;
  auto c = std::make_unique<MrCtl>();
  CHECK(c->configure(ModelReferenceConfig<1, 1, 4>::paper()).ok());
  TelemetryChannel<double, 1, 1, 4> ch;
  CHECK(ch.configure_for(*c).ok());
  using V = Vector<double, 1>;
  for (int k = 0; k < 3000; ++k) {
    if (k == 1000) c->engage();
    const double t = k / 10000.0;
    c->step(V::Constant(-5e-6 * std::sin(62.8 * t)), V::Constant(4e-6 * std::cos(62.8 * t)),
            V::Constant(5e-6 * std::cos(62.8 * t)));
  }
  ch.publish(*c);
  TelemetryChannel<double, 1, 1, 4>::Frame f;
  CHECK(ch.read(f).ok());
  CHECK(frame_equals(f, *c));
  CHECK_EQ(f.sigma()(0), c->sigma()(0));
  CHECK(f.sigma()(0) != 0.0);
}

// A float controller into a float channel: 4-byte values packed two to a word.
void float_frames() {
  using FCtl = Controller<float, 1, 1, 4>;
  auto c = std::make_unique<FCtl>();
  CHECK(c->configure(SdofConfig::paper()).ok());
  TelemetryChannel<float, 1, 1, 4> ch;
  CHECK(ch.configure_for(*c).ok());
  const GeneratedStream stream;
  for (std::uint64_t k = 0; k < 3000; ++k) stream.drive(*c, k);
  ch.publish(*c);
  TelemetryChannel<float, 1, 1, 4>::Frame f;
  CHECK(ch.read(f).ok());
  CHECK(frame_equals(f, *c));
}

}  // namespace

int main() {
  frame_contents_sdof();
  dynamic_sizes_and_capacity();
  model_reference_frames();
  float_frames();
  indexed_source_under_two_readers(0.7);

  // A real controller: 2e6 steps (200 s at 10 kHz) with a reader hammering the channel.
  const HammerResult r = hammer_paper_sdof(GeneratedStream{}, 2000000, 4096, 2000000, "SdofController");
  CHECK(r.kinds[static_cast<int>(StepStatus::Ok)] + r.kinds[static_cast<int>(StepStatus::Saturated)] > 0);
  return check_summary("test_telemetry");
}
