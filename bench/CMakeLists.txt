# Benchmarks. Added by the top-level CMakeLists.txt when SKYREACH_BUILD_BENCH=ON; bench/run.sh
# configures and builds them (Release) into build/bench and runs them.
#
#   skyreach_latency_bench   per-call step() latency distributions, the rig's per-call cost
#   skyreach_rt_loop         10 kHz periodic loop (clock_nanosleep TIMER_ABSTIME, mlockall,
#                            SCHED_FIFO where permitted) against the simulated rig
#   skyreach_sim_bench       the simulator's speed: closed-loop samples/s, cost split, open loop
#   skyreach_instructions    the SDOF cases' step() under callgrind (bench/callgrind_counts.py):
#                            instructions per step; tests/test_instruction_gate.py builds only this
#   skyreach_instructions_mdof   the same for the 3-DOF and 6-DOF cases
#
# Every program links skyreach_sim and skyreach_fixed_laws (top-level CMakeLists.txt): the simulator
# (sim::run, sim::Rig) and the controllers' configure() are compiled once, in those libraries, and
# the programs only include their declarations.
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
  target_link_libraries(${name} PRIVATE skyreach::core skyreach_sim skyreach_fixed_laws)
  target_compile_options(${name} PRIVATE ${_skyreach_bench_warnings})
  target_compile_definitions(${name} PRIVATE "SKYREACH_BENCH_CXX_FLAGS=\"${_skyreach_bench_flags}\"")
  set_target_properties(${name} PROPERTIES CXX_EXTENSIONS OFF)
endfunction()

# What the programs need of the simulator (bench_simulation.cpp: the cases' closed-loop records, the
# base motion, the rig configurations, the latency benchmark's rig part): the one translation unit
# besides sim_bench.cpp that includes simulation.hpp, shared by the programs.
add_library(skyreach_bench_simulation OBJECT bench_simulation.cpp)
_skyreach_bench_target(skyreach_bench_simulation)

# One translation unit per controller family (latency_<family>.cpp), compiled in parallel; the
# multi-DOF ones also hold their instruction-count cases, so that each of those controller types is
# compiled once. The SDOF instruction-count cases (the CI gate's) have their own translation unit.
foreach(_family sdof 3dof 6dof)
  add_library(skyreach_bench_${_family} OBJECT latency_${_family}.cpp)
  _skyreach_bench_target(skyreach_bench_${_family})
endforeach()

add_executable(skyreach_latency_bench latency_bench.cpp
  $<TARGET_OBJECTS:skyreach_bench_sdof> $<TARGET_OBJECTS:skyreach_bench_3dof> $<TARGET_OBJECTS:skyreach_bench_6dof>
  $<TARGET_OBJECTS:skyreach_bench_simulation>)
_skyreach_bench_target(skyreach_latency_bench)

add_executable(skyreach_rt_loop rt_loop.cpp $<TARGET_OBJECTS:skyreach_bench_simulation>)
_skyreach_bench_target(skyreach_rt_loop)

add_executable(skyreach_sim_bench sim_bench.cpp $<TARGET_OBJECTS:skyreach_bench_simulation>)
_skyreach_bench_target(skyreach_sim_bench)

# Instruction counts: the SDOF cases (the CI gate builds only this one: skyreach_sim,
# bench_simulation.cpp and instructions_sdof.cpp) and the multi-DOF ones.
add_executable(skyreach_instructions instructions_sdof.cpp $<TARGET_OBJECTS:skyreach_bench_simulation>)
_skyreach_bench_target(skyreach_instructions)
add_executable(skyreach_instructions_mdof instructions_mdof.cpp
  $<TARGET_OBJECTS:skyreach_bench_3dof> $<TARGET_OBJECTS:skyreach_bench_6dof> $<TARGET_OBJECTS:skyreach_bench_simulation>)
_skyreach_bench_target(skyreach_instructions_mdof)

# The RT loop needs clock_nanosleep (POSIX realtime); older glibc has it in librt.
find_library(_skyreach_librt rt)
if(_skyreach_librt)
  target_link_libraries(skyreach_rt_loop PRIVATE ${_skyreach_librt})
endif()
