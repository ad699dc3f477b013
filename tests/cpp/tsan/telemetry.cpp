// Under ThreadSanitizer (built with -fsanitize=thread, no suppressions): a real SdofController
// (SdofConfig::paper()) runs 10^7 steps (1000 s at 10 kHz) in one thread and publishes its
// telemetry after every step (the channel instrumented; the steps themselves are not, see
// uninstrumented/drive_sdof.cpp), while another thread reads the channel as fast as it can. Every frame
// read must be self-consistent and sample indices must never go backwards; a spread sample of the
// frames of the first 10^6 samples is replayed bit for bit (tests/cpp/telemetry_checks.hpp). TSan
// fails the run on any data race between the two threads.
//
// By hand (from the repository root; <eigen3> the Eigen include directory):
//   g++ -std=c++17 -O2 -I cpp/include -I tests/cpp -I <eigen3> -c
//       tests/cpp/tsan/uninstrumented/drive_sdof.cpp -o /tmp/drive_sdof.o
//   g++ -std=c++17 -O1 -g -fsanitize=thread -I cpp/include -I tests/cpp -I <eigen3>
//       tests/cpp/tsan/telemetry.cpp /tmp/drive_sdof.o -o /tmp/tsan_tele -pthread && /tmp/tsan_tele
#include <chrono>
#include <cstdio>
#include <memory>

#include <skyreach/controller.hpp>
#include <skyreach/telemetry.hpp>

#include "check.hpp"
#include "telemetry_checks.hpp"
#include "tsan/uninstrumented/drive_sdof.hpp"

int main() {
  using namespace skyreach;
  using namespace skyreach_test;
  const auto t0 = std::chrono::steady_clock::now();
  // Frames of the first 10^6 samples are replayed bit for bit (a replay of all 10^7 would double the
  // run); every frame of the 10^7 is checked for consistency and order.
  const HammerResult r = hammer_paper_sdof(UninstrumentedSdofStream{}, 10000000, 2000, 1000000, "tsan SdofController");
  CHECK(r.steps >= 10000000u);
  std::printf("wall %.1f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return check_summary("tsan_telemetry");
}
