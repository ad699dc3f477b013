// Wait-free telemetry from the real-time thread (issue 10): after each step() the control task
// publishes a-hat, sigma-hat, u, the status, the fault counters and the sample index; any number of
// monitoring threads read consistent snapshots without ever making the control task wait.
//
// Why a seqlock and not a triple buffer. Both let the writer publish in a fixed number of
// instructions without waiting. A triple buffer is single-reader: each reader would need its own
// buffer (the writer's cost growing with the readers) or a fan-out thread, and its reader writes a
// shared index that the writer must read back. With a seqlock the readers only read: the writer's
// instructions are the same for zero or ten readers (a GUI, a logger, a watchdog), and no reader can
// make it wait; what a reader does cost it is cache traffic (its loads share the lines the next
// publish writes; bench/ measures it). The price is paid by the readers: a read that overlaps a
// publish is retried. A frame is copied in well under a microsecond and a control period is
// 100 us, so a reader practically never retries more than once, unless the writer is preempted in
// the middle of a publish (a task at real-time priority is not); read() reports how often it did,
// and gives up after max_retries.
//
// The memory model. Every shared byte is a std::atomic word, so there is no data race and
// ThreadSanitizer is clean without suppressions. The writer makes the sequence number odd, issues
// a release fence, stores the payload words (relaxed), then stores the next even number (release).
// A reader loads the number (acquire), the words (relaxed), issues an acquire fence and loads the
// number again; it keeps the copy only if both numbers are equal and even. If any word it loaded
// came from a newer publish, the writer's release fence synchronises with the reader's acquire fence
// ([atomics.fences]), so that publish's odd number is visible to the second load, which then differs:
// the read is retried. On x86 the fences cost nothing and every load and store is a plain mov (no
// locked instruction); on ARM it is two barriers per publish rather than one per word.
// ThreadSanitizer does not model stand-alone fences (GCC says so with -Wtsan, silenced below): it
// need not, since no plain memory is handed over through them. What they order is the atomics of
// the retry check, and tests/cpp/test_telemetry.cpp checks that by value (torn frames of a source
// whose every word depends on the sample, and a bit-for-bit replay of a real controller).
//
// Writer: publish() is noexcept, allocation-free and lock-free with a fixed cost (the configured
// frame's size), so it may be called from the control task right after step(). One writer thread
// per channel. Readers: read() from any number of threads. configure() / configure_for() size the
// channel and must not run concurrently with publish() or read().
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include <Eigen/Core>

#include "status.hpp"
#include "types.hpp"

namespace skyreach {

// What a reader spins with between attempts (a hint to the core that this is a spin loop).
inline void telemetry_cpu_relax() noexcept {
#if (defined(__GNUC__) || defined(__clang__)) && (defined(__x86_64__) || defined(__i386__))
  __builtin_ia32_pause();
#elif (defined(__GNUC__) || defined(__clang__)) && (defined(__aarch64__) || defined(__arm__))
  asm volatile("yield" ::: "memory");
#endif
}

namespace detail {
// The seqlock's two fences (see the header comment).
#if defined(__SANITIZE_THREAD__) && defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 12
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wtsan"
#endif
#if defined(__GNUC__) || defined(__clang__)
// The builtin (what std::atomic_thread_fence calls), so that the pragma applies at this line.
inline void telemetry_release_fence() noexcept { __atomic_thread_fence(__ATOMIC_RELEASE); }
inline void telemetry_acquire_fence() noexcept { __atomic_thread_fence(__ATOMIC_ACQUIRE); }
#else
inline void telemetry_release_fence() noexcept { std::atomic_thread_fence(std::memory_order_release); }
inline void telemetry_acquire_fence() noexcept { std::atomic_thread_fence(std::memory_order_acquire); }
#endif
#if defined(__SANITIZE_THREAD__) && defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 12
#pragma GCC diagnostic pop
#endif
}  // namespace detail

// What read() found.
enum class TelemetryRead : std::uint8_t {
  Ok = 0,  // a consistent frame was copied
  Empty,   // nothing has been published since the channel was configured
  Busy,    // every attempt overlapped a publish (max_retries reached): the copy is not valid
};

inline const char* to_string(TelemetryRead r) {
  switch (r) {
    case TelemetryRead::Ok: return "ok";
    case TelemetryRead::Empty: return "empty";
    case TelemetryRead::Busy: return "busy";
  }
  return "unknown";
}

struct TelemetryReadResult {
  TelemetryRead status = TelemetryRead::Empty;
  std::uint32_t retries = 0;      // attempts that overlapped a publish and were repeated
  std::uint64_t publication = 0;  // which publish the frame is (1 = the first); 0 unless Ok

