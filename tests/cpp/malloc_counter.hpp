// Heap-allocation counter for skyreach test executables (in the spirit of
// Drake's LimitMalloc): proves that a code region -- typically a real-time
// controller step -- performs no dynamic memory allocation.
//
// !!! Include this header in EXACTLY ONE translation unit of a test executable.
// It DEFINES (not just declares) the replaceable global operator new/delete
// (all variants: plain, array, nothrow, aligned, sized) and, on glibc, the C
// allocation functions malloc/calloc/realloc/free/aligned_alloc/memalign/
// posix_memalign/valloc/pvalloc (forwarding to glibc's __libc_* entry points),
// so a second inclusion gives duplicate-symbol link errors. The tests in
// tests/cpp are one .cpp per executable, so including it from the test's .cpp
// is always right. Other TUs of the same executable that only need the API
// may `#define SKYREACH_MALLOC_COUNTER_API_ONLY` before including it.
// Do not use it together with sanitizers (ASan/TSan/MSan replace malloc too).
//
// Usage:
//
//   #include "malloc_counter.hpp"
//
//   {
//     skyreach_test::AllocationGuard guard;      // arms counting on this thread
//     controller.step(input);                    // code under test
//     CHECK_EQ(guard.count(), 0u);               // allocations so far
//   }                                            // disarms
//
//   skyreach_test::start_counting();             // same thing, without RAII
//   controller.step(input);
//   std::size_t n = skyreach_test::stop_counting();  // -> allocations counted
//
//   skyreach_test::AllocationGuard strict(skyreach_test::AllocationGuard::kAbortOnAllocation);
//   // the first allocation prints a message and calls std::abort(), so a
//   // debugger/core dump shows the offending call stack.
//
// Counting is per thread: only allocations made by the thread that armed the
// counter, while it is armed, are counted (guards nest; an inner guard counts
// its own region and the outer guard still sees them). Every call of an
// allocation function counts as one allocation (realloc included, free and
// delete are not counted). total_allocations() is a process-wide atomic count
// of all allocations since start-up, armed or not.
//
// On platforms other than glibc only operator new is hooked (C malloc calls
// are then not counted); malloc_counter_hooks_libc() tells which is active.
#ifndef SKYREACH_TESTS_MALLOC_COUNTER_HPP
#define SKYREACH_TESTS_MALLOC_COUNTER_HPP

#include <cstddef>

namespace skyreach_test {

/// Arms counting on the calling thread and resets its counter to zero.
void start_counting() noexcept;
/// Disarms counting on the calling thread and returns the number of
/// allocations counted since start_counting().
std::size_t stop_counting() noexcept;
/// Allocations counted on the calling thread since it was last armed.
std::size_t allocation_count() noexcept;
/// True while counting is armed on the calling thread.
bool counting() noexcept;
/// Process-wide number of allocations since start-up (all threads, armed or not).
std::size_t total_allocations() noexcept;
/// True when the C allocation functions (malloc & co.) are hooked as well.
bool malloc_counter_hooks_libc() noexcept;

namespace detail {
struct CounterState {
  bool armed;
  bool abort_on_allocation;
  std::size_t count;
};
CounterState exchange_state(CounterState next) noexcept;
CounterState current_state() noexcept;
void merge_into(CounterState& outer, const CounterState& inner) noexcept;
}  // namespace detail

/// RAII: counts allocations on this thread for its lifetime. Nests.
class AllocationGuard {
 public:
  enum Mode { kCount, kAbortOnAllocation };

  explicit AllocationGuard(Mode mode = kCount) noexcept
      : previous_(detail::exchange_state({true, mode == kAbortOnAllocation, 0})) {}
  AllocationGuard(const AllocationGuard&) = delete;
  AllocationGuard& operator=(const AllocationGuard&) = delete;
  ~AllocationGuard() { stop(); }

  /// Allocations counted so far in this guard's region.
  std::size_t count() const noexcept { return active_ ? detail::current_state().count : final_count_; }

  /// Ends the region early and returns its allocation count (idempotent).
  std::size_t stop() noexcept {
    if (active_) {
      const detail::CounterState mine = detail::exchange_state(previous_);
      final_count_ = mine.count;
      active_ = false;
      // Propagate to an enclosing armed guard so nesting is transparent.
      detail::CounterState outer = detail::current_state();
      detail::merge_into(outer, mine);
      detail::exchange_state(outer);
    }
    return final_count_;
  }

