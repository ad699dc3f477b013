# Benchmarks. Added by the top-level CMakeLists.txt when SKYREACH_BUILD_BENCH=ON; bench/run.sh
# configures and builds them (Release) into build/bench and runs them.
#
#   skyreach_latency_bench   per-call step() latency distributions, plant + sensor cost
#   skyreach_rt_loop         10 kHz periodic loop (clock_nanosleep TIMER_ABSTIME, mlockall,
#                            SCHED_FIFO where permitted) against the simulated plant
#   skyreach_instructions    the SDOF cases' step() under callgrind (bench/callgrind_counts.py):
#                            instructions per step; tests/test_instruction_gate.py builds only this
#   skyreach_instructions_mdof   the same for the 3-DOF and 6-DOF cases
#
# The compiler and flags are compiled into each program and reported with its results (the
# instruction baseline in bench/instruction_baseline.json is only comparable for the same ones).

string(TOUPPER "${CMAKE_BUILD_TYPE}" _skyreach_bench_config)
set(_skyreach_bench_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_skyreach_bench_config}}")
string(STRIP "${_skyreach_bench_flags}" _skyreach_bench_flags)

if(MSVC)
  set(_skyreach_bench_warnings /W4)
else()
  set(_skyreach_bench_warnings -Wall -Wextra -Wpedantic)
endif()

function(_skyreach_bench_target name)
  target_link_libraries(${name} PRIVATE skyreach::core)
  target_compile_options(${name} PRIVATE ${_skyreach_bench_warnings})
  target_compile_definitions(${name} PRIVATE "SKYREACH_BENCH_CXX_FLAGS=\"${_skyreach_bench_flags}\"")
  set_target_properties(${name} PROPERTIES CXX_EXTENSIONS OFF)
endfunction()

# The simulator records (recording.cpp), compiled once for every program that needs them.
add_library(skyreach_bench_recording OBJECT recording.cpp)
_skyreach_bench_target(skyreach_bench_recording)

# One translation unit per controller family, so that the builds run in parallel.
add_executable(skyreach_latency_bench
  latency_bench.cpp latency_sdof.cpp latency_3dof.cpp latency_6dof.cpp plant_bench.cpp
  $<TARGET_OBJECTS:skyreach_bench_recording>)
_skyreach_bench_target(skyreach_latency_bench)

add_executable(skyreach_rt_loop rt_loop.cpp)
_skyreach_bench_target(skyreach_rt_loop)

# Instruction counts: the SDOF cases (the CI gate builds only this, so its record comes from the
# light stepper loop of stepper_recording.cpp, not sim::run) and the multi-DOF ones.
add_executable(skyreach_instructions instructions_sdof.cpp stepper_recording.cpp)
_skyreach_bench_target(skyreach_instructions)
add_executable(skyreach_instructions_mdof instructions_mdof.cpp $<TARGET_OBJECTS:skyreach_bench_recording>)
_skyreach_bench_target(skyreach_instructions_mdof)

# The RT loop needs clock_nanosleep (POSIX realtime); older glibc has it in librt.
find_library(_skyreach_librt rt)
if(_skyreach_librt)
  target_link_libraries(skyreach_rt_loop PRIVATE ${_skyreach_librt})
endif()
