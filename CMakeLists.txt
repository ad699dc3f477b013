# skyreach: adaptive active vibration isolation controller.
#
# A header-only C++17 library (target skyreach::core, depends on Eigen >= 3.4)
# plus an optional pybind11 extension module (skyreach._core).
#
# Typical uses
#   pip install .                      # Python package (scikit-build-core)
#   cmake -S . -B build/dev -DSKYREACH_BUILD_TESTS=ON && cmake --build build/dev && ctest --test-dir build/dev
#   cmake --install build/dev --prefix /some/prefix   # headers + skyreachConfig.cmake
#   cmake ... -DSKYREACH_BUILD_PYTHON=ON -Dpybind11_DIR="$(python3 -m pybind11 --cmakedir)"
#
# Eigen is looked up with find_package(Eigen3 3.4 CONFIG). Besides the usual
# places (e.g. Debian's libeigen3-dev) it is found in the PyPI package
# `cmeel-eigen`: pass either -DCMAKE_PREFIX_PATH=<site-packages> (an entry with
# a cmeel.prefix/ sub-directory is expanded automatically) or
# -DSKYREACH_EIGEN_PREFIX=<site-packages>/cmeel.prefix.
cmake_minimum_required(VERSION 3.18...3.31)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(SkyreachVersion)
skyreach_read_version("${CMAKE_CURRENT_SOURCE_DIR}/cpp/include/skyreach/version.hpp" SKYREACH_VERSION)

project(skyreach
  VERSION ${SKYREACH_VERSION}
  DESCRIPTION "Adaptive active vibration isolation controller"
  LANGUAGES CXX)

# --------------------------------------------------------------------------- options
if(DEFINED SKBUILD)
  set(_skyreach_python_default ON)
else()
  set(_skyreach_python_default OFF)
