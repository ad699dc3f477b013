// Issue 10, item 1: the robust adaptation options of ControllerConfig, for float and double, a
// diagonal (SDOF) and a full (3-DOF) adaptation gain.
//
//  A. Projection (box, ellipsoid) keeps a-hat inside the configured set after every step of an
//     adversarial stream: random gap and geophone samples up to the plausible ranges' scale,
//     random engage/disengage, no output clamp (so the update runs on every engaged sample), with
//     the paper's gains, which overshoot the set by orders of magnitude per step.
//     The smooth operator scales the outward step by 1 - f in the boundary layer, exactly.
//  B. In the interior (a set far larger than any a-hat reached) the law is the plain one, bit for
//     bit: outputs, statuses and estimates.
//  C. Dead-zone: the gradient is exactly Y^T dz(sigma), a-hat does not move while |sigma| <=
//     dead_zone, and the update goes continuously to 0 as |sigma| comes down to the threshold.
//  D. Leakage with a zero regressor: sigma-modification takes a-hat - a0 to 0 as exp(-rate t), at
//     the controller and at the update; e-modification as exp(-rate integral |sigma| dt).
//  E. The friction signal with a boundary layer is sat(d'/phi).
//  F. Every new configuration error names its field.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <type_traits>
#include <vector>
#include <algorithm>

#include <Eigen/Core>

#include <skyreach/controller.hpp>

#include "check.hpp"
#include "controller_fixtures.hpp"

using namespace skyreach;
using skyreach_test::make_config;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Plausible paper-rig ranges for a = [k, c, m, f] per DOF, block by block (diagonal layout).
template <int N, int R, int P>
void paper_box(ControllerConfig<N, R, P>& c, Eigen::Index n) {
  const Eigen::Index p = c.initial_estimates.size();
  Eigen::VectorXd lo(p), hi(p), a0(p), r(p), init(p);
  const double blo[4] = {0.0, 0.0, 0.1, 0.0}, bhi[4] = {2e4, 50.0, 10.0, 0.05};
  const double nominal[4] = {5685.0, 4.5, 1.0, 0.004}, radius[4] = {1.5e4, 40.0, 5.0, 0.04};
  for (Eigen::Index j = 0; j < p; ++j) {
    const Eigen::Index b = j / n;
    lo(j) = blo[b];
    hi(j) = bhi[b];
    a0(j) = nominal[b];
    r(j) = radius[b];
    init(j) = 0.5 * (lo(j) + hi(j)) * 0.3 + 0.7 * a0(j);
  }
  c.projection_min = lo;
  c.projection_max = hi;
  c.nominal_estimates = a0;
  c.projection_radius = r;
  c.initial_estimates = init;
}

template <typename Ctl>
typename Ctl::DofVec vec(Eigen::Index n, double v) {
  typename Ctl::DofVec x;
  fit_size(x, n, 1);
  x.setConstant(static_cast<typename Ctl::DofVec::Scalar>(v));
  return x;
}