 private:
  detail::CounterState previous_;
  bool active_ = true;
  std::size_t final_count_ = 0;
};

}  // namespace skyreach_test

#ifndef SKYREACH_MALLOC_COUNTER_API_ONLY
// ============================================================================
// Definitions (exactly one TU).
// ============================================================================
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>

#if defined(__GLIBC__)
#include <unistd.h>
#define SKYREACH_MALLOC_COUNTER_GLIBC 1
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void __libc_free(void* ptr);
void* __libc_memalign(std::size_t alignment, std::size_t size);
}
#else
#define SKYREACH_MALLOC_COUNTER_GLIBC 0
#endif

namespace skyreach_test {
namespace detail {

// Number of threads that currently have counting armed. While it is zero the
// hooks never touch thread-local storage, which keeps them safe during early
// process start-up (the dynamic loader may call malloc before TLS exists).
static std::atomic<int> g_armed_threads{0};
static std::atomic<std::size_t> g_total{0};
static thread_local CounterState t_state{false, false, 0};

static void write_stderr(const char* msg) noexcept {
  std::size_t n = 0;
  while (msg[n] != '\0') ++n;
#if SKYREACH_MALLOC_COUNTER_GLIBC
  ssize_t ignored = ::write(2, msg, n);
  (void)ignored;
#else
  std::fputs(msg, stderr);
#endif
}

inline void note_allocation() noexcept {
  g_total.fetch_add(1, std::memory_order_relaxed);
  if (g_armed_threads.load(std::memory_order_relaxed) == 0) return;
  CounterState& s = t_state;
  if (!s.armed) return;
  ++s.count;
  if (s.abort_on_allocation) {
    s.armed = false;
    write_stderr("skyreach_test::AllocationGuard(kAbortOnAllocation): heap allocation in a guarded "
                 "region; aborting\n");
    std::abort();
  }
}

CounterState exchange_state(CounterState next) noexcept {
  CounterState& s = t_state;
  const CounterState prev = s;
  if (prev.armed != next.armed) {
    g_armed_threads.fetch_add(next.armed ? 1 : -1, std::memory_order_relaxed);
  }
  s = next;
  return prev;
}

CounterState current_state() noexcept { return t_state; }

void merge_into(CounterState& outer, const CounterState& inner) noexcept {
  if (outer.armed) outer.count += inner.count;
}

inline void* raw_malloc(std::size_t size) noexcept {
#if SKYREACH_MALLOC_COUNTER_GLIBC
  return __libc_malloc(size);
#else
  return std::malloc(size);
#endif
}

inline void* raw_aligned(std::size_t alignment, std::size_t size) noexcept {
#if SKYREACH_MALLOC_COUNTER_GLIBC
  return __libc_memalign(alignment, size);
#else
  // aligned_alloc needs size to be a multiple of alignment.
  const std::size_t rounded = (size + alignment - 1) / alignment * alignment;
  return std::aligned_alloc(alignment, rounded == 0 ? alignment : rounded);
#endif
}

inline void raw_free(void* ptr) noexcept {
#if SKYREACH_MALLOC_COUNTER_GLIBC
  __libc_free(ptr);
#else
  std::free(ptr);
#endif
}

[[noreturn]] inline void throw_bad_alloc() {
#if defined(__cpp_exceptions) || defined(__EXCEPTIONS) || defined(_CPPUNWIND)
  throw std::bad_alloc();
#else
  write_stderr("skyreach_test: operator new: out of memory\n");
  std::abort();
#endif
}

inline void* new_impl(std::size_t size) {
  if (size == 0) size = 1;
  note_allocation();
  for (;;) {
    if (void* p = raw_malloc(size)) return p;
    std::new_handler handler = std::get_new_handler();
    if (handler == nullptr) throw_bad_alloc();
    handler();
  }
}

inline void* new_aligned_impl(std::size_t size, std::align_val_t al) {
  if (size == 0) size = 1;
  std::size_t alignment = static_cast<std::size_t>(al);
  if (alignment < sizeof(void*)) alignment = sizeof(void*);
  note_allocation();
  for (;;) {
    if (void* p = raw_aligned(alignment, size)) return p;
    std::new_handler handler = std::get_new_handler();
    if (handler == nullptr) throw_bad_alloc();
    handler();
  }
}

inline void* new_nothrow_impl(std::size_t size) noexcept {
#if defined(__cpp_exceptions) || defined(__EXCEPTIONS) || defined(_CPPUNWIND)
  try {
    return new_impl(size);
  } catch (...) {
    return nullptr;
  }
#else
  if (size == 0) size = 1;
  note_allocation();
  return raw_malloc(size);
#endif
}

inline void* new_aligned_nothrow_impl(std::size_t size, std::align_val_t al) noexcept {
#if defined(__cpp_exceptions) || defined(__EXCEPTIONS) || defined(_CPPUNWIND)
  try {
    return new_aligned_impl(size, al);
  } catch (...) {
    return nullptr;
  }
#else
  if (size == 0) size = 1;
  std::size_t alignment = static_cast<std::size_t>(al);
  if (alignment < sizeof(void*)) alignment = sizeof(void*);
  note_allocation();
  return raw_aligned(alignment, size);
#endif
}

}  // namespace detail

void start_counting() noexcept { detail::exchange_state({true, false, 0}); }

std::size_t stop_counting() noexcept { return detail::exchange_state({false, false, 0}).count; }

std::size_t allocation_count() noexcept { return detail::t_state.count; }

bool counting() noexcept { return detail::t_state.armed; }

std::size_t total_allocations() noexcept { return detail::g_total.load(std::memory_order_relaxed); }

bool malloc_counter_hooks_libc() noexcept { return SKYREACH_MALLOC_COUNTER_GLIBC != 0; }

}  // namespace skyreach_test

