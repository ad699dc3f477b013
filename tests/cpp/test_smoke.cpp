// Smoke test of the build plumbing: the version header, Eigen, the check
// harness and the allocation counter (tests/cpp/malloc_counter.hpp).
#include <skyreach/version.hpp>

#include <Eigen/Dense>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "check.hpp"
#include "malloc_counter.hpp"

namespace {

// Stores pointers where the optimizer cannot see them, so that new/delete and
// malloc/free pairs below are not elided.
void* volatile g_sink = nullptr;

void test_version() {
  const std::string expected = std::to_string(SKYREACH_VERSION_MAJOR) + "." + std::to_string(SKYREACH_VERSION_MINOR) +
                               "." + std::to_string(SKYREACH_VERSION_PATCH);
  CHECK_EQ(std::string(SKYREACH_VERSION_STRING), expected);
  CHECK_EQ(std::string(skyreach::version), expected);
  CHECK(std::strcmp(skyreach::version, SKYREACH_VERSION_STRING) == 0);
  CHECK_EQ(skyreach::version_major, SKYREACH_VERSION_MAJOR);
  CHECK_EQ(skyreach::version_minor, SKYREACH_VERSION_MINOR);
  CHECK_EQ(skyreach::version_patch, SKYREACH_VERSION_PATCH);
}

void test_eigen() {
  CHECK(EIGEN_VERSION_AT_LEAST(3, 4, 0));
  Eigen::Matrix2d a;
  a << 4.0, 1.0, 2.0, 3.0;
  const Eigen::Vector2d b(1.0, 2.0);
  const Eigen::Vector2d x = a.partialPivLu().solve(b);
  CHECK_NEAR((a * x - b).norm(), 0.0, 1e-14);
  CHECK_REL(a.determinant(), 10.0, 1e-14);
  CHECK_NEAR(x(0), 0.1, 1e-14);
  CHECK_NEAR(x(1), 0.6, 1e-14);
}

void test_check_harness() {
  // Deliberately failing checks must be counted (and are then un-counted).
  std::cerr << "test_smoke: the next 2 CHECK FAILED lines are expected\n";
  const long failures_before = skyreach_test::g_failures;
  const bool near_ok = CHECK_NEAR(1.0, 2.0, 0.5);
  const bool rel_ok = CHECK_REL(1.0, 1.1, 1e-3);
  const long new_failures = skyreach_test::g_failures - failures_before;
  skyreach_test::g_failures = failures_before;
  CHECK(!near_ok);
  CHECK(!rel_ok);
  CHECK_EQ(new_failures, 2);
  CHECK(CHECK_REL(1e300, 1e300 * (1.0 + 1e-15), 1e-12));
  CHECK_EQ(std::vector<int>(3).size(), 3);  // mixed signedness compiles warning-free
}

void test_malloc_counter() {
  CHECK(skyreach_test::malloc_counter_hooks_libc());
  CHECK(!skyreach_test::counting());

  {
    // Fixed-size Eigen arithmetic must not allocate; neither must a passing CHECK.
    skyreach_test::AllocationGuard guard;
    Eigen::Matrix<double, 6, 6> m = Eigen::Matrix<double, 6, 6>::Identity();
    Eigen::Matrix<double, 6, 1> v = Eigen::Matrix<double, 6, 1>::Constant(2.0);
    v = m * v + v;
    CHECK_NEAR(v.sum(), 24.0, 1e-12);
    CHECK_EQ(guard.count(), 0u);
  }

  {
    skyreach_test::AllocationGuard guard;
    int* p = new int(7);
    g_sink = p;
    delete p;
    CHECK_EQ(guard.count(), 1u);

    int* arr = new int[16];
    g_sink = arr;
    delete[] arr;
    CHECK_EQ(guard.count(), 2u);

    struct alignas(64) Wide {
      double d[8];
    };
    Wide* w = new Wide();
    g_sink = w;
    CHECK((reinterpret_cast<std::uintptr_t>(w) % 64) == 0);
    delete w;
    CHECK_EQ(guard.count(), 3u);

    int* nt = new (std::nothrow) int(3);
    g_sink = nt;
    delete nt;
    CHECK_EQ(guard.count(), 4u);

    // Dynamic-size Eigen objects allocate.
    Eigen::VectorXd dyn(32);
    dyn.setZero();
    CHECK_EQ(guard.count(), 5u);

    // C allocation functions are hooked too (glibc).
    void* m = std::malloc(24);
    g_sink = m;
    m = std::realloc(m, 4096);
    g_sink = m;
    std::free(m);
    void* c = std::calloc(4, 8);
    g_sink = c;
    std::free(c);
    CHECK_EQ(guard.count(), 8u);

    // std containers go through operator new.
    std::vector<double> vec(100, 1.0);
    g_sink = vec.data();
    CHECK_EQ(guard.count(), 9u);
    CHECK_EQ(guard.stop(), 9u);
    CHECK_EQ(guard.count(), 9u);
  }
  CHECK(!skyreach_test::counting());

  // Nesting: the outer guard also sees the inner guard's allocations.
  {
    skyreach_test::AllocationGuard outer;
    auto a = std::make_unique<int>(1);
    g_sink = a.get();
    {
      skyreach_test::AllocationGuard inner;
      auto b = std::make_unique<int>(2);
      g_sink = b.get();
      CHECK_EQ(inner.count(), 1u);
    }
    CHECK_EQ(outer.count(), 2u);
  }

  // Function-style API, and nothing is counted while disarmed.
  skyreach_test::start_counting();
  CHECK(skyreach_test::counting());
  auto p = std::make_unique<double[]>(8);
  g_sink = p.get();
  CHECK_EQ(skyreach_test::stop_counting(), 1u);
  auto q = std::make_unique<double[]>(8);
  g_sink = q.get();
  CHECK_EQ(skyreach_test::allocation_count(), 0u);
  CHECK(skyreach_test::total_allocations() > 0u);
}

}  // namespace

int main() {
  test_version();
  test_eigen();
  test_check_harness();
  test_malloc_counter();
  return check_summary("test_smoke");
}