// A. a-hat stays in the set under an adversarial stream.
template <typename Ctl, typename Cfg>
void projection_holds(const char* name, Cfg cfg, Projection proj) {
  using Scalar = typename Ctl::DofVec::Scalar;
  const Eigen::Index n = cfg.target_frequency_hz.size();
  paper_box(cfg, n);
  cfg.projection = proj;
  cfg.output_min.setConstant(-kInf);
  cfg.output_max.setConstant(kInf);
  Ctl ctl;
  const ConfigStatus s = ctl.configure(cfg);
  if (!CHECK(s.ok())) {
    std::printf("%s: %s: %s\n", name, s.field, s.message);
    return;
  }
  const auto& law = ctl.adaptation_law();
  const Eigen::Index p = ctl.parameters();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  typename Ctl::DofVec d = vec<Ctl>(n, 0.0), g = vec<Ctl>(n, 0.0);
  ctl.engage();
  long outside = 0, updates = 0, boundary = 0;
  double level_max = 0.0;
  for (long k = 0; k < 200000; ++k) {
    // Segments of 500 samples: large or small amplitude, a fixed sign pattern or noise; every
    // 7919th sample toggles engagement.
    const long seg = k / 500;
    const double amp = (seg % 3 == 0) ? 1.0 : (seg % 3 == 1 ? 1e-3 : 1e-6);
    for (Eigen::Index i = 0; i < n; ++i) {
      const bool fixed_sign = seg % 2 == 0;
      d(i) = static_cast<Scalar>(amp * 5e-4 * (fixed_sign ? (seg % 4 == 0 ? 1.0 : -1.0) : uni(rng)));
      g(i) = static_cast<Scalar>(amp * 0.5 * (fixed_sign ? (seg % 8 < 4 ? -1.0 : 1.0) : uni(rng)));
    }
    if (k % 7919 == 7918) {
      if (ctl.engaged())
        ctl.disengage();
      else
        ctl.engage();
    }
    const auto before = ctl.estimates();
    ctl.step(d, g);
    const auto& a = ctl.estimates();
    if (a != before) ++updates;
    bool in = a.allFinite();
    if (proj == Projection::Box) {
      for (Eigen::Index j = 0; j < p; ++j) {
        in &= a(j) >= law.box_min()(j) && a(j) <= law.box_max()(j);
        in &= static_cast<double>(a(j)) >= cfg.projection_min(j) && static_cast<double>(a(j)) <= cfg.projection_max(j);
        const double half = 0.5 * (cfg.projection_max(j) - cfg.projection_min(j));
        const double e = (static_cast<double>(a(j)) - 0.5 * (cfg.projection_max(j) + cfg.projection_min(j))) / half;
        level_max = std::max(level_max, e * e);
        if (e * e > 0.999) ++boundary;
      }
    } else {
      const Scalar q = law.ellipsoid_level(a);
      in &= q <= Scalar(1);
      double qd = 0.0;  // the same level in double: within rounding of q
      for (Eigen::Index j = 0; j < p; ++j) {
        const double e = (static_cast<double>(a(j)) - cfg.nominal_estimates(j)) / cfg.projection_radius(j);
        qd += e * e;
      }
      in &= qd <= 1.0 + 64.0 * static_cast<double>(p) * std::numeric_limits<Scalar>::epsilon();
      level_max = std::max(level_max, qd);
      if (qd > 0.999) ++boundary;
    }
    if (!in) ++outside;
  }
  std::printf("%-40s %s: %ld updates, %ld samples on the boundary, max level %.6f, %ld outside\n", name,
              to_string(proj), updates, boundary, level_max, outside);
  CHECK_EQ(outside, 0L);
  CHECK(updates > 20000);  // a-hat moved (it sits on the surface, where a clamped step leaves it, most of the run)
  CHECK(boundary > 1000);  // the stream really drove a-hat onto the set's surface
  CHECK(ctl.output().allFinite());
}

// A'. The smooth operator itself in the boundary layer (Gamma = T P = I): the outward part of the
// step scaled by 1 - f, f = ((1 + eps) q - 1)/eps; an inward step unchanged.
template <typename Scalar>
void boundary_layer(const char* name) {
  using V = Eigen::Matrix<Scalar, 4, 1>;
  const Eigen::Vector4d init(0.97, 0.0, 0.0, 0.0), lo(-1, -1, -1, -1), hi(1, 1, 1, 1), zero(0, 0, 0, 0);
  const Eigen::Vector4d radius(1, 1, 1, 1);
  const double f = (1.1 * 0.97 * 0.97 - 1.0) / 0.1;  // 0.3499: inside the layer
  const double tol = 4.0 * std::numeric_limits<Scalar>::epsilon();
  for (Projection proj : {Projection::Box, Projection::Ellipsoid}) {
    for (double sign : {1.0, -1.0}) {  // grad < 0 in a(0): an outward step of +1e-3; > 0: inward
      GradientAdaptation<Scalar, 4> a;
      CHECK(a.configure(Eigen::Matrix4d::Identity(), init, 1.0).ok());
      RobustAdaptationConfig<4> r;
      r.projection = proj;
      r.projection_min = &lo;
      r.projection_max = &hi;
      r.projection_radius = &radius;
      r.nominal_estimates = &zero;
      r.projection_tolerance = 0.1;
      CHECK(a.configure_robust(r, 1.0).ok());
      V grad(static_cast<Scalar>(-sign * 1e-3), static_cast<Scalar>(-1e-3), Scalar(0), Scalar(0));
      CHECK(a.update(grad));
      const double step0 = static_cast<double>(a.estimates()(0)) - 0.97, step1 = static_cast<double>(a.estimates()(1));
      const double expect0 = sign > 0 ? 1e-3 * (1.0 - f) : -1e-3;
      CHECK_NEAR(step0, expect0, tol);
      CHECK_NEAR(step1, 1e-3, tol);  // tangential: untouched (box: a(1) is interior; ellipsoid: g(1) = 0)
      std::printf("%-40s %s boundary layer, %s step: a(0) moved %.6g (expected %.6g)\n", name, to_string(proj),
                  sign > 0 ? "outward" : "inward", step0, expect0);
    }
  }
}

