// step() for instruction counting under callgrind (bench/callgrind_counts.py runs the programs).
//
// The program records its family's closed-loop stream (sim::run in bench_simulation.cpp, as the
// latency benchmark; the simulator is compiled once, in the skyreach_sim library), runs the
// pre-engage part untimed, engages, and then calls skyreach_measured_steps(): `steps` consecutive
// step() calls from the engage sample on. callgrind collects only inside that function
// (--toggle-collect=*skyreach_measured_steps*), so instructions / steps is the cost of one engaged,
// adapting step() plus the few instructions of the loop around it (load two pointers, count the
// status). Where valgrind/callgrind.h is available the simulation before it runs uninstrumented
// (--instr-atstart=no, CALLGRIND_START_INSTRUMENTATION), which keeps a run to a few seconds.
//
// Usage: <program> --list | --info | --case NAME [--steps N (20000)] [--record-seconds S (7)]
#pragma once

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "bench_cases.hpp"
#include "bench_timing.hpp"

#if defined(__has_include)
#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define SKYREACH_BENCH_CALLGRIND_REQUESTS 1
#endif
#endif
#ifndef SKYREACH_BENCH_CALLGRIND_REQUESTS
#define SKYREACH_BENCH_CALLGRIND_REQUESTS 0
#define CALLGRIND_START_INSTRUMENTATION
#endif

namespace skyreach_bench {

// The measured region: the only function callgrind collects.
template <typename Ctl>
__attribute__((noinline)) void skyreach_measured_steps(Ctl& ctl,
                                                       const Stream<typename ControllerTraits<Ctl>::Scalar>& s,
                                                       Eigen::Index first, Eigen::Index count, long* statuses) {
  for (Eigen::Index k = first; k < first + count; ++k) ++statuses[static_cast<int>(step_at(ctl, s, k))];
}

struct InstructionOptions {
  std::string name;
  long steps = 20000;
  double record_seconds = 7.0;
};

template <typename Ctl>
int measure_case(const CaseInfo& info, const InstructionOptions& opt) {
  using Scalar = typename ControllerTraits<Ctl>::Scalar;
  Recording rec;
  if (!record(info.family, rec, opt.record_seconds)) return 1;
  const Stream<Scalar> s = stream_of<Scalar>(rec);
  std::unique_ptr<Ctl> ctl = make_controller<Ctl>(info);
  if (!ctl) return 1;
  const Eigen::Index ke = s.engage;
  if (ke < 0 || ke + opt.steps > s.samples) {
    std::fprintf(stderr, "%s: %ld steps from the engage sample %ld do not fit in %ld samples; raise --record-seconds\n",
                 info.name, opt.steps, static_cast<long>(ke), static_cast<long>(s.samples));
    return 1;
  }
  for (Eigen::Index k = 0; k < ke; ++k) step_at(*ctl, s, k);
  ctl->engage();
  long statuses[6] = {0, 0, 0, 0, 0, 0};
  CALLGRIND_START_INSTRUMENTATION;
  skyreach_measured_steps(*ctl, s, ke, opt.steps, statuses);
  std::printf("{\"case\": \"%s\", \"steps\": %ld, \"first_sample\": %ld, \"dofs\": %ld, \"parameters\": %ld, "
              "\"statuses\": {\"ok\": %ld, \"saturated\": %ld, \"disengaged\": %ld, \"input_fault\": %ld, "
              "\"numeric_fault\": %ld, \"not_configured\": %ld}}\n",
              info.name, opt.steps, static_cast<long>(ke), static_cast<long>(ctl->dofs()),
              static_cast<long>(ctl->parameters()), statuses[0], statuses[1], statuses[2], statuses[3], statuses[4],
              statuses[5]);
  return 0;
}

// The cases of family F: with `list`, prints their names and returns 0; else measures the case
// named opt.name and returns its status, or -1 if F has no such case. Instantiated in the family's
// translation unit (latency_<family>.cpp).
template <Family F>
int measure_family(const InstructionOptions& opt, bool list) {
  int rc = -1;
  for_each_case_in<F>([&](auto tag, const CaseInfo& c) {
    if (list) {
      std::printf("%s\n", c.name);
      rc = 0;
    } else if (rc == -1 && opt.name == c.name) {
      rc = measure_case<typename decltype(tag)::type>(c, opt);
    }
  });
  return list ? 0 : rc;
}
extern template int measure_family<Family::Sdof>(const InstructionOptions&, bool);
extern template int measure_family<Family::Dof3Diagonal>(const InstructionOptions&, bool);
extern template int measure_family<Family::Dof6Symmetric>(const InstructionOptions&, bool);

// main() of an instruction-count program holding the cases of the given families.
template <Family... Fs>
int instruction_main(int argc, char** argv) {
  InstructionOptions opt;
  bool list = false, info = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--list")
      list = true;
    else if (a == "--info")
      info = true;
    else if (a == "--case" && has_value)
      opt.name = argv[++i];
    else if (a == "--steps" && has_value)
      opt.steps = std::atol(argv[++i]);
    else if (a == "--record-seconds" && has_value)
      opt.record_seconds = std::atof(argv[++i]);
    else {
      std::fprintf(stderr, "usage: %s --list | --info | --case NAME [--steps N] [--record-seconds S]\n", argv[0]);
      return 2;
    }
  }
  if (info) {
    std::printf("{\"callgrind_client_requests\": %s, \"compiler\": \"%s\", \"flags\": \"%s\"}\n",
                SKYREACH_BENCH_CALLGRIND_REQUESTS ? "true" : "false", json_escape(compiler()).c_str(),
                json_escape(flags()).c_str());
    return 0;
  }
  int rc = -1;
  ((rc = rc == -1 || list ? measure_family<Fs>(opt, list) : rc), ...);
  if (list) return 0;
  if (rc == -1) {
    std::fprintf(stderr, "unknown case '%s' (--list shows this program's cases)\n", opt.name.c_str());
    return 2;
  }
  return rc;
}

}  // namespace skyreach_bench
