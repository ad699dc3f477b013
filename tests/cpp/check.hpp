// Tiny self-contained assertion harness for the skyreach C++ tests.
//
//   #include "check.hpp"
//
//   int main() {
//     CHECK(x > 0);
//     CHECK_EQ(n, 3);
//     CHECK_NEAR(y, 1.0, 1e-12);    // |a - b| <= tol
//     CHECK_REL(z, 2.0, 1e-9);      // |a - b| <= rel * max(|a|, |b|)
//     return check_summary("test_name");
//   }
//
// A failed check prints file:line, the expression and the values to stderr
// and is counted; the test keeps running. check_summary() prints
// "<name>: N checks, M failed" and returns the process exit status (0 when
// nothing failed, 1 otherwise). Every CHECK_* evaluates each argument exactly
// once and yields a bool (true when the check passed), so it can guard later
// code: `if (!CHECK(p != nullptr)) return check_summary("x");`.
//
// Works with -fno-exceptions -fno-rtti. May be included in any number of
// translation units of the same executable (the counters are inline variables).
#ifndef SKYREACH_TESTS_CHECK_HPP
#define SKYREACH_TESTS_CHECK_HPP

#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>

namespace skyreach_test {

inline long g_checks = 0;
inline long g_failures = 0;

namespace detail {

template <typename T, typename = void>
struct is_streamable : std::false_type {};
template <typename T>
struct is_streamable<T, std::void_t<decltype(std::declval<std::ostream&>() << std::declval<const T&>())>>
    : std::true_type {};

template <typename T>
std::string to_string(const T& value) {
  if constexpr (std::is_same_v<T, bool>) {
    return value ? "true" : "false";
  } else if constexpr (std::is_floating_point_v<T>) {
    std::ostringstream os;
    os << std::setprecision(std::numeric_limits<T>::max_digits10) << value;
    return os.str();
  } else if constexpr (std::is_same_v<T, char> || std::is_same_v<T, signed char> || std::is_same_v<T, unsigned char>) {
    std::ostringstream os;
    os << static_cast<int>(value);
    return os.str();
  } else if constexpr (std::is_enum_v<T>) {
    std::ostringstream os;
    os << static_cast<long long>(static_cast<std::underlying_type_t<T>>(value));
    return os.str();
  } else if constexpr (is_streamable<T>::value) {
    std::ostringstream os;
    os << value;
    return os.str();
  } else {
    return "<unprintable>";
  }
}

inline bool pass() {
  ++g_checks;
  return true;
}

// Only the failure path builds strings, so a passing CHECK never allocates
// (checks can be used inside a skyreach_test::AllocationGuard region).
inline bool fail(const char* file, int line, const std::string& what) {
  ++g_checks;
  ++g_failures;
  std::cerr << file << ":" << line << ": CHECK FAILED: " << what << std::endl;
  return false;
}

inline bool check(bool ok, const char* expr, const char* file, int line) {
  return ok ? pass() : fail(file, line, expr);
}

// a == b, but integers of mixed signedness are compared by value (like C++20's
// std::cmp_equal) instead of triggering -Wsign-compare: CHECK_EQ(v.size(), 3).
template <typename A, typename B>
bool equal(const A& a, const B& b) {
  if constexpr (std::is_integral_v<A> && std::is_integral_v<B> && !std::is_same_v<A, bool> &&
                !std::is_same_v<B, bool> && (std::is_signed_v<A> != std::is_signed_v<B>)) {
    if constexpr (std::is_signed_v<A>) {
      return a >= 0 && static_cast<std::make_unsigned_t<A>>(a) == b;
    } else {
      return b >= 0 && a == static_cast<std::make_unsigned_t<B>>(b);
    }
  } else {
    return static_cast<bool>(a == b);
  }
}

template <typename A, typename B>
bool check_eq(const A& a, const B& b, const char* ea, const char* eb, const char* file, int line) {
  if (equal(a, b)) return pass();
  return fail(file, line, std::string(ea) + " == " + eb + "  (" + to_string(a) + " vs " + to_string(b) + ")");
}

inline bool check_near(double a, double b, double tol, const char* ea, const char* eb, const char* file, int line) {
  const double diff = std::fabs(a - b);
  if (diff <= tol) return pass();  // false for NaN
  return fail(file, line,
              std::string("|") + ea + " - " + eb + "| <= " + to_string(tol) + "  (" + to_string(a) + " vs " +
                  to_string(b) + ", |diff| = " + to_string(diff) + ")");
}

inline bool check_rel(double a, double b, double rel, const char* ea, const char* eb, const char* file, int line) {
  const double diff = std::fabs(a - b);
  const double scale = std::fmax(std::fabs(a), std::fabs(b));
  if (a == b || diff <= rel * scale) return pass();  // a == b also covers equal infinities
  const double actual_rel = scale > 0 ? diff / scale : diff;
  return fail(file, line,
              std::string(ea) + " ~= " + eb + " (rel " + to_string(rel) + ")  (" + to_string(a) + " vs " +
                  to_string(b) + ", rel diff = " + to_string(actual_rel) + ")");
}

}  // namespace detail

/// Prints "<name>: N checks, M failed" and returns the exit status for main().
inline int check_summary(const char* name) {
  std::cout << name << ": " << g_checks << " checks, " << g_failures << " failed" << std::endl;
  if (g_checks == 0) {
    std::cout << name << ": no checks were executed; treating as failure" << std::endl;
    return 1;
  }
  return g_failures == 0 ? 0 : 1;
}

}  // namespace skyreach_test

using skyreach_test::check_summary;

#define CHECK(cond) ::skyreach_test::detail::check(static_cast<bool>(cond), #cond, __FILE__, __LINE__)
#define CHECK_EQ(a, b) ::skyreach_test::detail::check_eq((a), (b), #a, #b, __FILE__, __LINE__)
#define CHECK_NEAR(a, b, tol)                                                                                       \
  ::skyreach_test::detail::check_near(static_cast<double>(a), static_cast<double>(b), static_cast<double>(tol), #a, \
                                      #b, __FILE__, __LINE__)
#define CHECK_REL(a, b, rel)                                                                                           \
  ::skyreach_test::detail::check_rel(static_cast<double>(a), static_cast<double>(b), static_cast<double>(rel), #a, #b, \
                                     __FILE__, __LINE__)

#endif  // SKYREACH_TESTS_CHECK_HPP
