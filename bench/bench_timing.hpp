// Timing, statistics and JSON output shared by the benchmark programs.
//
// Timer: on x86-64 the time-stamp counter, read as  lfence; rdtsc; lfence  before the timed code
// and  rdtscp; lfence  after it, so the timed instructions can neither start before the first read
// nor still be in flight at the second; a compiler barrier on both sides keeps the compiler from
// moving work across the reads. The counter is invariant on this CPU class (constant_tsc,
// nonstop_tsc) and is converted to ns with a rate calibrated against CLOCK_MONOTONIC_RAW. Elsewhere
// std::chrono::steady_clock. Either way an empty begin/end pair is measured too (timer_overhead),
// and reported next to every per-call figure, which includes it.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include <sys/utsname.h>

#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#define SKYREACH_BENCH_TSC 1
#else
#define SKYREACH_BENCH_TSC 0
#endif

namespace skyreach_bench {

inline void compiler_barrier() { asm volatile("" ::: "memory"); }

#if SKYREACH_BENCH_TSC
inline std::uint64_t ticks_begin() {
  compiler_barrier();
  _mm_lfence();
  const std::uint64_t t = __rdtsc();
  _mm_lfence();
  compiler_barrier();
  return t;
}
inline std::uint64_t ticks_end() {
  compiler_barrier();
  unsigned aux;
  const std::uint64_t t = __rdtscp(&aux);
  _mm_lfence();
  compiler_barrier();
  return t;
}
inline const char* timer_name() { return "rdtsc/rdtscp (lfence-serialised), calibrated vs CLOCK_MONOTONIC_RAW"; }
#else
inline std::uint64_t ticks_now() {
  compiler_barrier();
  const auto t = std::chrono::steady_clock::now().time_since_epoch();
  compiler_barrier();
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(t).count());
}
inline std::uint64_t ticks_begin() { return ticks_now(); }
inline std::uint64_t ticks_end() { return ticks_now(); }
inline const char* timer_name() { return "std::chrono::steady_clock"; }
#endif

inline std::uint64_t monotonic_raw_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC_RAW, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}

// Ticks per ns, over `ms` milliseconds of busy waiting (median of three).
inline double calibrate_ticks_per_ns(int ms = 100) {
#if SKYREACH_BENCH_TSC
  double r[3];
  for (double& x : r) {
    const std::uint64_t n0 = monotonic_raw_ns(), t0 = ticks_begin();
    while (monotonic_raw_ns() - n0 < static_cast<std::uint64_t>(ms) * 1000000ull) {
    }
    const std::uint64_t n1 = monotonic_raw_ns(), t1 = ticks_end();
    x = static_cast<double>(t1 - t0) / static_cast<double>(n1 - n0);
  }
  std::sort(r, r + 3);
  return r[1];
#else
  (void)ms;
  return 1.0;
#endif
}

// Order statistics of a sample of durations in ticks (nearest rank), reported in ns.
struct Summary {
  std::size_t count = 0;
  double min_ns = 0, p50_ns = 0, p90_ns = 0, p99_ns = 0, p999_ns = 0, p9999_ns = 0, max_ns = 0, mean_ns = 0;
  std::size_t argmax = 0;  // index of the largest value in the sample as given
};

// Histogram bins: 20 per decade from 1 ns (edges 10^(j/20) ns), so each bin is 12% wide.
struct Histogram {
  static constexpr int per_decade = 20;
  struct Bin {
    double lo_ns, hi_ns;
    std::size_t count;
  };
  std::vector<Bin> bins;  // non-empty bins only, ascending
};