  bool ok() const { return status == TelemetryRead::Ok; }
  explicit operator bool() const { return ok(); }
};

// A single-writer channel of one trivially copyable T (see the header comment). The payload is
// stored as machine words, so a prefix of T (the part a configuration uses) can be copied alone.
template <typename T>
class SeqLock {
  static_assert(std::is_trivially_copyable<T>::value, "SeqLock copies T word by word");

 public:
  using Word = std::uintptr_t;  // 64-bit on x86-64 and AArch64, 32-bit on Cortex-M
  static constexpr std::size_t words = (sizeof(T) + sizeof(Word) - 1) / sizeof(Word);
  static_assert(sizeof(T) % sizeof(Word) == 0, "T's size must be a whole number of words (align it)");
  static_assert(std::atomic<Word>::is_always_lock_free, "a lock-free atomic word is needed");

  // Writer (one thread): a publish is begin_write(), store() of each word, end_write(). Wait-free.
  Word begin_write() noexcept {
    const Word s = seq_.load(std::memory_order_relaxed);  // only this thread writes it
    seq_.store(s + 1, std::memory_order_relaxed);         // odd: a publish is in progress
    detail::telemetry_release_fence();                    // ... visible before any word below
    return s;
  }
  void store(std::size_t i, Word w) noexcept { words_[i].store(w, std::memory_order_relaxed); }
  void end_write(Word s) noexcept {
    Word next = s + 2;
    if (next == 0) next = 2;  // a 32-bit counter wraps after 2^31 publishes; 0 means "never"
    seq_.store(next, std::memory_order_release);
  }
  // The first `n` words of v (at most `words`).
  void write(const T& v, std::size_t n = words) noexcept {
    const Word s = begin_write();
    const unsigned char* src = reinterpret_cast<const unsigned char*>(&v);
    for (std::size_t i = 0; i < n; ++i) {
      Word w;
      std::memcpy(&w, src + i * sizeof(Word), sizeof(Word));
      store(i, w);
    }
    end_write(s);
  }

  // Reader (any thread): copies the first `n` words into out. On Busy the copy is not valid.
  TelemetryReadResult read(T& out, std::size_t n, std::uint32_t max_retries) const noexcept {
    unsigned char* dst = reinterpret_cast<unsigned char*>(&out);
    for (std::uint32_t attempt = 0;; ++attempt) {
      const Word s0 = seq_.load(std::memory_order_acquire);
      if (s0 == 0) return {TelemetryRead::Empty, attempt, 0};
      if ((s0 & 1u) == 0) {
        for (std::size_t i = 0; i < n; ++i) {
          const Word w = words_[i].load(std::memory_order_relaxed);
          std::memcpy(dst + i * sizeof(Word), &w, sizeof(Word));
        }
        detail::telemetry_acquire_fence();  // the number below is at least as new as any word above
        if (seq_.load(std::memory_order_relaxed) == s0) return {TelemetryRead::Ok, attempt, s0 / 2};
      }
      if (attempt >= max_retries) return {TelemetryRead::Busy, attempt, 0};
      telemetry_cpu_relax();
    }
  }

  // Publishes so far (from any thread; wraps on 32-bit targets).
  std::uint64_t publications() const noexcept { return seq_.load(std::memory_order_acquire) / 2; }

