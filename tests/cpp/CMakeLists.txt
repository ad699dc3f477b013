# C++ test suite. Added by the top-level CMakeLists.txt when SKYREACH_BUILD_TESTS=ON.
#
# Everything is glob-based (CONFIGURE_DEPENDS), so a new test needs no CMake
# edit: drop a file in the right folder and re-run the build.
#
#   tests/cpp/test_<x>.cpp      -> executable + ctest test  "test_<x>"
#       -Wall -Wextra -Wpedantic -Werror, normal build type (Release in CI) but compiled at
#       SKYREACH_TEST_OPTIMIZATION (-O1; see below); linked with skyreach_sim (built at the build
#       type's level, so sim::run() is compiled once for all of them) and skyreach_fixed_laws
#       (the fixed-size controllers' configure(), compiled_laws.hpp).
#   tests/cpp/noexcept/<x>.cpp  -> executable + ctest test  "noexcept_<x>"
#       -fno-exceptions -fno-rtti -Wall -Wextra -Werror, at -O0: what it proves is that the core
#       compiles and runs without exceptions (the optimised -fno-exceptions build is the Cortex-M
#       one, tests/test_embedded_build.py).
#   tests/cpp/alloc/<x>.cpp     -> two executables + ctest tests:
#       "alloc_<x>"        normal build type, same warnings as test_*, linked as test_* are.
#       "alloc_<x>_debug"  -O0, asserts ON (NDEBUG undefined) and
#                          EIGEN_RUNTIME_NO_MALLOC defined, so that
#                          Eigen::internal::set_is_malloc_allowed(false)
#                          turns any Eigen heap allocation into an assert.
#                          SKYREACH_TEST_DEBUG_VARIANT=1 is defined as well.
#
# Every test executable has tests/cpp on its include path, so tests can use
#   #include "check.hpp"           (assertion harness; any number of TUs)
#   #include "malloc_counter.hpp"  (allocation hooks; exactly ONE TU per executable)
# Each source file is one test executable (one TU), so that rule is satisfied
# automatically as long as a test does not add further sources.
#
# A test passes when its executable exits with status 0 (return
# check_summary("name") from main). Each test has a 300 s ctest timeout.
#
# The names must match tests/test_cpp_suite.py, which mirrors these globs to
# create one pytest item per ctest test: keep both in sync.
# File stems must match [A-Za-z0-9_]+ (they become target and test names).

set(SKYREACH_TEST_TIMEOUT 300 CACHE STRING "ctest timeout (seconds) for each C++ test")
# The unit tests' own translation units check results, not speed: -O1 compiles them in about half
# the time of -O3 (each instantiates many controller types), and IEEE results do not depend on the
# level (no -ffast-math, no FMA contraction without -march). What must be measured in a release
# build keeps the build type's level: the skyreach_sim library the simulation tests call, and the
# alloc/ tests (no allocation in Release, as Drake's LimitMalloc). Empty: the build type's level.
if(MSVC)
  set(_skyreach_test_opt_default "")
else()
  set(_skyreach_test_opt_default "-O1")
endif()
set(SKYREACH_TEST_OPTIMIZATION "${_skyreach_test_opt_default}" CACHE STRING "optimisation flag for tests/cpp/test_*.cpp")

if(MSVC)
  set(_skyreach_test_warnings /W4 /WX)
  set(_skyreach_no_exceptions /GR- /EHs-c- /D_HAS_EXCEPTIONS=0)
  set(_skyreach_noexcept_flags /W4 /WX ${_skyreach_no_exceptions})
  set(_skyreach_debug_flags /Od /UNDEBUG)
else()
  set(_skyreach_test_warnings -Wall -Wextra -Wpedantic -Werror)
  set(_skyreach_no_exceptions -fno-exceptions -fno-rtti)
  set(_skyreach_noexcept_flags ${_skyreach_no_exceptions} -Wall -Wextra -Werror -O0)
  # Appended after CMAKE_CXX_FLAGS_<CONFIG>, so these win over -O3 -DNDEBUG.
  set(_skyreach_debug_flags -O0 -UNDEBUG)
endif()

