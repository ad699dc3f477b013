// Issue 8, classes 2 and 8: a controller recovers by itself from extreme finite samples, and
// subnormal inputs cost nothing extra.
//
// For both controllers (model-reaching, model-reference), double and float, fixed and Dynamic sizes,
// both fault_output modes, and every input channel (gap, geophone, base velocity):
//
//  A. Every finite value outside the plausible range (+/-1e308, DBL_MAX, 1e100, 1e38, FLT_MAX, just
//     beyond the bound), one sample or a burst of 50, behaves exactly like NaN: InputFault with the
//     safe output on every faulted sample, then the same outputs and statuses as a twin fed NaN at
//     those samples, Ok/Saturated from the first good sample on (recovery within 1 sample), no
//     non-finite value in any state.
//  B. Recovery to an undisturbed twin (fixed gain, so that the law is linear and a difference must
//     decay): within 20000 samples (2 s) of the burst |u - u_twin| <= 1e-3 V. The slowest memory of
//     what was missed is the geophone correction network, held through the burst, whose corrected
//     poles decay as exp(-zeta_g omega_g t), zeta_g omega_g = 0.7 * 2 pi * 0.5 = 2.2/s: 2 s is 4.4
//     time constants, enough for the <= 0.03 V difference a 50-sample burst leaves (measured: 1.1 s).
//  C. Values in range but tiny (subnormals, DBL_MIN, -0.0, FLT_TRUE_MIN in float) give exactly the
//     outputs of 0.0: they are flushed (flush_tiny), so they never reach the arithmetic.
//  D. Large but plausible samples (0.9 x the bound) are processed (never a fault), the output stays
//     finite and in range, and a fixed-gain controller comes back to its twin: that is the linear
//     filters' own memory of a real event, bounded per channel below (the run has no plant, so
//     nothing drives the error back faster). A 0.9 m gap sample: 1e-3 V within 2 s. A 9 m/s geophone
//     sample leaves ~0.07 m/s in the correction network's 0.5 Hz tail (k_d x 0.07 = 210 V,
//     saturated ~2 s), decaying at 2.2/s: 0.5 V within 3.5 s. A 9 m/s base-velocity sample (the
//     model-reference law): 1e-3 V within 2.5 s.
//  E. With the bounds widened to the largest finite Scalar, huge samples pass the range check and
//     overflow inside: NumericFault with exactly the safe output, no non-finite value left in any
//     state, and Ok/Saturated again within 3 samples of the burst's end (1: the previous-input slots
//     still hold the huge sample, that fault restores everything on the good sample; 2: the next
//     sample is clean; 3: if a-hat itself overflowed the law, the second fault in a row resets it).
//  F. Estimates pushed to overflow the law: NumericFault, safe output, a-hat back to a-hat(0), and
//     the controller goes on (within 2 samples).
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>

#include "check.hpp"
#include "law_access.hpp"
#include "controller_fixtures.hpp"

using namespace skyreach;

namespace {

constexpr double kFs = 1e4;
constexpr int kSamples = 30000;
constexpr int kLongSamples = 42000;  // D (InputStream's first NaN is at 50000)
constexpr int kEngage = 2000;
constexpr int kFault = 6000;  // first faulted sample

// Measurement streams for n DOF: gap, geophone and base velocity (10 Hz, 5 um base motion).
struct Streams {
  skyreach_test::InputStream in;
  Eigen::MatrixXd v0;
  explicit Streams(Eigen::Index n, int samples) : in(samples, n, kFs), v0(samples, n) {
    const double w = 2.0 * pi * 10.0;
    for (int k = 0; k < samples; ++k)
      for (Eigen::Index i = 0; i < n; ++i) v0(k, i) = 5e-6 * w * std::cos(w * k / kFs + 0.3 * static_cast<double>(i));
  }
};

// Both controllers through one interface (law_access.hpp), and the paper's configuration of n DOF.
template <typename Ctl>
struct Kind : skyreach_test::LawAccess<Ctl> {
  static typename skyreach_test::LawAccess<Ctl>::Config paper(Eigen::Index n) {
    return skyreach_test::LawAccess<Ctl>::Config::paper(n);
  }
};

template <typename Ctl>
struct Traits;
template <template <typename, int, int, int> class C, typename S, int N, int R, int P>
struct Traits<C<S, N, R, P>> {
  using Scalar = S;
  static constexpr int dofs = N;
};

// One disturbance: `value` on `channel` (0 gap, 1 geophone, 2 base velocity) of DOF `dof` for
// samples [kFault, kFault + length).
struct Disturbance {
  int channel;
  Eigen::Index dof;
  double value;
  int length;
};

template <typename Ctl>
class Run {
 public:
  using K = Kind<Ctl>;
  using Scalar = typename Traits<Ctl>::Scalar;
  using Vec = Vector<double, Traits<Ctl>::dofs>;