// B. Interior: bit for bit the plain law.
template <typename Ctl, typename Cfg>
void interior_is_plain(const char* name, const Cfg& plain) {
  const Eigen::Index n = plain.target_frequency_hz.size();
  const Eigen::Index p = plain.initial_estimates.size();
  for (Projection proj : {Projection::Box, Projection::Ellipsoid}) {
    Cfg robust = plain;
    robust.projection = proj;
    robust.projection_min = Eigen::VectorXd::Constant(p, -1e30);
    robust.projection_max = Eigen::VectorXd::Constant(p, 1e30);
    robust.projection_radius = Eigen::VectorXd::Constant(p, 1e30);
    robust.nominal_estimates = Eigen::VectorXd::Zero(p);
    Ctl a, b;
    if (!CHECK(a.configure(plain).ok()) || !CHECK(b.configure(robust).ok())) return;
    const skyreach_test::InputStream in(120000, n, plain.sample_rate_hz);
    typename Ctl::DofVec d = vec<Ctl>(n, 0.0), g = vec<Ctl>(n, 0.0);
    using Scalar = typename Ctl::DofVec::Scalar;
    long differ = 0, moved = 0;
    for (Eigen::Index k = 0; k < in.d.rows(); ++k) {
      for (Eigen::Index i = 0; i < n; ++i) {
        d(i) = static_cast<Scalar>(in.d(k, i));
        g(i) = static_cast<Scalar>(in.g(k, i));
      }
      if (k == 1000) {
        a.engage();
        b.engage();
      }
      const StepStatus sa = a.step(d, g), sb = b.step(d, g);
      if (sa != sb || a.output() != b.output() || a.estimates() != b.estimates()) ++differ;
      if (a.estimates() != a.adaptation_law().initial_estimates()) ++moved;
    }
    std::printf("%-40s interior %s: %ld of %ld samples differ\n", name, to_string(proj), differ,
                static_cast<long>(in.d.rows()));
    CHECK_EQ(differ, 0L);
    CHECK(moved > 100000);
  }
}