  // Back to "nothing published". Not concurrent with write() or read().
  void clear() noexcept { seq_.store(0, std::memory_order_relaxed); }

 private:
  // The sequence number and the payload on cache lines of their own.
  alignas(64) std::atomic<Word> seq_{0};
  alignas(64) std::atomic<Word> words_[words]{};
};

// Values a frame holds for these sizes: a-hat, sigma-hat and u exactly for fixed sizes; for
// Dynamic ones 128, i.e. up to 6 DOF with full K, C, M and friction (114 parameters) and 8
// actuators. Another capacity: the Capacity template argument.
constexpr int telemetry_capacity(int dofs, int actuators, int parameters) {
  return dofs == Dynamic || actuators == Dynamic || parameters == Dynamic ? 128 : parameters + dofs + actuators;
}

// One published snapshot. Trivially copyable, fixed size: a-hat, sigma-hat and u are packed into
// `values` (a-hat first, then sigma-hat, then u), so a configuration's frame is a prefix of the
// struct and only that prefix is copied.
template <typename Scalar, int NDof, int NAct, int NPar, int Capacity = telemetry_capacity(NDof, NAct, NPar)>
struct alignas(8) TelemetryFrame {
  static_assert(Capacity >= 1, "a frame holds at least one value");
  static constexpr int capacity = Capacity;

  // counters.steps when published: the step() calls so far (1 after the first sample), so the
  // frame describes sample sample_index - 1 counting from 0. Increases with every step until the
  // controller is reset or configured again.
  std::uint64_t sample_index = 0;
  StepCounters counters{};  // samples and episodes per StepStatus, trips (status.hpp)
  std::uint32_t dofs = NDof == Dynamic ? 0 : NDof;
  std::uint32_t actuators = NAct == Dynamic ? 0 : NAct;
  std::uint32_t parameters = NPar == Dynamic ? 0 : NPar;
  StepStatus status = StepStatus::NotConfigured;  // what the last step() returned
  bool engaged = false;
  Scalar values[Capacity] = {};

  Eigen::Map<const Vector<Scalar, NPar>> estimates() const { return {values, parameters}; }     // a-hat
  Eigen::Map<const Vector<Scalar, NDof>> sigma() const { return {values + parameters, dofs}; }  // sigma-hat
  Eigen::Map<const Vector<Scalar, NAct>> output() const {  // u, the actuator commands
    return {values + parameters + dofs, actuators};
  }
  std::size_t value_count() const { return std::size_t{parameters} + dofs + actuators; }
};

// The channel a controller of these sizes publishes into.
template <typename Scalar, int NDof, int NAct, int NPar, int Capacity = telemetry_capacity(NDof, NAct, NPar)>
class TelemetryChannel {
 public:
  using Frame = TelemetryFrame<Scalar, NDof, NAct, NPar, Capacity>;
  static constexpr std::uint32_t default_max_retries = 1u << 16;

  // Fixed sizes: ready as constructed. Dynamic ones: configure() first (until then a publish copies
  // the counters and no values).
  TelemetryChannel() { set_sizes(NDof == Dynamic ? 0 : NDof, NAct == Dynamic ? 0 : NAct, NPar == Dynamic ? 0 : NPar); }
  TelemetryChannel(const TelemetryChannel&) = delete;
  TelemetryChannel& operator=(const TelemetryChannel&) = delete;