inline Summary summarise(const std::vector<std::uint32_t>& ticks, double ticks_per_ns, Histogram* hist = nullptr) {
  Summary s;
  s.count = ticks.size();
  if (ticks.empty()) return s;
  std::uint32_t maxv = 0;
  long double sum = 0;
  for (std::size_t i = 0; i < ticks.size(); ++i) {
    sum += ticks[i];
    if (ticks[i] > maxv) {
      maxv = ticks[i];
      s.argmax = i;
    }
  }
  std::vector<std::uint32_t> sorted(ticks);
  std::sort(sorted.begin(), sorted.end());
  auto rank = [&](double q) {  // nearest rank: the smallest value with at least q of the sample <= it
    std::size_t r = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
    r = std::max<std::size_t>(r, 1);
    return static_cast<double>(sorted[std::min(r, sorted.size()) - 1]) / ticks_per_ns;
  };
  s.min_ns = sorted.front() / ticks_per_ns;
  s.p50_ns = rank(0.5);
  s.p90_ns = rank(0.9);
  s.p99_ns = rank(0.99);
  s.p999_ns = rank(0.999);
  s.p9999_ns = rank(0.9999);
  s.max_ns = sorted.back() / ticks_per_ns;
  s.mean_ns = static_cast<double>(sum / static_cast<long double>(ticks.size())) / ticks_per_ns;
  if (hist) {
    hist->bins.clear();
    std::size_t i = 0;
    while (i < sorted.size()) {
      const double ns = sorted[i] / ticks_per_ns;
      const int j = ns < 1.0 ? 0 : static_cast<int>(std::floor(std::log10(ns) * Histogram::per_decade));
      const double lo = std::pow(10.0, static_cast<double>(j) / Histogram::per_decade);
      const double hi = std::pow(10.0, static_cast<double>(j + 1) / Histogram::per_decade);
      std::size_t k = i;
      while (k < sorted.size() && sorted[k] / ticks_per_ns < hi) ++k;
      if (k == i) k = i + 1;  // guards against rounding at an edge
      hist->bins.push_back({j == 0 ? 0.0 : lo, hi, k - i});
      i = k;
    }
  }
  return s;
}

// Durations are stored as 32-bit tick counts (1.6 s at 2.6 GHz); anything longer saturates.
inline std::uint32_t clamp_ticks(std::uint64_t d) {
  return d > 0xFFFFFFFFull ? 0xFFFFFFFFu : static_cast<std::uint32_t>(d);
}

// Empty begin/end pairs: what every per-call figure includes.
inline Summary timer_overhead(double ticks_per_ns, std::size_t pairs = 1000000) {
  std::vector<std::uint32_t> d(pairs);
  for (std::size_t i = 0; i < pairs; ++i) {
    const std::uint64_t t0 = ticks_begin();
    const std::uint64_t t1 = ticks_end();
    d[i] = clamp_ticks(t1 - t0);
  }
  return summarise(d, ticks_per_ns);
}

// Typical step of the counter between back-to-back reads (median of the non-zero differences): the
// counter's granularity or the cost of one read, whichever is larger. Per-call figures are
// multiples of it.
inline double timer_resolution_ns(double ticks_per_ns, std::size_t reads = 100000) {
  std::vector<std::uint32_t> d;
  d.reserve(reads);
  std::uint64_t prev = ticks_begin();
  for (std::size_t i = 0; i < reads; ++i) {
    const std::uint64_t t = ticks_begin();
    if (t > prev + 1) d.push_back(clamp_ticks(t - prev));  // +1: this VM's counter also steps by single ticks
    prev = t;
  }
  return summarise(d, ticks_per_ns).p50_ns;
}

inline void print_histogram(std::FILE* f, const Histogram& h, std::size_t total) {
  std::size_t cum = 0;
  std::fprintf(f, "      %10s %10s %12s %9s %10s\n", "from ns", "to ns", "count", "share", "cumulative");
  for (const auto& b : h.bins) {
    cum += b.count;
    std::fprintf(f, "      %10.1f %10.1f %12zu %8.4f%% %9.5f%%\n", b.lo_ns, b.hi_ns, b.count,
                 100.0 * static_cast<double>(b.count) / static_cast<double>(total),
                 100.0 * static_cast<double>(cum) / static_cast<double>(total));
  }
}