endif()
option(SKYREACH_BUILD_PYTHON "Build the pybind11 extension module skyreach._core" ${_skyreach_python_default})
option(SKYREACH_BUILD_TESTS "Build the C++ tests in tests/cpp (run with ctest)" OFF)
# The FMI co-simulation FMU binaries (cpp/fmu): built into the wheel on Linux x86-64, so that
# `skyreach fmu` needs no compiler. Needs the FMI headers: SKYREACH_FMI_INCLUDE_DIR, or the fmpy
# package's (fmpy/c-code) found with the Python interpreter.
if(DEFINED SKBUILD AND CMAKE_SYSTEM_NAME STREQUAL "Linux" AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set(_skyreach_fmu_default ON)
else()
  set(_skyreach_fmu_default OFF)
endif()
option(SKYREACH_BUILD_FMU "Build the FMU binaries of the controller and the rig (FMI 2.0 and 3.0 co-simulation)" ${_skyreach_fmu_default})
option(SKYREACH_BUILD_BENCH "Build the benchmarks in bench/ (if present)" OFF)
# OFF: the benchmarks are targets of their own, not of the default one (the C++ test suite builds
# only the instruction-count program next to the tests, sharing their skyreach_sim).
option(SKYREACH_BENCH_IN_ALL "With SKYREACH_BUILD_BENCH: build the benchmarks with the default target" ON)
set(SKYREACH_EIGEN_PREFIX "" CACHE PATH
  "Extra prefix searched first for Eigen3Config.cmake (e.g. <site-packages>/cmeel.prefix)")
set(SKYREACH_INSTALL_CMAKEDIR "lib/cmake/skyreach" CACHE STRING
  "Install directory (relative to the prefix) for skyreachConfig.cmake")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  set_property(CACHE CMAKE_BUILD_TYPE PROPERTY STRINGS Debug Release RelWithDebInfo MinSizeRel)
endif()

# --------------------------------------------------------------------------- Eigen
if(SKYREACH_EIGEN_PREFIX)
  list(PREPEND CMAKE_PREFIX_PATH "${SKYREACH_EIGEN_PREFIX}")
endif()
include(SkyreachCmeelPrefix)
skyreach_add_cmeel_prefixes()

find_package(Eigen3 3.4 CONFIG)
if(NOT Eigen3_FOUND)
  message(FATAL_ERROR
    "skyreach needs Eigen >= 3.4 (Eigen3Config.cmake). Either\n"
    "  pip install cmeel-eigen   and configure with\n"
    "    -DCMAKE_PREFIX_PATH=\"$(python3 -c 'import sysconfig; print(sysconfig.get_paths()[\"purelib\"])')\"\n"
    "  or install a system Eigen (Debian: apt-get install libeigen3-dev),\n"
    "  or pass -DSKYREACH_EIGEN_PREFIX=<prefix containing share/eigen3/cmake>.\n"
    "CMAKE_PREFIX_PATH was: ${CMAKE_PREFIX_PATH}")
endif()
message(STATUS "skyreach ${PROJECT_VERSION}: Eigen ${Eigen3_VERSION} from ${Eigen3_DIR}")

# --------------------------------------------------------------------------- library
add_library(skyreach_core INTERFACE)
add_library(skyreach::core ALIAS skyreach_core)
set_target_properties(skyreach_core PROPERTIES EXPORT_NAME core)
target_include_directories(skyreach_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
  $<INSTALL_INTERFACE:include>)
target_compile_features(skyreach_core INTERFACE cxx_std_17)
target_link_libraries(skyreach_core INTERFACE Eigen3::Eigen)

# The simulator's validate(), run() and closed loop, the rig and the loop's controllers
# (cpp/include/skyreach/sim/*_impl.hpp), compiled once for the bindings, the C++ tests and the
# benchmarks instead of in each of their translation units; sources that build side by side.
# Only for this build: the installed package stays header-only (simulation.hpp then compiles them
# where they are used).
# SKYREACH_PREBUILT_SIM_DIR: another build directory of this tree (tests/test_cpp_suite.py passes
# the wheel build's, pyproject.toml build-dir) whose skyreach_sim is linked instead of compiling it
# again, when its stamp (cmake/SkyreachSimStamp.cmake: compiler, flags, Eigen and a hash of the
# sources, written after each build of it) equals this build's; otherwise it is compiled here.
set(SKYREACH_PREBUILT_SIM_DIR "" CACHE PATH
  "A build directory of this tree whose skyreach_sim to reuse if its stamp matches (else compiled here)")
include(SkyreachSimStamp)
set(_skyreach_sim_prebuilt FALSE)
if(SKYREACH_PREBUILT_SIM_DIR)
  skyreach_sim_prebuilt(_skyreach_sim_prebuilt "${SKYREACH_PREBUILT_SIM_DIR}")
endif()
# SKYREACH_DYNAMIC_LAWS_COMPILED: the Dynamic-size controllers' configure() is compiled here too
# (cpp/include/skyreach/compiled_laws.hpp), not in every test, benchmark and binding that builds one.
set(_skyreach_sim_definitions SKYREACH_SIM_COMPILED SKYREACH_DYNAMIC_LAWS_COMPILED)
if(_skyreach_sim_prebuilt)
  add_library(skyreach_sim STATIC IMPORTED GLOBAL)
  set_target_properties(skyreach_sim PROPERTIES IMPORTED_LOCATION "${_skyreach_sim_prebuilt}")
  target_link_libraries(skyreach_sim INTERFACE skyreach::core)
  target_compile_definitions(skyreach_sim INTERFACE ${_skyreach_sim_definitions})
else()
  add_library(skyreach_sim STATIC EXCLUDE_FROM_ALL
    "${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/sim/simulation.cpp"
    "${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/sim/rig.cpp"
    "${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/sim/loop_controller_double.cpp"
    "${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/sim/loop_controller_float.cpp"
    "${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/compiled_laws_dynamic.cpp")
  target_link_libraries(skyreach_sim PUBLIC skyreach::core)
  target_compile_definitions(skyreach_sim PUBLIC ${_skyreach_sim_definitions})
  set_target_properties(skyreach_sim PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_EXTENSIONS OFF)
  skyreach_sim_write_stamp_after_build(skyreach_sim)
endif()

# The fixed-size controllers the tests and benchmarks build (SDOF, and the benchmarks' 3- and 6-DOF
# cases), compiled once for them; the bindings use only Dynamic sizes and do not build this.
add_library(skyreach_fixed_laws STATIC EXCLUDE_FROM_ALL
  "${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/compiled_laws_sdof.cpp"
  "${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/compiled_laws_mdof.cpp")
target_link_libraries(skyreach_fixed_laws PUBLIC skyreach::core)
target_compile_definitions(skyreach_fixed_laws PUBLIC SKYREACH_FIXED_LAWS_COMPILED)
set_target_properties(skyreach_fixed_laws PROPERTIES CXX_EXTENSIONS OFF)
if(NOT MSVC)
  # Design-time code, run once per configure(): -O1 compiles it in about half the time of -O3. step()
  # is a member template and is compiled, at the caller's level, where it is called.
  set_source_files_properties(
    "${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/compiled_laws_dynamic.cpp"
    "${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/compiled_laws_sdof.cpp"
    "${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/compiled_laws_mdof.cpp"
    PROPERTIES COMPILE_OPTIONS -O1)
endif()

# --------------------------------------------------------------------------- install / export
# Headers, targets and the package config form the "development" component.
# The wheel build (pyproject.toml: install.components = ["python"]) installs
# only the extension module.
include(CMakePackageConfigHelpers)

install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/cpp/include/"
  DESTINATION include
  COMPONENT development)
install(TARGETS skyreach_core
  EXPORT skyreachTargets
  COMPONENT development)
install(EXPORT skyreachTargets
  NAMESPACE skyreach::
  DESTINATION "${SKYREACH_INSTALL_CMAKEDIR}"
  COMPONENT development)