  // Sizes the frame for a controller of `dofs` DOF, `actuators` actuators and `parameters`
  // estimates, and clears the channel. The only place sizes are checked; not concurrent with
  // publish() or read().
  ConfigStatus configure(Eigen::Index dofs, Eigen::Index actuators, Eigen::Index parameters) {
    const auto fits = [](Eigen::Index got, int fixed) { return got >= 1 && (fixed == Dynamic || got == fixed); };
    if (!fits(dofs, NDof) || !fits(actuators, NAct) || !fits(parameters, NPar))
      return ConfigStatus::error(ConfigCode::SizeMismatch, "telemetry",
                                 "a controller of %ld DOF, %ld actuators and %ld parameters does not fit a frame of "
                                 "%d, %d and %d (-1: any)",
                                 static_cast<long>(dofs), static_cast<long>(actuators), static_cast<long>(parameters),
                                 NDof, NAct, NPar);
    const Eigen::Index values = dofs + actuators + parameters;
    if (values > Capacity)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "telemetry",
                                 "%ld parameters + %ld DOF + %ld actuators = %ld values, but the frame holds %d; "
                                 "use a TelemetryChannel with a Capacity of at least %ld",
                                 static_cast<long>(parameters), static_cast<long>(dofs), static_cast<long>(actuators),
                                 static_cast<long>(values), Capacity, static_cast<long>(values));
    set_sizes(static_cast<std::uint32_t>(dofs), static_cast<std::uint32_t>(actuators),
              static_cast<std::uint32_t>(parameters));
    return ConfigStatus::success();
  }

  // configure() with the sizes of a configured controller (Controller or ModelReferenceController).
  template <typename Ctl>
  ConfigStatus configure_for(const Ctl& c) {
    if (!c.configured())
      return ConfigStatus::error(ConfigCode::SizeMismatch, "telemetry",
                                 "the controller is not configured: configure it before its telemetry");
    return configure(c.dofs(), c.actuators(), c.parameters());
  }

  // Writer (the control task, after step()): a-hat, sigma(), output(), status(), engaged() and
  // counters() of c, which must have the configured sizes (checked in configure_for, asserted
  // here). Wait-free, fixed cost. The words are assembled straight from the controller's members
  // in the frame's layout, with no intermediate copy of the frame.
  template <typename Ctl>
  void publish(const Ctl& c) noexcept {
    // Fixed sizes as constants, so that the loops below unroll.
    const std::uint32_t n = NDof == Dynamic ? dofs_ : NDof, r = NAct == Dynamic ? actuators_ : NAct,
                        p = NPar == Dynamic ? parameters_ : NPar;
    eigen_assert(c.dofs() == n && c.actuators() == r && c.parameters() == p);
    const StepCounters& k = c.counters();
    const Tail tail{n, r, p, c.status(), c.engaged()};
    const Word s = lock_.begin_write();
    Packer out{lock_};
    out.put_u64(k.steps);  // sample_index
    out.put_u64(k.steps);  // counters, member by member
    for (int j = 0; j < step_status_count; ++j) out.put_u64(k.samples[j]);
    for (int j = 0; j < step_status_count; ++j) out.put_u64(k.episodes[j]);
    out.put_u64(k.trips);
    out.put_local(tail);
    const auto& a = c.estimates();
    for (std::uint32_t j = 0; j < p; ++j) out.put(static_cast<Scalar>(a(j)));
    const auto& sigma = c.sigma();
    for (std::uint32_t j = 0; j < n; ++j) out.put(static_cast<Scalar>(sigma(j)));
    const auto& u = c.output();
    for (std::uint32_t j = 0; j < r; ++j) out.put(static_cast<Scalar>(u(j)));
    out.flush();
    eigen_assert(out.i == words_);
    lock_.end_write(s);
  }

  // Reader (any thread): the last published frame into out. Ok: out is that frame, consistent;
  // Empty: nothing published yet; Busy: max_retries attempts all overlapped a publish (out not
  // valid; try again later).
  TelemetryReadResult read(Frame& out, std::uint32_t max_retries = default_max_retries) const noexcept {
    return lock_.read(out, words_, max_retries);
  }

  std::uint64_t publications() const noexcept { return lock_.publications(); }
  Eigen::Index dofs() const { return dofs_; }
  Eigen::Index actuators() const { return actuators_; }
  Eigen::Index parameters() const { return parameters_; }
  // Words a publish copies (the configured prefix of Frame).
  std::size_t words_per_frame() const { return words_; }