function(_skyreach_add_cpp_test name source)
  cmake_parse_arguments(ARG "" "" "OPTIONS;DEFINITIONS;ARGS" ${ARGN})
  if(NOT name MATCHES "^[A-Za-z0-9_]+$")
    message(FATAL_ERROR
      "skyreach tests: '${source}' gives test name '${name}'; "
      "test file names must match [A-Za-z0-9_]+.cpp")
  endif()
  if(TARGET ${name})
    message(FATAL_ERROR "skyreach tests: duplicate test name '${name}' (from ${source})")
  endif()
  add_executable(${name} "${source}")
  target_link_libraries(${name} PRIVATE skyreach::core)
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_options(${name} PRIVATE ${ARG_OPTIONS})
  if(ARG_DEFINITIONS)
    target_compile_definitions(${name} PRIVATE ${ARG_DEFINITIONS})
  endif()
  set_target_properties(${name} PROPERTIES CXX_EXTENSIONS OFF)
  add_test(NAME ${name} COMMAND ${name} ${ARG_ARGS})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${SKYREACH_TEST_TIMEOUT})
endfunction()

# tests/cpp/alloc/*.cpp (first: the longest compiles, so that a parallel build starts them first)
file(GLOB _skyreach_alloc_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/alloc/*.cpp")
list(SORT _skyreach_alloc_tests)
foreach(_src IN LISTS _skyreach_alloc_tests)
  get_filename_component(_stem "${_src}" NAME_WLE)
  _skyreach_add_cpp_test(alloc_${_stem} "${_src}" OPTIONS ${_skyreach_test_warnings})
  # The controller types' configure() from skyreach_sim and skyreach_fixed_laws (compiled_laws.hpp);
  # the debug variant compiles its own (EIGEN_RUNTIME_NO_MALLOC changes Eigen's inline functions, so
  # its objects must not be mixed with the libraries').
  target_link_libraries(alloc_${_stem} PRIVATE skyreach_sim skyreach_fixed_laws)
  if(NOT SKYREACH_SANITIZE)  # with it, fuzz_step carries this proof (below)
    _skyreach_add_cpp_test(alloc_${_stem}_debug "${_src}"
      OPTIONS ${_skyreach_test_warnings} ${_skyreach_debug_flags}
      DEFINITIONS EIGEN_RUNTIME_NO_MALLOC SKYREACH_TEST_DEBUG_VARIANT=1)
  endif()
endforeach()

# --------------------------------------------------------------------------- sanitizers
# SKYREACH_SANITIZE=ON (tests/test_cpp_suite.py turns it on, so CI runs these) adds:
#   san_<x>   tests/cpp/test_<x>.cpp files with a line that starts "// skyreach-test: sanitize"
#             (then a space or the end), again, with AddressSanitizer + UndefinedBehaviorSanitizer
#             (SKYREACH_SANITIZE_FLAGS)
#   fuzz_<x>  tests/cpp/fuzz/<x>.cpp, with the same sanitizers: each file is both a libFuzzer target
#             (LLVMFuzzerTestOneInput) and, with its own main(), a seeded random driver; ctest runs
#             the driver (`--steps SKYREACH_FUZZ_STEPS`), or libFuzzer with SKYREACH_LIBFUZZER=ON
#             (Clang only) for SKYREACH_LIBFUZZER_SECONDS
#   tsan_<x>  tests/cpp/tsan/<x>.cpp, with ThreadSanitizer
# All at -O1 (skyreach_san_laws: -O0) with asserts on (NDEBUG undefined) and line tables (-g1) for
# the reports. A finding fails the test: -fno-sanitize-recover=all, halt_on_error=1 (ctest
# ENVIRONMENT below), and the non-zero exit of ASan and of LeakSanitizer at exit.
# san_ and fuzz_ link skyreach_san_laws, the SDOF and Dynamic controllers' configure()
# (compiled_laws.hpp) built with the same sanitizers, instead of skyreach_sim and
# skyreach_fixed_laws: so the design code is checked too. A marked test therefore must not need the
# simulator library (sim::run); the simulator is not rebuilt with sanitizers (its two big sources
# alone would cost more compile time than all of the san_ tests), so test_sim_* have no san_ variant.
# tsan_ links the normal libraries: ThreadSanitizer only needs the code that races instrumented.
# With SKYREACH_SANITIZE the job also carries two proofs that otherwise have builds of their own:
# fuzz_step and skyreach_san_laws compile with -fno-exceptions -fno-rtti (the noexcept/ test: all
# eight controller types, configure() and step()), and fuzz_step forbids Eigen's heap inside every
# step() call, asserts on (the alloc/ test's _debug variant). A marked test_<x> is then built once,
# as san_<x>.
option(SKYREACH_SANITIZE "Also build and run san_*, fuzz_* and tsan_* (sanitizer) tests" OFF)
option(SKYREACH_LIBFUZZER "With SKYREACH_SANITIZE and Clang: fuzz_* as libFuzzer targets" OFF)
set(SKYREACH_FUZZ_STEPS 10000000 CACHE STRING "step() calls of each fuzz_* seeded run")
set(SKYREACH_LIBFUZZER_SECONDS 60 CACHE STRING "-max_total_time of each fuzz_* libFuzzer run")
set(SKYREACH_SANITIZE_FLAGS
  -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer
  CACHE STRING "compile and link flags of the san_* and fuzz_* tests")
set(SKYREACH_TSAN_FLAGS -fsanitize=thread -fno-omit-frame-pointer CACHE STRING
  "compile and link flags of the tsan_* tests")
# The marker line of a test_*.cpp that also runs under ASan + UBSan (tests/test_cpp_suite.py reads
# the same line).
set(_skyreach_sanitize_marker "// skyreach-test: sanitize")

file(GLOB _skyreach_fuzz_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/*.cpp")
file(GLOB _skyreach_tsan_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tsan/*.cpp")
list(SORT _skyreach_fuzz_tests)
list(SORT _skyreach_tsan_tests)
set(_skyreach_san_names "")

if(SKYREACH_SANITIZE)
  if(MSVC)
    message(FATAL_ERROR "SKYREACH_SANITIZE needs GCC or Clang (-fsanitize=address,undefined and thread)")
  endif()
  if(SKYREACH_LIBFUZZER AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SKYREACH_LIBFUZZER needs Clang with libFuzzer (CXX=clang++; Debian: clang-14 "
      "libclang-rt-14-dev); without it the fuzz_* tests are seeded random drivers")
  endif()
  include(CheckCXXSourceCompiles)
  foreach(_kind IN ITEMS SANITIZE TSAN)
    set(CMAKE_REQUIRED_FLAGS "${SKYREACH_${_kind}_FLAGS}")
    string(REPLACE ";" " " CMAKE_REQUIRED_FLAGS "${CMAKE_REQUIRED_FLAGS}")
    set(CMAKE_REQUIRED_LINK_OPTIONS ${SKYREACH_${_kind}_FLAGS})
    check_cxx_source_compiles("int main() { return 0; }" SKYREACH_HAVE_${_kind})
    unset(CMAKE_REQUIRED_FLAGS)
    unset(CMAKE_REQUIRED_LINK_OPTIONS)
    if(NOT SKYREACH_HAVE_${_kind})
      message(FATAL_ERROR
        "SKYREACH_SANITIZE: ${CMAKE_CXX_COMPILER} cannot build with ${SKYREACH_${_kind}_FLAGS}. "
        "Install the sanitizer runtimes (Debian, GCC 12: libasan8 libubsan1 libtsan2; Clang 14: "
        "libclang-rt-14-dev) or configure with -DSKYREACH_SANITIZE=OFF")
    endif()
  endforeach()

  # -UNDEBUG: assert() and eigen_assert() on (index checks inside fixed-size objects, which ASan
  # cannot see). EIGEN_MALLOC_ALREADY_ALIGNED=1: under ASan Eigen otherwise switches to its own
  # over-allocating aligned malloc, which hides overflows into its padding and cannot free what
  # code built without ASan allocated (ASan's malloc is 16-byte aligned, as Eigen needs here; the
  # asserts check it).
  # EIGEN_RUNTIME_NO_MALLOC (in every sanitized object, so Eigen's inline functions agree): the fuzz
  # harness forbids Eigen's heap inside each step() call, which then asserts on any allocation.
  set(_skyreach_san_compile ${SKYREACH_SANITIZE_FLAGS} -O1 -g1 -UNDEBUG -DEIGEN_MALLOC_ALREADY_ALIGNED=1
    -DEIGEN_RUNTIME_NO_MALLOC)
  set(_skyreach_tsan_compile ${SKYREACH_TSAN_FLAGS} -O1 -g1 -UNDEBUG)
  set(_skyreach_san_env
    "ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1"
    "UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1")
  set(_skyreach_tsan_env "TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1")
  # The fuzz runs without detect_stack_use_after_return: its fake stacks slow 10^7 steps several
  # times over; the san_ tests, short, keep it.
  string(REPLACE "detect_stack_use_after_return=1:" "" _skyreach_fuzz_env "${_skyreach_san_env}")
  if(SKYREACH_LIBFUZZER)
    set(_skyreach_fuzz_compile ${_skyreach_san_compile} ${_skyreach_no_exceptions} -fsanitize=fuzzer -DSKYREACH_LIBFUZZER)
    set(_skyreach_fuzz_link ${SKYREACH_SANITIZE_FLAGS} -fsanitize=fuzzer)
    set(_skyreach_san_laws_extra -fsanitize=fuzzer-no-link)  # coverage of configure() too
  else()
    set(_skyreach_fuzz_compile ${_skyreach_san_compile} ${_skyreach_no_exceptions})
    set(_skyreach_fuzz_link ${SKYREACH_SANITIZE_FLAGS})
    set(_skyreach_san_laws_extra "")
  endif()

  # configure() of the SDOF and Dynamic controller types, sanitized (the sources of
  # skyreach_fixed_laws' SDOF half and of skyreach_sim's compiled laws).
  add_library(skyreach_san_laws STATIC EXCLUDE_FROM_ALL
    "${PROJECT_SOURCE_DIR}/cpp/src/compiled_laws_dynamic.cpp"
    "${PROJECT_SOURCE_DIR}/cpp/src/compiled_laws_sdof.cpp")
  target_link_libraries(skyreach_san_laws PUBLIC skyreach::core)
  # SKYREACH_FIXED_LAWS_COMPILED also declares the fixed multi-DOF types, which this library does not
  # hold: a san_ test may build the SDOF and Dynamic ones only.
  target_compile_definitions(skyreach_san_laws PUBLIC SKYREACH_DYNAMIC_LAWS_COMPILED SKYREACH_FIXED_LAWS_COMPILED)
  # At -O0 (after the -O1 of _skyreach_san_compile): design-time code, called once per configure(),
  # whose compile time -O0 about halves while the fuzz run hardly slows.
  target_compile_options(skyreach_san_laws PRIVATE ${_skyreach_san_compile} -O0 ${_skyreach_no_exceptions}
    ${_skyreach_test_warnings} ${_skyreach_san_laws_extra})
  set_target_properties(skyreach_san_laws PROPERTIES CXX_EXTENSIONS OFF)

  function(_skyreach_add_san_test name source compile link env)
    _skyreach_add_cpp_test(${name} "${source}" OPTIONS ${_skyreach_test_warnings} ${compile} ARGS ${ARGN})
    target_link_options(${name} PRIVATE ${link})
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "${env}")
  endfunction()

  # tests/cpp/fuzz/*.cpp (COST: long runs, which ctest -j then starts first)
  if(SKYREACH_LIBFUZZER)
    set(_skyreach_fuzz_args -max_total_time=${SKYREACH_LIBFUZZER_SECONDS} -print_final_stats=1)
  else()
    set(_skyreach_fuzz_args --steps ${SKYREACH_FUZZ_STEPS})
  endif()
  foreach(_src IN LISTS _skyreach_fuzz_tests)
    get_filename_component(_stem "${_src}" NAME_WLE)
    _skyreach_add_san_test(fuzz_${_stem} "${_src}" "${_skyreach_fuzz_compile}" "${_skyreach_fuzz_link}"
      "${_skyreach_fuzz_env}" ${_skyreach_fuzz_args})
    target_link_libraries(fuzz_${_stem} PRIVATE skyreach_san_laws)
    set_tests_properties(fuzz_${_stem} PROPERTIES COST 1000)
    list(APPEND _skyreach_san_names fuzz_${_stem})
  endforeach()

  # tests/cpp/tsan/*.cpp. The code they only call from one thread (the controllers' step(), in
  # tests/cpp/tsan/uninstrumented/*.cpp) is built without TSan: only the code that two threads share
  # needs the instrumentation, and instrumented steps cost ~20x.
  file(GLOB _skyreach_tsan_plain CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tsan/uninstrumented/*.cpp")
  add_library(skyreach_tsan_uninstrumented STATIC EXCLUDE_FROM_ALL ${_skyreach_tsan_plain})
  target_link_libraries(skyreach_tsan_uninstrumented PUBLIC skyreach::core skyreach_fixed_laws)
  target_include_directories(skyreach_tsan_uninstrumented PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  set_target_properties(skyreach_tsan_uninstrumented PROPERTIES CXX_EXTENSIONS OFF)
  foreach(_src IN LISTS _skyreach_tsan_tests)
    get_filename_component(_stem "${_src}" NAME_WLE)
    _skyreach_add_san_test(tsan_${_stem} "${_src}" "${_skyreach_tsan_compile}" "${SKYREACH_TSAN_FLAGS}"
      "${_skyreach_tsan_env}")
    target_link_libraries(tsan_${_stem} PRIVATE skyreach_tsan_uninstrumented skyreach_sim skyreach_fixed_laws)
    set_tests_properties(tsan_${_stem} PROPERTIES COST 1000)
    list(APPEND _skyreach_san_names tsan_${_stem})
  endforeach()
endif()

# tests/cpp/test_*.cpp
file(GLOB _skyreach_unit_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
list(SORT _skyreach_unit_tests)
foreach(_src IN LISTS _skyreach_unit_tests)
  get_filename_component(_stem "${_src}" NAME_WLE)
  if(SKYREACH_SANITIZE)
    file(STRINGS "${_src}" _marked REGEX "^${_skyreach_sanitize_marker}([ \t\r].*)?$")
    if(_marked)
      # The same checks, once, under ASan + UBSan with asserts on: the plain build would only repeat them.
      _skyreach_add_san_test(san_${_stem} "${_src}" "${_skyreach_san_compile}" "${SKYREACH_SANITIZE_FLAGS}"
        "${_skyreach_san_env}")
      target_link_libraries(san_${_stem} PRIVATE skyreach_san_laws)
      list(APPEND _skyreach_san_names san_${_stem})
      continue()
    endif()
  endif()
  _skyreach_add_cpp_test(${_stem} "${_src}" OPTIONS ${_skyreach_test_warnings} ${SKYREACH_TEST_OPTIMIZATION})
  # The simulator's closed loop is compiled once, in skyreach_sim, and the controllers' configure()
  # in it and in skyreach_fixed_laws (top-level CMakeLists.txt, compiled_laws.hpp).
  target_link_libraries(${_stem} PRIVATE skyreach_sim skyreach_fixed_laws)
endforeach()

# tests/cpp/noexcept/*.cpp
file(GLOB _skyreach_noexcept_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/noexcept/*.cpp")
list(SORT _skyreach_noexcept_tests)
if(NOT SKYREACH_SANITIZE)  # with it, fuzz_step and skyreach_san_laws carry this proof (below)
  foreach(_src IN LISTS _skyreach_noexcept_tests)
    get_filename_component(_stem "${_src}" NAME_WLE)
    _skyreach_add_cpp_test(noexcept_${_stem} "${_src}" OPTIONS ${_skyreach_noexcept_flags})
  endforeach()
endif()

list(LENGTH _skyreach_unit_tests _n_unit)
list(LENGTH _skyreach_noexcept_tests _n_noexcept)
list(LENGTH _skyreach_alloc_tests _n_alloc)
message(STATUS
  "skyreach tests: ${_n_unit} test_*.cpp, ${_n_noexcept} noexcept/*.cpp, ${_n_alloc} alloc/*.cpp (x2 variants)")
if(SKYREACH_SANITIZE)
  string(REPLACE ";" " " _skyreach_san_list "${_skyreach_san_names}")
  message(STATUS "skyreach sanitizer tests: ${_skyreach_san_list}")
endif()