// C. Dead-zone.
template <typename Ctl, typename Cfg>
void dead_zone(const char* name, Cfg cfg) {
  using Scalar = typename Ctl::DofVec::Scalar;
  const Eigen::Index n = cfg.target_frequency_hz.size();
  // The threshold: the stream's median |sigma| (so it is crossed often), from a plain run.
  const skyreach_test::InputStream in(60000, n, cfg.sample_rate_hz);
  typename Ctl::DofVec d = vec<Ctl>(n, 0.0), g = vec<Ctl>(n, 0.0);
  auto feed = [&](Ctl& c, Eigen::Index k) {
    for (Eigen::Index i = 0; i < n; ++i) {
      d(i) = static_cast<Scalar>(in.d(k, i));
      g(i) = static_cast<Scalar>(in.g(k, i));
    }
    if (k == 1000) c.engage();
    return c.step(d, g);
  };
  cfg.output_min.setConstant(-kInf);
  cfg.output_max.setConstant(kInf);
  double threshold = 0.0;
  {
    Ctl plain;
    if (!CHECK(plain.configure(cfg).ok())) return;
    std::vector<double> mags;
    for (Eigen::Index k = 0; k < in.d.rows(); ++k)
      if (feed(plain, k) == StepStatus::Ok) mags.push_back(std::abs(static_cast<double>(plain.sigma()(0))));
    std::nth_element(mags.begin(), mags.begin() + static_cast<long>(mags.size() / 2), mags.end());
    threshold = mags[mags.size() / 2];
  }
  cfg.dead_zone = threshold;
  Ctl ctl;
  if (!CHECK(ctl.configure(cfg).ok())) return;
  const Scalar dz = static_cast<Scalar>(threshold);
  const double T = 1.0 / cfg.sample_rate_hz;
  const double eps = std::numeric_limits<Scalar>::epsilon();
  long inside = 0, inside_moved = 0, wrong = 0, near = 0, near_too_big = 0, outside = 0;
  for (Eigen::Index k = 0; k < in.d.rows(); ++k) {
    const auto before = ctl.estimates();
    if (feed(ctl, k) != StepStatus::Ok) continue;
    const double s = static_cast<double>(ctl.sigma()(0));
    const auto& y = ctl.regressor_signals();
    // dz in the controller's precision, as the law forms it: 0 inside, s -/+ threshold outside.
    const Scalar ss = static_cast<Scalar>(s);
    const double sdz = static_cast<double>(ss - std::min(std::max(ss, -dz), dz));
    const double Y[4] = {static_cast<double>(y.displacement(0)), static_cast<double>(y.relative_velocity(0)),
                         static_cast<double>(y.mass_signal(0)), static_cast<double>(y.friction_signal(0))};
    bool step_small = true;  // |step| <= T P |Y| (|s| - threshold) just outside the zone, up to a-hat's rounding
    for (int j = 0; j < 4; ++j) {
      const double expect = -T * cfg.P(j, j) * Y[j] * sdz;
      const double got = static_cast<double>(ctl.estimates()(j)) - static_cast<double>(before(j));
      const double tol = 8.0 * eps * (std::abs(static_cast<double>(before(j))) + std::abs(expect)) + 1e-300;
      if (!(std::abs(got - expect) <= tol)) ++wrong;
      step_small &= std::abs(got) <= T * cfg.P(j, j) * std::abs(Y[j]) * 0.01 * threshold * (1.0 + 1e-3) +
                                         4.0 * eps * std::abs(static_cast<double>(before(j)));
    }
    if (std::abs(s) <= threshold) {
      ++inside;
      if (ctl.estimates() != before) ++inside_moved;
    } else {
      ++outside;
      if (std::abs(s) <= 1.01 * threshold) {
        ++near;
        if (!step_small) ++near_too_big;
      }
    }
  }
  std::printf("%-40s dead-zone %.3g m/s: %ld samples inside (%ld moved), %ld outside, %ld just outside (%ld too "
              "large a step), %ld wrong updates\n",
              name, threshold, inside, inside_moved, outside, near, near_too_big, wrong);
  CHECK(inside > 10000);
  CHECK(outside > 10000);
  CHECK(near > 100);
  CHECK_EQ(inside_moved, 0L);
  CHECK_EQ(near_too_big, 0L);
  CHECK_EQ(wrong, 0L);
}

