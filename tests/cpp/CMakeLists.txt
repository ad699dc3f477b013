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
  set(_skyreach_noexcept_flags /W4 /WX /GR- /EHs-c- /D_HAS_EXCEPTIONS=0)
  set(_skyreach_debug_flags /Od /UNDEBUG)
else()
  set(_skyreach_test_warnings -Wall -Wextra -Wpedantic -Werror)
  set(_skyreach_noexcept_flags -fno-exceptions -fno-rtti -Wall -Wextra -Werror -O0)
  # Appended after CMAKE_CXX_FLAGS_<CONFIG>, so these win over -O3 -DNDEBUG.
  set(_skyreach_debug_flags -O0 -UNDEBUG)
endif()

function(_skyreach_add_cpp_test name source)
  cmake_parse_arguments(ARG "" "" "OPTIONS;DEFINITIONS" ${ARGN})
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
  add_test(NAME ${name} COMMAND ${name})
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
  _skyreach_add_cpp_test(alloc_${_stem}_debug "${_src}"
    OPTIONS ${_skyreach_test_warnings} ${_skyreach_debug_flags}
    DEFINITIONS EIGEN_RUNTIME_NO_MALLOC SKYREACH_TEST_DEBUG_VARIANT=1)
endforeach()

# tests/cpp/test_*.cpp
file(GLOB _skyreach_unit_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
list(SORT _skyreach_unit_tests)
foreach(_src IN LISTS _skyreach_unit_tests)
  get_filename_component(_stem "${_src}" NAME_WLE)
  _skyreach_add_cpp_test(${_stem} "${_src}" OPTIONS ${_skyreach_test_warnings} ${SKYREACH_TEST_OPTIMIZATION})
  # The simulator's closed loop is compiled once, in skyreach_sim, and the controllers' configure()
  # in it and in skyreach_fixed_laws (top-level CMakeLists.txt, compiled_laws.hpp).
  target_link_libraries(${_stem} PRIVATE skyreach_sim skyreach_fixed_laws)
endforeach()

# tests/cpp/noexcept/*.cpp
file(GLOB _skyreach_noexcept_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/noexcept/*.cpp")
list(SORT _skyreach_noexcept_tests)
foreach(_src IN LISTS _skyreach_noexcept_tests)
  get_filename_component(_stem "${_src}" NAME_WLE)
  _skyreach_add_cpp_test(noexcept_${_stem} "${_src}" OPTIONS ${_skyreach_noexcept_flags})
endforeach()

list(LENGTH _skyreach_unit_tests _n_unit)
list(LENGTH _skyreach_noexcept_tests _n_noexcept)
list(LENGTH _skyreach_alloc_tests _n_alloc)
message(STATUS
  "skyreach tests: ${_n_unit} test_*.cpp, ${_n_noexcept} noexcept/*.cpp, ${_n_alloc} alloc/*.cpp (x2 variants)")