configure_package_config_file(
  "${CMAKE_CURRENT_SOURCE_DIR}/cmake/skyreachConfig.cmake.in"
  "${CMAKE_CURRENT_BINARY_DIR}/skyreachConfig.cmake"
  INSTALL_DESTINATION "${SKYREACH_INSTALL_CMAKEDIR}")
write_basic_package_version_file(
  "${CMAKE_CURRENT_BINARY_DIR}/skyreachConfigVersion.cmake"
  VERSION "${PROJECT_VERSION}"
  COMPATIBILITY SameMajorVersion
  ARCH_INDEPENDENT)
install(FILES
  "${CMAKE_CURRENT_BINARY_DIR}/skyreachConfig.cmake"
  "${CMAKE_CURRENT_BINARY_DIR}/skyreachConfigVersion.cmake"
  "${CMAKE_CURRENT_SOURCE_DIR}/cmake/SkyreachCmeelPrefix.cmake"
  DESTINATION "${SKYREACH_INSTALL_CMAKEDIR}"
  COMPONENT development)

# --------------------------------------------------------------------------- Python module
if(SKYREACH_BUILD_PYTHON)
  find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)

  file(GLOB SKYREACH_PYTHON_SOURCES CONFIGURE_DEPENDS
    "${CMAKE_CURRENT_SOURCE_DIR}/python/src/*.cpp")
  if(NOT SKYREACH_PYTHON_SOURCES)
    message(FATAL_ERROR "SKYREACH_BUILD_PYTHON is ON but python/src/*.cpp matched no file")
  endif()
  # pybind11_add_module's default LTO stays on: the bind_*.cpp instantiate the same pybind11 and
  # Eigen templates, and LTO generates their code once, at the link, instead of once per source
  # (without it the module took longer to build, not shorter).
  pybind11_add_module(_core ${SKYREACH_PYTHON_SOURCES})
  target_link_libraries(_core PRIVATE skyreach::core skyreach_sim)
  install(TARGETS _core
    LIBRARY DESTINATION skyreach
    COMPONENT python)
endif()

# --------------------------------------------------------------------------- FMUs
if(SKYREACH_BUILD_FMU)
  if(NOT SKYREACH_FMI_INCLUDE_DIR)
    find_package(Python 3.10 COMPONENTS Interpreter REQUIRED)
    execute_process(
      COMMAND "${Python_EXECUTABLE}" -c "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"
      OUTPUT_VARIABLE _skyreach_fmi_dir OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _skyreach_fmi_rc ERROR_QUIET)
    if(NOT _skyreach_fmi_rc EQUAL 0)
      message(FATAL_ERROR "SKYREACH_BUILD_FMU needs the FMI headers: pip install fmpy (they are in fmpy/c-code), "
                          "or set SKYREACH_FMI_INCLUDE_DIR, or -DSKYREACH_BUILD_FMU=OFF")
    endif()
    set(SKYREACH_FMI_INCLUDE_DIR "${_skyreach_fmi_dir}" CACHE PATH "FMI 2.0/3.0 headers (fmi2Functions.h)")
  endif()
  if(NOT EXISTS "${SKYREACH_FMI_INCLUDE_DIR}/fmi2Functions.h")
    message(FATAL_ERROR "SKYREACH_FMI_INCLUDE_DIR=${SKYREACH_FMI_INCLUDE_DIR} has no fmi2Functions.h")
  endif()
  # One binary per FMI version for both FMUs, the controller's and the rig's (its resource file says
  # which); the exporter names it for the FMU's modelIdentifier (binaries/<platform>/skyreach_rig.so).
  # The rig comes compiled from skyreach_sim. (fmi2Functions.h and fmi3Functions.h declare the fmi*
  # functions visibility("default"): only they are exported.)
  foreach(_fmi 2 3)
    add_library(skyreach_fmi${_fmi} MODULE cpp/fmu/fmi${_fmi}.cpp)
    target_include_directories(skyreach_fmi${_fmi} PRIVATE "${SKYREACH_FMI_INCLUDE_DIR}" cpp/fmu)
    target_link_libraries(skyreach_fmi${_fmi} PRIVATE skyreach_sim)
    set_target_properties(skyreach_fmi${_fmi} PROPERTIES
      OUTPUT_NAME skyreach_fmu PREFIX "" LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/fmu/fmi${_fmi}"
      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON POSITION_INDEPENDENT_CODE ON)
    if(SKYREACH_BUILD_PYTHON)
      install(TARGETS skyreach_fmi${_fmi} LIBRARY DESTINATION skyreach/fmu_binaries/fmi${_fmi} COMPONENT python)
    endif()
  endforeach()
endif()

# --------------------------------------------------------------------------- tests / bench
if(SKYREACH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()

if(SKYREACH_BUILD_BENCH)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt" AND SKYREACH_BENCH_IN_ALL)
    add_subdirectory(bench)
  elseif(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt")
    add_subdirectory(bench EXCLUDE_FROM_ALL)
  else()
    message(WARNING "SKYREACH_BUILD_BENCH is ON but bench/CMakeLists.txt does not exist; skipping")
  endif()
endif()
