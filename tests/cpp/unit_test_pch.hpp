// The headers most unit tests include, precompiled once and shared by every tests/cpp/test_*.cpp
// (tests/cpp/CMakeLists.txt): parsing Eigen and the core's headers costs each test more compile
// time than many tests' own code. Only headers a test may include in any order belong here.
#pragma once

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>
#include <skyreach/sim/simulation.hpp>

#include "check.hpp"