// D. Leakage with a zero regressor (d = 0 and geophone = 0: sigma = 0 and Y = 0), at the
// controller: a-hat - a0 = exp(-rate t) (a-hat(0) - a0).
template <typename Ctl, typename Cfg>
void sigma_leakage(const char* name, Cfg cfg) {
  using Scalar = typename Ctl::DofVec::Scalar;
  const Eigen::Index n = cfg.target_frequency_hz.size();
  const Eigen::Index p = cfg.initial_estimates.size();
  paper_box(cfg, n);
  cfg.initial_estimates = 2.0 * cfg.nominal_estimates + Eigen::VectorXd::Constant(p, 1.0);
  cfg.leakage = Leakage::Sigma;
  cfg.leakage_rate = 2.0;  // 1/s
  Ctl ctl;
  if (!CHECK(ctl.configure(cfg).ok())) return;
  const typename Ctl::DofVec z = vec<Ctl>(n, 0.0);
  ctl.engage();
  const long steps = 10000;  // 1 s: e^-2
  long ok = 0;
  for (long k = 0; k < steps; ++k) ok += ctl.step(z, z) == StepStatus::Ok;
  CHECK_EQ(ok, steps);
  const double decay = std::exp(-cfg.leakage_rate * static_cast<double>(steps) / cfg.sample_rate_hz);
  double worst = 0.0;
  for (Eigen::Index j = 0; j < p; ++j) {
    const double expect = decay * (cfg.initial_estimates(j) - cfg.nominal_estimates(j));
    const double got = static_cast<double>(ctl.estimates()(j)) - cfg.nominal_estimates(j);
    worst = std::max(worst, std::abs(got - expect) / std::abs(expect));
  }
  // Rounding of 10^4 steps (a relative 1e-12 in double; float: ~steps x eps plus the bias of
  // a float 1 - exp(-T rate), 2e-4 x its 6e-8 relative error, over 2 = rate t: ~1e-3).
  const double tol = std::is_same<Scalar, double>::value ? 1e-9 : 5e-3;
  std::printf("%-40s sigma-modification: a-hat - a0 after 1 s / (e^-2 (a-hat(0) - a0)) - 1 = %.3g\n", name, worst);
  CHECK(worst <= tol);
  CHECK(ctl.sigma().norm() == 0);
}

// The update itself: sigma- and e-modification with grad = 0.
template <typename Scalar>
void leakage_update(const char* name) {
  const double fs = 10000.0;
  for (Leakage l : {Leakage::Sigma, Leakage::E}) {
    GradientAdaptation<Scalar, 4> a;
    Eigen::Vector4d init(3.0, -2.0, 1.5, 0.25), a0(1.0, 1.0, -1.0, 0.0);
    CHECK(a.configure(Eigen::Vector4d(1e14, 1e10, 3e8, 1e3).asDiagonal().toDenseMatrix(), init, fs).ok());
    RobustAdaptationConfig<4> r;
    r.leakage = l;
    r.leakage_rate = l == Leakage::Sigma ? 3.0 : 50.0;  // 1/s, or 1/m with |sigma| ~ 0.01-0.05 m/s
    r.nominal_estimates = &a0;
    CHECK(a.configure_robust(r, fs).ok());
    double exponent = 0.0;
    long refused = 0;
    for (long k = 0; k < 20000; ++k) {
      const double sigma = 0.03 + 0.02 * std::sin(1e-3 * static_cast<double>(k));
      const double rate =
          l == Leakage::Sigma ? r.leakage_rate : r.leakage_rate * static_cast<double>(static_cast<Scalar>(sigma));
      exponent += rate / fs;
      refused += !a.update(Eigen::Matrix<Scalar, 4, 1>::Zero(), static_cast<Scalar>(sigma));
    }
    double worst = 0.0;
    for (int j = 0; j < 4; ++j) {
      const double expect = std::exp(-exponent) * (init(j) - a0(j));
      if (expect == 0.0) continue;
      worst = std::max(worst, std::abs((static_cast<double>(a.estimates()(j)) - a0(j)) - expect) / std::abs(expect));
    }
    std::printf("%-40s %s-modification at the update: relative error of exp(-%.3f) decay %.3g\n", name, to_string(l),
                exponent, worst);
    CHECK(exponent > 1.0);
    CHECK_EQ(refused, 0L);
    CHECK(worst <= (std::is_same<Scalar, double>::value ? 1e-9 : 1e-2));
  }
}

