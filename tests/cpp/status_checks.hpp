// Checks on configuration results shared by the C++ tests.
#pragma once

#include <cstdio>
#include <cstring>

#include <skyreach/status.hpp>

namespace skyreach_test {

// True when s is an error on exactly `field` with a non-trivial message; says what it got if not.
inline bool refused_on(const skyreach::ConfigStatus& s, const char* field) {
  if (s.ok() || std::strcmp(s.field, field) != 0) {
    std::fprintf(stderr, "expected an error on %s, got '%s: %s'\n", field, s.field, s.message);
    return false;
  }
  return std::strlen(s.message) > 10;
}

}  // namespace skyreach_test