  Run(const typename K::Config& cfg, const Streams& s) : s_(s), n_(s.in.d.cols()) {
    ok_ = ctl_.configure(cfg).ok();
    fit_size(d_, n_, 1);
    fit_size(g_, n_, 1);
    fit_size(v_, n_, 1);
  }
  bool ok() const { return ok_; }
  Ctl& ctl() { return ctl_; }

  // Sample k, with the disturbance (if any) applied.
  StepStatus step(int k, const Disturbance* dist) {
    if (k == kEngage) ctl_.engage();
    d_ = s_.in.d.row(k).transpose();
    g_ = s_.in.g.row(k).transpose();
    v_ = s_.v0.row(k).transpose();
    if (dist != nullptr && k >= kFault && k < kFault + dist->length) {
      Vec& target = dist->channel == 0 ? d_ : dist->channel == 1 ? g_ : v_;
      target(dist->dof) = dist->value;
    }
    return K::step(ctl_, d_, g_, v_);
  }

 private:
  const Streams& s_;
  Eigen::Index n_;
  Ctl ctl_;
  bool ok_ = false;
  Vec d_, g_, v_;
};

template <typename A>
bool same(const A& a, const A& b) {
  for (Eigen::Index j = 0; j < a.size(); ++j)
    if (!(a(j) == b(j))) return false;
  return true;
}

template <typename Ctl>
bool output_sane(Ctl& c) {
  const auto& u = c.output();
  for (Eigen::Index j = 0; j < u.size(); ++j)
    if (!std::isfinite(static_cast<double>(u(j))) || std::abs(static_cast<double>(u(j))) > 10.0) return false;
  return true;
}

// Is the output exactly the safe output for the fault mode, given the last good output before?
template <typename Ctl, typename A>
bool is_safe_output(Ctl& c, FaultOutput mode, const A& last_good_before) {
  const auto& u = c.output();
  for (Eigen::Index j = 0; j < u.size(); ++j) {
    const auto safe = mode == FaultOutput::Zero ? 0 : last_good_before(j);
    if (!(u(j) == safe)) return false;
  }
  return true;
}

template <typename Ctl>
void run_cases(const char* name, Eigen::Index n) {
  using K = Kind<Ctl>;
  using Scalar = typename Traits<Ctl>::Scalar;
  const Streams s(n, kLongSamples);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double smax = static_cast<double>(std::numeric_limits<Scalar>::max());
  const int channels = K::model_reference ? 3 : 2;
  long cases = 0, failed_before = skyreach_test::g_failures;

  for (FaultOutput mode : {FaultOutput::Zero, FaultOutput::HoldLast}) {
    typename K::Config cfg = K::paper(n);
    K::law(cfg).fault_output = mode;
    for (int ch = 0; ch < channels; ++ch) {
      const double bound = ch == 0   ? default_max_relative_displacement
                           : ch == 1 ? default_max_geophone_velocity
                                     : default_max_base_velocity;
      // Just beyond the bound as the controller holds it (float rounds the bound).
      const double beyond = std::nextafter(static_cast<double>(static_cast<Scalar>(bound)), 1e300) * (1.0 + 1e-6);
      // ---- A: out of range == NaN ----
      for (double v : {1e308, -1e308, DBL_MAX, -DBL_MAX, 1e100, -1e100, 1e38, -1e38, static_cast<double>(FLT_MAX),
                       -static_cast<double>(FLT_MAX), beyond, -beyond, std::numeric_limits<double>::infinity()}) {
        for (int length : {1, 50}) {
          const Disturbance dist{ch, n - 1, v, length}, as_nan{ch, n - 1, nan, length};
          Run<Ctl> a(cfg, s), twin(cfg, s);
          if (!CHECK(a.ok() && twin.ok())) return;
          ++cases;
          bool identical = true, safe = true, sane = true, finite = true, recovered = true;
          auto last_good = a.ctl().last_good_output();
          const int end = kFault + length + 300;
          for (int k = 0; k < end; ++k) {
            const StepStatus sa = a.step(k, &dist), st = twin.step(k, &as_nan);
            identical = identical && sa == st && same(a.ctl().output(), twin.ctl().output()) &&
                        same(a.ctl().estimates(), twin.ctl().estimates());
            sane = sane && output_sane(a.ctl());
            finite = finite && a.ctl().all_states_finite();
            if (k >= kFault && k < kFault + length)
              safe = safe && sa == StepStatus::InputFault && is_safe_output(a.ctl(), mode, last_good);
            if (k >= kFault + length) recovered = recovered && (sa == StepStatus::Ok || sa == StepStatus::Saturated);
            last_good = a.ctl().last_good_output();
          }
          if (!(identical && safe && sane && finite && recovered))
            std::fprintf(stderr,
                         "%s: A failed: channel %d value %g length %d mode %d (identical %d safe %d sane %d "
                         "finite %d recovered %d)\n",
                         name, ch, v, length, static_cast<int>(mode), identical, safe, sane, finite, recovered);
          CHECK(identical);
          CHECK(safe);
          CHECK(sane);
          CHECK(finite);
          CHECK(recovered);
        }
      }

      // ---- B: back to the undisturbed twin (fixed gain) within 20000 samples ----
      {
        typename K::Config fixed = cfg;
        K::law(fixed).adaptation = false;
        for (int length : {1, 50}) {
          const Disturbance dist{ch, 0, 1e308, length};
          Run<Ctl> a(fixed, s), twin(fixed, s);
          double worst_late = 0.0;
          for (int k = 0; k < kSamples; ++k) {
            a.step(k, &dist);
            twin.step(k, nullptr);
            if (k >= kFault + length + 20000)
              worst_late = std::max(
                  worst_late, static_cast<double>((a.ctl().output() - twin.ctl().output()).cwiseAbs().maxCoeff()));
          }
          ++cases;
          if (!CHECK(worst_late <= 1e-3))
            std::fprintf(stderr, "%s: B: channel %d length %d: |u - twin| = %g V after 2 s\n", name, ch, length,
                         worst_late);
        }
      }

      // ---- C: tiny values are exactly 0.0 ----
      {
        std::vector<double> tiny = {5e-324, -5e-324, 1e-310, -1e-310, DBL_MIN, -DBL_MIN, -0.0, 1e-160};
        if (std::is_same<Scalar, float>::value) {
          tiny.push_back(static_cast<double>(std::numeric_limits<float>::denorm_min()));
          tiny.push_back(1e-40);
          tiny.push_back(-1e-39);
        }
        for (double v : tiny) {
          const Disturbance dist{ch, n - 1, v, 50}, zero{ch, n - 1, 0.0, 50};
          Run<Ctl> a(cfg, s), twin(cfg, s);
          bool identical = true;
          for (int k = 0; k < kFault + 400; ++k) {
            const StepStatus sa = a.step(k, &dist), st = twin.step(k, &zero);
            identical = identical && sa == st && same(a.ctl().output(), twin.ctl().output());
          }
          ++cases;
          if (!CHECK(identical)) std::fprintf(stderr, "%s: C: channel %d value %g differs from 0.0\n", name, ch, v);
        }
      }

      // ---- D: large but plausible: processed, sane, back to the twin (fixed gain) ----
      {
        typename K::Config fixed = cfg;
        K::law(fixed).adaptation = false;
        // Samples after the spike and tolerance, per channel (see the header): gap 2 s, 1e-3 V; geophone
        // 3.5 s, 0.5 V (k_d 0.07 m/s e^(-2.2/s 3.5 s) = 0.1 V; measured 0.03 V model-reaching, 0.27 V
        // model-reference, whose s = e' + Lambda e filters the tail once more); base velocity 2.5 s,
        // 1e-3 V (a 9 m/s sample moves the reference model by ~170 V worth, decaying with its 1.2 Hz
        // poles at zeta_s omega_s = 5.3/s).
        const int after[3] = {20000, 35000, 25000};
        const double tol[3] = {1e-3, 0.5, 1e-3};
        for (double sign : {1.0, -1.0}) {
          const Disturbance dist{ch, 0, sign * 0.9 * bound, 1};
          Run<Ctl> a(fixed, s), twin(fixed, s);
          Run<Ctl> adaptive(cfg, s);
          bool never_fault = true, sane = true;
          double worst_late = 0.0;
          for (int k = 0; k < kLongSamples; ++k) {
            const StepStatus sa = a.step(k, &dist);
            const StepStatus sb = adaptive.step(k, &dist);
            twin.step(k, nullptr);
            never_fault = never_fault && !is_fault(sa) && !is_fault(sb);
            sane = sane && output_sane(a.ctl()) && output_sane(adaptive.ctl()) && adaptive.ctl().all_states_finite();
            if (k >= kFault + 1 + after[ch])
              worst_late = std::max(
                  worst_late, static_cast<double>((a.ctl().output() - twin.ctl().output()).cwiseAbs().maxCoeff()));
          }
          ++cases;
          CHECK(never_fault);
          CHECK(sane);
          if (!CHECK(worst_late <= tol[ch]))
            std::fprintf(stderr, "%s: D: channel %d value %g: |u - twin| = %g V after %d samples\n", name, ch,
                         sign * 0.9 * bound, worst_late, after[ch]);
        }
      }

      // ---- E: huge samples let through (bounds widened): numeric faults, then recovery ----
      {
        typename K::Config wide = cfg;
        auto& law = K::law(wide);
        fit_size(law.max_relative_displacement, n, 1);
        fit_size(law.max_geophone_velocity, n, 1);
        fit_size(law.max_base_velocity, n, 1);
        law.max_relative_displacement.setConstant(smax);
        law.max_geophone_velocity.setConstant(smax);
        law.max_base_velocity.setConstant(smax);
        for (double v : {smax, -smax, smax / 3.0, 1e30}) {
          for (int length : {1, 50}) {
            const Disturbance dist{ch, n - 1, v, length};
            Run<Ctl> a(wide, s);
            if (!CHECK(a.ok())) return;
            bool safe = true, sane = true, finite = true;
            int last_fault = -1;
            auto last_good = a.ctl().last_good_output();
            for (int k = 0; k < kFault + length + 2000; ++k) {
              const StepStatus sa = a.step(k, &dist);
              sane = sane && output_sane(a.ctl());
              if (finite && !a.ctl().all_states_finite())
                std::fprintf(stderr, "%s: E: channel %d value %g length %d: non-finite state at %d (status %s)\n", name,
                             ch, v, length, k - kFault, to_string(sa));
              finite = finite && a.ctl().all_states_finite();
              if (is_fault(sa)) {
                safe = safe && is_safe_output(a.ctl(), mode, last_good);
                last_fault = k;
              }
              last_good = a.ctl().last_good_output();
            }
            ++cases;
            const int after = last_fault - (kFault + length - 1);  // samples faulted after the burst
            CHECK(safe);
            CHECK(sane);
            CHECK(finite);
            if (!CHECK(after <= 2))
              std::fprintf(stderr, "%s: E: channel %d value %g length %d: faults until %d samples after\n", name, ch, v,
                           length, after);
          }
        }
      }
    }

    // ---- F: a-hat overflowing the law ----
    {
      Run<Ctl> a(cfg, s);
      for (int k = 0; k < kFault; ++k) a.step(k, nullptr);
      const auto last_good = a.ctl().last_good_output();
      // The largest a-hat set_estimates() takes (2^-10 of the largest Scalar): finite, Y a-hat overflows.
      auto huge = a.ctl().estimates();
      huge.setConstant(overflow_threshold<Scalar>());
      CHECK(a.ctl().set_estimates(huge).ok());
      StepStatus st = a.step(kFault, nullptr);
      CHECK_EQ(st, StepStatus::NumericFault);
      CHECK(is_safe_output(a.ctl(), mode, last_good));
      st = a.step(kFault + 1, nullptr);
      CHECK_EQ(st, StepStatus::NumericFault);  // second in a row: a-hat back to a-hat(0)
      CHECK(a.ctl().all_states_finite());
      CHECK(static_cast<double>(a.ctl().estimates().cwiseAbs().maxCoeff()) == 0.0);
      bool ok = true;
      for (int k = kFault + 2; k < kFault + 500; ++k) {
        st = a.step(k, nullptr);
        ok = ok && (st == StepStatus::Ok || st == StepStatus::Saturated) && output_sane(a.ctl());
      }
      CHECK(ok);
      ++cases;
    }
  }
  std::printf("%-34s %ld cases, %ld failed checks\n", name, cases, skyreach_test::g_failures - failed_before);
}

}  // namespace

int main() {
  run_cases<Controller<double, 1, 1, 4>>("model-reaching double fixed", 1);
  run_cases<Controller<float, 1, 1, 4>>("model-reaching float fixed", 1);
  run_cases<Controller<double, Dynamic, Dynamic, Dynamic>>("model-reaching double Dynamic (2)", 2);
  run_cases<Controller<float, Dynamic, Dynamic, Dynamic>>("model-reaching float Dynamic (2)", 2);
  run_cases<ModelReferenceController<double, 1, 1, 4>>("model-reference double fixed", 1);
  run_cases<ModelReferenceController<float, 1, 1, 4>>("model-reference float fixed", 1);
  run_cases<ModelReferenceController<double, Dynamic, Dynamic, Dynamic>>("model-reference double Dynamic (2)", 2);
  run_cases<ModelReferenceController<float, Dynamic, Dynamic, Dynamic>>("model-reference float Dynamic (2)", 2);
  return skyreach_test::check_summary("recovery");
}