// E. sat(d'/phi).
template <typename Ctl, typename Cfg>
void friction_layer(const char* name, Cfg cfg) {
  using Scalar = typename Ctl::DofVec::Scalar;
  cfg.friction_boundary_layer = 2e-5;  // m/s
  Ctl ctl;
  if (!CHECK(ctl.configure(cfg).ok())) return;
  const skyreach_test::InputStream in(20000, 1, cfg.sample_rate_hz);
  typename Ctl::DofVec d = vec<Ctl>(1, 0.0), g = vec<Ctl>(1, 0.0);
  long wrong = 0, inner = 0, sat = 0;
  ctl.engage();
  for (Eigen::Index k = 0; k < in.d.rows(); ++k) {
    d(0) = static_cast<Scalar>(in.d(k, 0));
    g(0) = static_cast<Scalar>(in.g(k, 0));
    const StepStatus st = ctl.step(d, g);
    if (st != StepStatus::Ok && st != StepStatus::Saturated) continue;
    const Scalar v = ctl.regressor_signals().relative_velocity(0);
    const Scalar x = v * static_cast<Scalar>(1.0 / cfg.friction_boundary_layer);
    const Scalar expect = x > 1 ? Scalar(1) : x < -1 ? Scalar(-1) : x;
    if (ctl.regressor_signals().friction_signal(0) != expect) ++wrong;
    (std::abs(x) < 1 ? inner : sat)++;
  }
  std::printf("%-40s friction boundary layer: %ld inside, %ld saturated, %ld wrong\n", name, inner, sat, wrong);
  CHECK_EQ(wrong, 0L);
  CHECK(inner > 100);
  CHECK(sat > 100);
}

// F. Every new configuration error names its field.
template <typename Ctl, typename Cfg>
void config_errors(const char* name, const Cfg& good) {
  const Eigen::Index p = good.initial_estimates.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Cfg base = good;
  paper_box(base, good.target_frequency_hz.size());
  struct Case {
    const char* field;
    void (*edit)(Cfg&, Eigen::Index, double);
    bool resizes = false;  // a wrong size: only a Dynamic configuration can hold it
  };
  constexpr bool fixed_params = decltype(Cfg::initial_estimates)::RowsAtCompileTime != Eigen::Dynamic;
  // Each edit gets the parameter count p and x = NaN.
#define EDIT(...) [](Cfg& c, [[maybe_unused]] Eigen::Index p, [[maybe_unused]] double x) { __VA_ARGS__; }
  const Case cases[] = {
      {"projection", EDIT(c.projection = static_cast<Projection>(7))},
      {"projection_tolerance", EDIT(c.projection = Projection::Box; c.projection_tolerance = 0.0)},
      {"projection_tolerance", EDIT(c.projection = Projection::Ellipsoid; c.projection_tolerance = x)},
      {"projection_min", EDIT(c.projection = Projection::Box; c.projection_min = Eigen::VectorXd::Zero(p + 1)), true},
      {"projection_min", EDIT(c.projection = Projection::Box; c.projection_min(0) = x)},
      {"projection_min", EDIT(c.projection = Projection::Box; c.projection_min(1) = 1.1 * c.initial_estimates(1))},
      {"projection_max", EDIT(c.projection = Projection::Box; c.projection_max(2) = 0.9 * c.initial_estimates(2))},
      {"projection_max", EDIT(c.projection = Projection::Box; c.projection_max(3) = c.projection_min(3))},
      {"projection_max", EDIT(c.projection = Projection::Box; c.projection_max(0) = kInf)},
      {"projection_radius", EDIT(c.projection = Projection::Ellipsoid; c.projection_radius(1) = 0.0)},
      {"projection_radius",
       EDIT(c.projection = Projection::Ellipsoid; c.projection_radius = Eigen::VectorXd::Ones(p - 1)), true},
      {"projection_radius", EDIT(c.projection = Projection::Ellipsoid; c.projection_radius *= 0.01)},  // a-hat(0) out
      {"nominal_estimates", EDIT(c.projection = Projection::Ellipsoid; c.nominal_estimates(0) = x)},
      {"nominal_estimates",
       EDIT(c.leakage = Leakage::Sigma; c.leakage_rate = 1.0; c.nominal_estimates = Eigen::VectorXd::Zero(p + 2)),
       true},
      {"leakage", EDIT(c.leakage = static_cast<Leakage>(9); c.leakage_rate = 1.0)},
      {"leakage_rate", EDIT(c.leakage = Leakage::Sigma; c.leakage_rate = 0.0)},
      {"leakage_rate", EDIT(c.leakage = Leakage::E; c.leakage_rate = -1.0)},
      {"leakage_rate", EDIT(c.leakage_rate = x)},
      {"dead_zone", EDIT(c.dead_zone = -1e-6)},
      {"dead_zone", EDIT(c.dead_zone = x)},
      {"friction_boundary_layer", EDIT(c.friction_boundary_layer = -1e-5)},
      {"friction_boundary_layer", EDIT(c.friction_boundary_layer = kInf)},
  };
#undef EDIT
  long named = 0, total = 0;
  for (const Case& cs : cases) {
    if (cs.resizes && fixed_params) continue;
    Cfg c = base;
    cs.edit(c, p, nan);
    Ctl ctl;
    const ConfigStatus s = ctl.configure(c);
    ++total;
    const bool ok = !s.ok() && std::strcmp(s.field, cs.field) == 0 && std::strlen(s.message) > 10;
    if (ok)
      ++named;
    else
      std::printf("%s: expected an error naming %s, got %s: %s\n", name, cs.field, s.ok() ? "ok" : s.field, s.message);
    CHECK(ok);
    CHECK(!ctl.configured());
  }
  // The valid robust configurations are accepted.
  for (Projection proj : {Projection::None, Projection::Box, Projection::Ellipsoid}) {
    Cfg c = base;
    c.projection = proj;
    c.leakage = Leakage::E;
    c.leakage_rate = 10.0;
    c.dead_zone = 1e-7;
    c.friction_boundary_layer = 1e-5;
    Ctl ctl;
    CHECK(ctl.configure(c).ok());
  }
  // Float only: a bound beyond float's range is refused by name.
  if (std::is_same<typename Ctl::DofVec::Scalar, float>::value) {
    Cfg c = base;
    c.projection = Projection::Box;
    c.projection_max(0) = 1e39;
    Ctl ctl;
    const ConfigStatus s = ctl.configure(c);
    CHECK(!s.ok() && std::strcmp(s.field, "projection_max") == 0);
  }
  std::printf("%-40s %ld of %ld bad robust settings refused naming their field\n", name, named, total);
}

}  // namespace