 private:
  void set_sizes(std::uint32_t n, std::uint32_t r, std::uint32_t p) {
    dofs_ = n;
    actuators_ = r;
    parameters_ = p;
    const std::size_t bytes = offsetof(Frame, values) + (std::size_t{n} + r + p) * sizeof(Scalar);
    words_ = (bytes + sizeof(Word) - 1) / sizeof(Word);
    lock_.clear();
  }

  using Word = typename SeqLock<Frame>::Word;

  // Frame's members from dofs up to values, as publish() assembles them.
  struct Tail {
    std::uint32_t dofs, actuators, parameters;
    StepStatus status;
    bool engaged;
  };

  // The words of a frame in its layout: whole 64-bit members and the tail as they are, the values
  // packed (two floats to a 64-bit word, a double in two 32-bit ones), a last partial word zero-filled.
  struct Packer {
    SeqLock<Frame>& lock;
    std::size_t i = 0;
    Word partial = 0;
    std::size_t filled = 0;  // bytes of `partial` in use

    // A local (not shared) object of any size, zero-padded to whole words.
    template <typename T>
    void put_local(const T& x) noexcept {
      Word w[(sizeof(T) + sizeof(Word) - 1) / sizeof(Word)] = {};
      std::memcpy(w, &x, sizeof x);
      for (Word v : w) lock.store(i++, v);
    }
    void put_u64(std::uint64_t v) noexcept {
      if constexpr (sizeof(Word) == sizeof v)
        lock.store(i++, static_cast<Word>(v));
      else
        put_local(v);
    }
    void put(Scalar x) noexcept {
      if constexpr (sizeof(Scalar) >= sizeof(Word)) {
        put_local(x);
      } else {
        std::memcpy(reinterpret_cast<unsigned char*>(&partial) + filled, &x, sizeof x);
        filled += sizeof x;
        if (filled == sizeof(Word)) {
          lock.store(i++, partial);
          partial = 0;
          filled = 0;
        }
      }
    }
    void flush() noexcept {
      if (filled > 0) lock.store(i++, partial);
    }
  };
  // publish() writes the frame member by member: these are the layouts it assumes.
  static_assert(offsetof(Frame, sample_index) == 0 && offsetof(Frame, counters) == 8 &&
                    offsetof(Frame, dofs) == offsetof(Frame, counters) + sizeof(StepCounters),
                "sample_index, counters and the tail back to back");
  static_assert(offsetof(StepCounters, steps) == 0 && offsetof(StepCounters, samples) == 8 &&
                    offsetof(StepCounters, episodes) == 8 + 8 * step_status_count &&
                    offsetof(StepCounters, trips) == 8 + 16 * step_status_count &&
                    sizeof(StepCounters) == 16 + 16 * step_status_count,
                "StepCounters is steps, samples[], episodes[], trips (status.hpp): update publish()");
  static_assert(offsetof(Tail, actuators) == offsetof(Frame, actuators) - offsetof(Frame, dofs) &&
                    offsetof(Tail, parameters) == offsetof(Frame, parameters) - offsetof(Frame, dofs) &&
                    offsetof(Tail, status) == offsetof(Frame, status) - offsetof(Frame, dofs) &&
                    offsetof(Tail, engaged) == offsetof(Frame, engaged) - offsetof(Frame, dofs) &&
                    (sizeof(Tail) + sizeof(Word) - 1) / sizeof(Word) * sizeof(Word) ==
                        offsetof(Frame, values) - offsetof(Frame, dofs),
                "Tail mirrors Frame from dofs up to values");
  static_assert(offsetof(Frame, dofs) % sizeof(Word) == 0 && offsetof(Frame, values) % sizeof(Word) == 0,
                "the header's parts are whole words");
  static_assert(sizeof(Scalar) < sizeof(Word) ? sizeof(Word) % sizeof(Scalar) == 0 : sizeof(Scalar) % sizeof(Word) == 0,
                "values pack into whole words");

  std::uint32_t dofs_ = 0, actuators_ = 0, parameters_ = 0;  // the configured sizes
  std::size_t words_ = 0;                                    // words of a frame of those sizes
  SeqLock<Frame> lock_;
};

}  // namespace skyreach