// ---------------------------------------------------------------- machine description
inline std::string read_first_line(const char* path) {
  std::FILE* f = std::fopen(path, "r");
  if (!f) return "";
  char buf[512];
  std::string out;
  if (std::fgets(buf, sizeof buf, f)) out = buf;
  std::fclose(f);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

inline std::string cpu_model() {
  std::FILE* f = std::fopen("/proc/cpuinfo", "r");
  if (!f) return "unknown";
  char buf[1024];
  std::string out = "unknown";
  while (std::fgets(buf, sizeof buf, f)) {
    if (std::strncmp(buf, "model name", 10) == 0) {
      const char* c = std::strchr(buf, ':');
      if (c) {
        out = c + 1;
        while (!out.empty() && (out.front() == ' ' || out.front() == '\t')) out.erase(out.begin());
        while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
      }
      break;
    }
  }
  std::fclose(f);
  return out;
}

inline std::string kernel() {
  utsname u;
  if (uname(&u) != 0) return "unknown";
  return std::string(u.sysname) + " " + u.release + " " + u.machine;
}

inline std::string governor() {
  const std::string g = read_first_line("/sys/devices/system/cpu/cpu0/cpufreq/scaling_governor");
  return g.empty() ? "not readable (no cpufreq in this VM)" : g;
}

inline std::string compiler() {
#if defined(__clang__)
  return std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
  return std::string("g++ ") + __VERSION__;
#else
  return "unknown";
#endif
}

#ifndef SKYREACH_BENCH_CXX_FLAGS
#define SKYREACH_BENCH_CXX_FLAGS "unknown"
#endif

inline std::string flags() { return SKYREACH_BENCH_CXX_FLAGS; }

// ---------------------------------------------------------------- minimal JSON writer
inline std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else {
      o += c;
    }
  }
  return o;
}

inline std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

inline void json_summary_fields(std::FILE* f, const Summary& s, const char* indent) {
  std::fprintf(f, "%s\"count\": %zu, \"min_ns\": %s, \"p50_ns\": %s, \"p90_ns\": %s, \"p99_ns\": %s,\n", indent,
               s.count, json_number(s.min_ns).c_str(), json_number(s.p50_ns).c_str(), json_number(s.p90_ns).c_str(),
               json_number(s.p99_ns).c_str());
  std::fprintf(f, "%s\"p999_ns\": %s, \"p9999_ns\": %s, \"max_ns\": %s, \"mean_ns\": %s", indent,
               json_number(s.p999_ns).c_str(), json_number(s.p9999_ns).c_str(), json_number(s.max_ns).c_str(),
               json_number(s.mean_ns).c_str());
}

inline void json_histogram(std::FILE* f, const Histogram& h) {
  std::fprintf(f, "[");
  for (std::size_t i = 0; i < h.bins.size(); ++i)
    std::fprintf(f, "%s[%s, %s, %zu]", i ? ", " : "", json_number(h.bins[i].lo_ns).c_str(),
                 json_number(h.bins[i].hi_ns).c_str(), h.bins[i].count);
  std::fprintf(f, "]");
}

inline void json_machine(std::FILE* f, const char* indent) {
  std::fprintf(f, "%s\"machine\": {\"cpu\": \"%s\", \"cpus\": %u, \"governor\": \"%s\", \"kernel\": \"%s\",\n", indent,
               json_escape(cpu_model()).c_str(), std::thread::hardware_concurrency(), json_escape(governor()).c_str(),
               json_escape(kernel()).c_str());
  std::fprintf(f, "%s  \"compiler\": \"%s\", \"flags\": \"%s\"}", indent, json_escape(compiler()).c_str(),
               json_escape(flags()).c_str());
}

inline void print_machine(std::FILE* f) {
  std::fprintf(f, "machine   %s, %u CPUs, governor %s\n", cpu_model().c_str(), std::thread::hardware_concurrency(),
               governor().c_str());
  std::fprintf(f, "          %s; %s, flags %s\n", kernel().c_str(), compiler().c_str(), flags().c_str());
}

}  // namespace skyreach_bench