int main() {
  constexpr int p3 = parameter_count(3, Structure::Diagonal, Structure::Diagonal, Structure::Diagonal, true);
  using Sd = Controller<double, 1, 1, 4>;
  using Sf = Controller<float, 1, 1, 4>;
  using Fd = Controller<double, Dynamic, Dynamic, Dynamic>;
  using Ff = Controller<float, Dynamic, Dynamic, Dynamic>;
  const auto sdof = make_config<1, 1, 4>(1, 1, Structure::Diagonal, false);
  const auto full3 = make_config<Dynamic, Dynamic, Dynamic>(3, 3, Structure::Diagonal, true);
  static_assert(p3 == 12, "3-DOF diagonal with friction");
  for (Projection proj : {Projection::Box, Projection::Ellipsoid}) {
    projection_holds<Sd>("SDOF double", sdof, proj);
    projection_holds<Sf>("SDOF float", sdof, proj);
    projection_holds<Fd>("3-DOF full P double", full3, proj);
    projection_holds<Ff>("3-DOF full P float", full3, proj);
  }
  boundary_layer<double>("update double");
  boundary_layer<float>("update float");
  interior_is_plain<Sd>("SDOF double", sdof);
  interior_is_plain<Sf>("SDOF float", sdof);
  interior_is_plain<Fd>("3-DOF full P double", full3);
  interior_is_plain<Ff>("3-DOF full P float", full3);
  dead_zone<Sd>("SDOF double", sdof);
  dead_zone<Sf>("SDOF float", sdof);
  sigma_leakage<Sd>("SDOF double", sdof);
  sigma_leakage<Sf>("SDOF float", sdof);
  sigma_leakage<Fd>("3-DOF full P double", full3);
  sigma_leakage<Ff>("3-DOF full P float", full3);
  leakage_update<double>("update double");
  leakage_update<float>("update float");
  friction_layer<Sd>("SDOF double", sdof);
  friction_layer<Sf>("SDOF float", sdof);
  config_errors<Sd>("SDOF double", sdof);
  config_errors<Sf>("SDOF float", sdof);
  config_errors<Fd>("3-DOF full P double", full3);
  config_errors<Ff>("3-DOF full P float", full3);
  return skyreach_test::check_summary("test_robust_adaptation");
}
