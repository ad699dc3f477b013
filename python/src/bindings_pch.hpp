// The headers every binding source includes, precompiled once for the module (CMakeLists.txt):
// pybind11, Eigen and the core cost each of the bind_*.cpp several seconds to parse.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <skyreach/skyreach.hpp>
#include <skyreach/sim/simulation.hpp>

#include "bind_common.hpp"