// ---------------------------------------------------------------- operator new/delete
void* operator new(std::size_t size) { return skyreach_test::detail::new_impl(size); }
void* operator new[](std::size_t size) { return skyreach_test::detail::new_impl(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return skyreach_test::detail::new_nothrow_impl(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return skyreach_test::detail::new_nothrow_impl(size);
}
void* operator new(std::size_t size, std::align_val_t al) { return skyreach_test::detail::new_aligned_impl(size, al); }
void* operator new[](std::size_t size, std::align_val_t al) {
  return skyreach_test::detail::new_aligned_impl(size, al);
}
void* operator new(std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  return skyreach_test::detail::new_aligned_nothrow_impl(size, al);
}
void* operator new[](std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  return skyreach_test::detail::new_aligned_nothrow_impl(size, al);
}

void operator delete(void* p) noexcept { skyreach_test::detail::raw_free(p); }
void operator delete[](void* p) noexcept { skyreach_test::detail::raw_free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { skyreach_test::detail::raw_free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { skyreach_test::detail::raw_free(p); }
void operator delete(void* p, std::size_t) noexcept { skyreach_test::detail::raw_free(p); }
void operator delete[](void* p, std::size_t) noexcept { skyreach_test::detail::raw_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { skyreach_test::detail::raw_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { skyreach_test::detail::raw_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { skyreach_test::detail::raw_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { skyreach_test::detail::raw_free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { skyreach_test::detail::raw_free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  skyreach_test::detail::raw_free(p);
}

// ---------------------------------------------------------------- C allocation functions
#if SKYREACH_MALLOC_COUNTER_GLIBC
extern "C" {

void* malloc(std::size_t size) noexcept {
  skyreach_test::detail::note_allocation();
  return __libc_malloc(size);
}

void* calloc(std::size_t n, std::size_t size) noexcept {
  skyreach_test::detail::note_allocation();
  return __libc_calloc(n, size);
}

void* realloc(void* ptr, std::size_t size) noexcept {
  skyreach_test::detail::note_allocation();
  return __libc_realloc(ptr, size);
}

void free(void* ptr) noexcept { __libc_free(ptr); }

void* memalign(std::size_t alignment, std::size_t size) noexcept {
  skyreach_test::detail::note_allocation();
  return __libc_memalign(alignment, size);
}

void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  skyreach_test::detail::note_allocation();
  return __libc_memalign(alignment, size);
}

int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return 22;  // EINVAL
  skyreach_test::detail::note_allocation();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}

void* valloc(std::size_t size) noexcept {
  skyreach_test::detail::note_allocation();
  return __libc_memalign(static_cast<std::size_t>(::sysconf(_SC_PAGESIZE)), size);
}

void* pvalloc(std::size_t size) noexcept {
  skyreach_test::detail::note_allocation();
  const std::size_t page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  return __libc_memalign(page, (size + page - 1) / page * page);
}

}  // extern "C"
#endif  // SKYREACH_MALLOC_COUNTER_GLIBC

#endif  // SKYREACH_MALLOC_COUNTER_API_ONLY
#endif  // SKYREACH_TESTS_MALLOC_COUNTER_HPP
