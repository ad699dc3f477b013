// Fuzz harness for step() (issue 10 item 5): ctest "fuzz_step", built with ASan + UBSan
// (tests/cpp/CMakeLists.txt, SKYREACH_SANITIZE).
//
// One input (a byte string) is one run: a random VALID configuration of one of the eight
// controller types (Controller and ModelReferenceController, double and float, fixed SDOF and
// Dynamic sizes with 1-3 DOF), the robust options (projection box / ellipsoid, dead-zone, sigma- and
// e-leakage, friction boundary layer) and the sensor-fault options (clipping, frozen, slew limits,
// disconnected geophone, disengage after M faults) switched on at random, then a stream of samples:
// a noisy (optionally quantised) oscillation with NaN, Inf, denormals, huge values, range edges,
// frozen, clipped, spiking and disconnected episodes, and random engage / disengage / reset. After
// every step it checks what step() promises (README "What step() does with bad samples and limits"):
//   - the status is a StepStatus, never NotConfigured;
//   - the output is finite and inside [output_min, output_max];
//   - a-hat is finite and inside its projection set when projection is on;
//   - a faulted sample outputs the safe value (zero, or the last good output) and holds a-hat
//     (a second numeric fault in a row may reset it to a-hat(0)); Disengaged outputs zero and holds
//     a-hat, and so does Saturated with freeze_adaptation_when_saturated;
//   - the first good sample after engage() (and after an input or sensor fault, with
//     reseat_after_fault) has sigma = 0 exactly;
//   - every state is finite, the manifold / reference-model states are never subnormal, and the
//     counters count each step once under its status.
// One input in seven first spoils one field of its valid configuration (NaN, Inf, 0, negative,
// huge, subnormal, an enum out of range, a wrong size, a non-SPD k_d or P, a rank-deficient B, an
// empty range): configure() must then refuse it with a ConfigStatus naming a configuration field
// (ControllerConfig's, config_fields.hpp; "law.<field>" or tracking_bandwidth_hz for the
// model-reference law), leave the controller unconfigured (also when it was configured before),
// and step() must return NotConfigured with a zero output; or accept it, if the spoilt value is
// still valid, and the run goes on as above.
// A violation prints what and where, and aborts. Built with EIGEN_RUNTIME_NO_MALLOC (CI's sanitizer
// job), every step() call runs with Eigen's heap forbidden, asserts on: an allocation aborts too.
//
// The bytes choose the configuration and the stream's parameters; a splitmix64 generator seeded from
// them draws the samples, so a run is a pure function of its input. Built two ways from this file:
//   - with libFuzzer (clang, -DSKYREACH_LIBFUZZER=ON): LLVMFuzzerTestOneInput below is the target;
//   - otherwise (CI, GCC): main() below feeds it seeded random inputs until --steps samples (default
//     1e7) have been stepped, then prints the counts. `fuzz_step --replay K` re-runs input K alone.
#include <cinttypes>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <type_traits>

#include <Eigen/Core>

#include <skyreach/config_fields.hpp>
#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>

#include "law_access.hpp"

namespace {

using namespace skyreach;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// ------------------------------------------------------------------------------------ inputs
// The input's bytes as a sequence of choices; past its end every read is 0, so every input (the
// empty one included) is a valid run.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : p_(data), end_(data + size) {}
  std::uint32_t u8() { return p_ < end_ ? *p_++ : 0u; }
  std::uint32_t u16() { return u8() | (u8() << 8); }
  std::uint64_t u64() {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(u8()) << (8 * i);
    return v;
  }
  int below(int n) { return static_cast<int>(u8() % static_cast<std::uint32_t>(n)); }  // n <= 256
  bool percent(int p) { return static_cast<int>(u8() % 100u) < p; }
  double unit() { return u16() / 65536.0; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * unit(); }
  double log_uniform(double lo, double hi) { return lo * std::pow(hi / lo, unit()); }

 private:
  const std::uint8_t* p_;
  const std::uint8_t* end_;
};

// splitmix64 (Steele, Lea and Flood): the stream's samples.
struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double unit() { return static_cast<double>(next() >> 11) * 0x1p-53; }  // [0, 1)
  double symmetric() { return 2.0 * unit() - 1.0; }
  int below(int n) { return static_cast<int>(next() % static_cast<std::uint64_t>(n)); }
  bool chance(double p) { return unit() < p; }
  double sign() { return (next() & 1u) ? 1.0 : -1.0; }
};

// ------------------------------------------------------------------------------------ counts
enum Kind { kCtlD, kCtlF, kMrcD, kMrcF, kDynCtlD, kDynCtlF, kDynMrcD, kDynMrcF, kKinds };
const char* const kKindNames[kKinds] = {"Controller<double,SDOF>",        "Controller<float,SDOF>",
                                        "ModelReference<double,SDOF>",    "ModelReference<float,SDOF>",
                                        "Controller<double,Dynamic>",     "Controller<float,Dynamic>",
                                        "ModelReference<double,Dynamic>", "ModelReference<float,Dynamic>"};

// The hostile values a sample can be replaced by (hostile() below).
enum Hostile {
  hNaN,
  hInf,
  hDenormal,
  hFloatDenormal,
  hTiny,
  hHuge,
  hMax,
  hBeyondFloat,
  hAtBound,
  hPastBound,
  hZero,
  hHostile
};
const char* const kHostileNames[hHostile] = {"NaN", "Inf",          "denormal", "float-denormal", "tiny", "huge",
                                             "max", "beyond-float", "at-bound", "past-bound",     "zero"};

enum Episode { eFrozen, eClipped, eSpike, eDisconnected, eDropout, eStep, eEpisodes };
const char* const kEpisodeNames[eEpisodes] = {"frozen", "clipped", "spike", "disconnected", "dropout", "step"};

enum Option {
  oBox,
  oEllipsoid,
  oDeadZone,
  oLeakSigma,
  oLeakE,
  oFrictionLayer,
  oClip,
  oFrozen,
  oDisplacementSlew,
  oGeophoneSlew,
  oDisconnect,
  oDisengageAfter,
  oHoldLast,
  oNoFreeze,
  oNoReseat,
  oNoAdaptation,
  oRawGeophone,
  oUnstableAllowed,
  oWideRanges,
  oFullGain,
  oQuantised,
  oInfiniteRange,
  oRecovery,
  oOptions
};
const char* const kOptionNames[oOptions] = {"projection=box",
                                            "projection=ellipsoid",
                                            "dead_zone",
                                            "leakage=sigma",
                                            "leakage=e",
                                            "friction_boundary_layer",
                                            "clip_samples",
                                            "frozen_samples",
                                            "max_displacement_slew",
                                            "max_geophone_slew",
                                            "disconnect_samples",
                                            "disengage_after_faults",
                                            "fault_output=hold",
                                            "no freeze when saturated",
                                            "no reseat after fault",
                                            "adaptation off",
                                            "raw geophone",
                                            "allow_unstable_geophone",
                                            "widened input ranges",
                                            "full P",
                                            "quantised readings",
                                            "infinite actuator range",
                                            "recovery_samples"};

struct Stats {
  std::uint64_t inputs = 0, steps = 0, trips = 0, engages = 0, disengages = 0, resets = 0;
  std::uint64_t runs[kKinds] = {}, status[step_status_count] = {}, hostile[hHostile] = {}, episodes[eEpisodes] = {};
  std::uint64_t options[oOptions] = {};
  std::uint64_t spoilt = 0, refused = 0, spoilt_accepted = 0;
};
Stats g_stats;

// Where a violation happened, for the message.
struct Where {
  std::uint64_t input = 0;  // index of the input in this process
  int kind = 0;
  long step = 0;
};
Where g_where;

[[noreturn]] void violation(const char* what, double a = kNaN, double b = kNaN) {
  std::fprintf(stderr,
               "fuzz_step: INVARIANT VIOLATED: %s (%.17g, %.17g)\n  input %" PRIu64 " (%s), step %ld; "
               "replay the seeded run with: fuzz_step --replay %" PRIu64 "\n",
               what, a, b, g_where.input, kKindNames[g_where.kind], g_where.step, g_where.input);
  std::abort();
}

// ------------------------------------------------------------------------------------ configuration
// What the stream will look like (drawn first: the sensor-fault thresholds are sized from it).
struct StreamShape {
  double fs = 10000.0;
  double d_amp = 1e-5, g_amp = 1e-5, v0_amp = 1e-5;  // m, m/s, m/s
  double freq_hz = 10.0;
  double noise = 0.01;  // relative to the amplitude
  double lsb = 0.0;     // quantisation step relative to the amplitude (0: none)
  double p_hostile = 1e-3, p_episode = 1e-3, p_control = 1e-3;
  int steps = 1000;
};

StreamShape draw_shape(Bytes& in) {
  StreamShape s;
  s.fs = in.log_uniform(2000.0, 20000.0);
  s.d_amp = in.log_uniform(1e-9, 1e-2);
  s.g_amp = in.log_uniform(1e-9, 1e-1);
  s.v0_amp = in.log_uniform(1e-9, 1e-1);
  s.freq_hz = in.log_uniform(0.1, 0.2 * s.fs);
  s.noise = in.percent(10) ? 0.0 : in.log_uniform(1e-6, 1.0);
  s.lsb = in.percent(20) ? in.log_uniform(1e-4, 0.5) : 0.0;
  s.p_hostile = in.percent(10) ? 0.0 : in.log_uniform(1e-5, 0.3);
  s.p_episode = in.percent(10) ? 0.0 : in.log_uniform(1e-5, 0.05);
  s.p_control = in.percent(10) ? 0.0 : in.log_uniform(1e-5, 0.02);
  s.steps = 256 + static_cast<int>(in.u16() % 4096u);
  return s;
}

// Fills a config with sizes n (DOF), r (actuators) and the layout: every field valid by construction.
template <int N, int R, int P>
void draw_config(Bytes& in, const StreamShape& sh, Eigen::Index n, Eigen::Index r, const RegressorLayout& layout,
                 bool model_reference, bool single, ControllerConfig<N, R, P>& c, double& tracking_hz) {
  const Eigen::Index p = layout.parameter_count(static_cast<int>(n));
  c.structure = layout;  // c: default-constructed by the caller
  c.sample_rate_hz = sh.fs;
  c.relative_velocity_pole_hz = in.log_uniform(sh.fs / 100.0, sh.fs / 5.0);
  fit_size(c.target_frequency_hz, n, 1);
  fit_size(c.target_damping, n, 1);
  fit_size(c.geophone_frequency_hz, n, 1);
  fit_size(c.geophone_damping, n, 1);
  fit_size(c.corrected_frequency_hz, n, 1);
  fit_size(c.corrected_damping, n, 1);
  c.geophone_correction = !in.percent(15);
  c.allow_unstable_geophone = in.percent(8);
  tracking_hz = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double ft = in.log_uniform(0.3, 8.0), zt = in.uniform(0.3, 1.2);
    c.target_frequency_hz(i) = ft;
    c.target_damping(i) = zt;
    c.geophone_frequency_hz(i) = in.log_uniform(1.0, 15.0);
    c.geophone_damping(i) = in.uniform(0.2, 1.0);
    c.corrected_damping(i) = in.uniform(0.3, 1.0);
    // Eq. (17) for the geophone the loop sees: f_target / f_g > zeta_t/zeta_g + zeta_g/zeta_t.
    const double zg = c.geophone_correction ? c.corrected_damping(i) : c.geophone_damping(i);
    const double bound = zt / zg + zg / zt;
    const double fg = c.allow_unstable_geophone ? in.log_uniform(0.05, 10.0) : ft / (bound * in.uniform(1.05, 20.0));
    if (c.geophone_correction)
      c.corrected_frequency_hz(i) = fg;
    else
      c.geophone_frequency_hz(i) = fg;
    // The model-reference law's condition: Lambda > omega_g / (2 zeta_g), and Lambda <= fs / 20.
    const double lo = fg / (2.0 * zg), hi = 0.05 * sh.fs;
    const double f = c.allow_unstable_geophone ? in.log_uniform(0.1, hi) : std::min(lo * in.uniform(1.05, 30.0), hi);
    tracking_hz = std::max(tracking_hz, f);  // one bandwidth for every DOF keeps this simple
    if (model_reference && !c.allow_unstable_geophone && !(f > lo)) c.allow_unstable_geophone = true;
  }
  // k_d: SPD (diagonally dominant), B: n x r with an identity block (full row rank).
  fit_size(c.kd, n, n);
  c.kd.setZero();
  for (Eigen::Index i = 0; i < n; ++i) c.kd(i, i) = in.log_uniform(10.0, 1e5);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = i + 1; j < n; ++j)
      c.kd(i, j) = c.kd(j, i) = in.uniform(-0.3, 0.3) * std::min(c.kd(i, i), c.kd(j, j)) / static_cast<double>(n);
  fit_size(c.B, n, r);
  c.B.setZero();
  for (Eigen::Index i = 0; i < n; ++i) c.B(i, i) = in.percent(80) ? 1.0 : in.uniform(0.5, 2.0);
  for (Eigen::Index j = n; j < r; ++j)
    for (Eigen::Index i = 0; i < n; ++i) c.B(i, j) = in.uniform(-0.5, 0.5);
  // P: the paper's block gains scaled, diagonal or with small couplings (SPD by Gershgorin).
  fit_size(c.P, p, p);
  Eigen::VectorXd g(p);
  const double gains[4] = {1e14 * in.log_uniform(1e-4, 1e2), 1e10 * in.log_uniform(1e-4, 1e2),
                           3e8 * in.log_uniform(1e-4, 1e2), 1e3 * in.log_uniform(1e-3, 1e2)};
  block_gains(n, layout, gains, g);
  c.P.setZero();
  c.P.diagonal() = g;
  if (in.percent(25) && p > 1) {
    ++g_stats.options[oFullGain];
    const double coupling = 0.5 / static_cast<double>(p);
    for (Eigen::Index i = 0; i < p; ++i)
      for (Eigen::Index j = i + 1; j < p; ++j)
        c.P(i, j) = c.P(j, i) = coupling * in.uniform(-1.0, 1.0) * std::sqrt(g(i) * g(j));
  }
  // a-hat(0): plausible magnitudes per block (K ~ N/m, C ~ N s/m, M ~ kg, F ~ N), or zero.
  fit_size(c.initial_estimates, p, 1);
  c.initial_estimates.setZero();
  if (!in.percent(30)) {
    const double scale[4] = {1e4, 30.0, 3.0, 1.0};
    const int ni = static_cast<int>(n);
    const Eigen::Index sizes[4] = {block_size(ni, layout.stiffness), block_size(ni, layout.damping),
                                   block_size(ni, layout.mass), layout.friction ? n : 0};
    Eigen::Index k = 0;
    for (int b = 0; b < 4; ++b)
      for (Eigen::Index e = 0; e < sizes[b]; ++e) c.initial_estimates(k++) = scale[b] * in.uniform(-0.2, 2.0);
  }
  c.adaptation = !in.percent(8);
  if (!c.adaptation) ++g_stats.options[oNoAdaptation];
  if (!c.geophone_correction) ++g_stats.options[oRawGeophone];
  if (c.allow_unstable_geophone) ++g_stats.options[oUnstableAllowed];

  // Actuator range: always containing 0 (the safe output), sometimes +/-inf (no clamp).
  fit_size(c.output_min, r, 1);
  fit_size(c.output_max, r, 1);
  const bool infinite = in.percent(5);
  if (infinite) ++g_stats.options[oInfiniteRange];
  for (Eigen::Index j = 0; j < r; ++j) {
    c.output_min(j) = infinite ? -kInf : in.percent(10) ? 0.0 : -in.log_uniform(1e-3, 100.0);
    c.output_max(j) = infinite ? kInf : (c.output_min(j) == 0.0 || !in.percent(10)) ? in.log_uniform(1e-3, 100.0) : 0.0;
  }
  c.fault_output = in.percent(40) ? FaultOutput::HoldLast : FaultOutput::Zero;
  c.freeze_adaptation_when_saturated = !in.percent(25);
  c.reseat_after_fault = !in.percent(20);
  if (c.fault_output == FaultOutput::HoldLast) ++g_stats.options[oHoldLast];
  if (!c.freeze_adaptation_when_saturated) ++g_stats.options[oNoFreeze];
  if (!c.reseat_after_fault) ++g_stats.options[oNoReseat];

  // Plausible input ranges: the defaults, or per DOF from the stream's amplitude (some far wider,
  // so that states and a-hat can overflow: the numeric-fault path).
  if (in.percent(60)) {
    const bool wide = in.percent(25);
    if (wide) ++g_stats.options[oWideRanges];
    Vector<double, N>* ranges[3] = {&c.max_relative_displacement, &c.max_geophone_velocity, &c.max_base_velocity};
    const double amps[3] = {sh.d_amp, sh.g_amp, sh.v0_amp};
    for (int k = 0; k < 3; ++k) {
      fit_size(*ranges[k], n, 1);
      for (Eigen::Index i = 0; i < n; ++i)
        (*ranges[k])(i) = wide ? in.log_uniform(1.0, 1e30) : amps[k] * in.log_uniform(0.5, 100.0);
    }
  }

  // ---- robust adaptation ----
  fit_size(c.nominal_estimates, p, 1);
  for (Eigen::Index k = 0; k < p; ++k)
    c.nominal_estimates(k) = c.initial_estimates(k) + in.uniform(-0.5, 0.5) * (std::abs(c.initial_estimates(k)) + 1.0);
  const int projection = in.below(3);
  if (projection == 1) {
    ++g_stats.options[oBox];
    c.projection = Projection::Box;
    fit_size(c.projection_min, p, 1);
    fit_size(c.projection_max, p, 1);
    for (Eigen::Index k = 0; k < p; ++k) {
      const double a0 = c.initial_estimates(k), w = std::abs(a0) + 1.0;
      // a-hat(0) on a face sometimes; not in float, where a-hat(0) rounds to nearest but the box
      // inward, so a face at an a-hat(0) that float cannot hold excludes it.
      const bool face = !single && in.percent(10);
      c.projection_min(k) = a0 - (face ? 0.0 : w * in.log_uniform(1e-3, 10.0));
      c.projection_max(k) = a0 + (!face && in.percent(10) && !single ? 0.0 : w * in.log_uniform(1e-3, 10.0));
    }
  } else if (projection == 2) {
    ++g_stats.options[oEllipsoid];
    c.projection = Projection::Ellipsoid;
    fit_size(c.projection_radius, p, 1);
    // Semi-axes with |a-hat(0) - a0|_W <= 1: each axis covers its offset times sqrt(p), at least.
    const double root_p = std::sqrt(static_cast<double>(p));
    for (Eigen::Index k = 0; k < p; ++k) {
      const double off = std::abs(c.initial_estimates(k) - c.nominal_estimates(k));
      c.projection_radius(k) =
          (off * root_p + 1e-3 * (std::abs(c.initial_estimates(k)) + 1.0)) * in.log_uniform(1.0001, 100.0);
    }
  }
  if (projection != 0) c.projection_tolerance = in.log_uniform(1e-3, 1.0);
  if (in.percent(30)) {
    ++g_stats.options[oDeadZone];
    c.dead_zone = sh.g_amp * in.log_uniform(1e-4, 10.0);
  }
  const int leakage = in.below(3);
  if (leakage == 1) {
    ++g_stats.options[oLeakSigma];
    c.leakage = Leakage::Sigma;
    c.leakage_rate = in.log_uniform(1e-4, 100.0);
  } else if (leakage == 2) {
    ++g_stats.options[oLeakE];
    c.leakage = Leakage::E;
    c.leakage_rate = in.log_uniform(1e-2, 1e5);
  }
  if (in.percent(30)) {
    ++g_stats.options[oFrictionLayer];
    c.friction_boundary_layer = sh.d_amp * 2.0 * 3.141592653589793 * sh.freq_hz * in.log_uniform(1e-4, 10.0);
  }

  // ---- sensor faults ----
  if (in.percent(30)) {
    ++g_stats.options[oClip];
    c.clip_samples = 1 + in.below(40);
    c.clip_fraction = in.percent(20) ? 1.0 : in.uniform(0.5, 1.0);
  }
  if (in.percent(30)) {
    ++g_stats.options[oFrozen];
    c.frozen_samples = 2 + in.below(100);
  }
  Vector<double, N>* slews[2] = {&c.max_displacement_slew, &c.max_geophone_slew};
  const double rates[2] = {sh.d_amp * 2.0 * 3.141592653589793 * sh.freq_hz,
                           sh.g_amp * 2.0 * 3.141592653589793 * sh.freq_hz};
  for (int k = 0; k < 2; ++k) {
    if (!in.percent(30)) continue;
    ++g_stats.options[k == 0 ? oDisplacementSlew : oGeophoneSlew];
    fit_size(*slews[k], n, 1);
    for (Eigen::Index i = 0; i < n; ++i) (*slews[k])(i) = in.percent(15) ? 0.0 : rates[k] * in.log_uniform(0.3, 100.0);
  }
  if (in.percent(30)) {
    ++g_stats.options[oDisconnect];
    c.disconnect_samples = 2 + in.below(250);
    c.disconnect_geophone_range = sh.g_amp * in.log_uniform(1e-3, 1.0);
    c.disconnect_gap_range = sh.d_amp * in.log_uniform(1e-2, 3.0);
  }
  if (in.percent(25)) {
    ++g_stats.options[oDisengageAfter];
    c.disengage_after_faults = 1 + static_cast<int>(in.u16() % 500u);
  }
  if (in.percent(25)) {
    ++g_stats.options[oRecovery];
    c.recovery_samples = 1 + static_cast<int>(in.u16() % 2000u);
  }
}

// ------------------------------------------------------------------------------------ invalid configurations
// Spoils one field of a valid configuration (see the top of this file); returns its name.
template <int N, int R, int P>
const char* spoil(Bytes& in, ControllerConfig<N, R, P>& c) {
  const double bad_values[8] = {kNaN, kInf, -kInf, -1.0, 0.0, 1e300, 4e-320, -1e-3};
  const double bad = bad_values[in.below(8)];
  const auto entry = [&in, bad](auto& v) {
    if (v.size() > 0) v(static_cast<Eigen::Index>(in.u16() % static_cast<std::uint32_t>(v.size()))) = bad;
  };
  const auto resize = [&in](auto& v) {  // a wrong size (Dynamic sizes only; fixed ones cannot be wrong)
    using V = std::decay_t<decltype(v)>;
    if constexpr (V::SizeAtCompileTime == Dynamic) {
      if constexpr (V::ColsAtCompileTime == 1)
        v.resize(in.percent(50) ? 0 : v.size() + 1);
      else
        v.resize(v.rows() + 1, v.cols());
      v.setOnes();
      return true;
    }
    return false;
  };
  const Eigen::Index n = c.target_frequency_hz.size();
  const int i = static_cast<int>(in.u16() % static_cast<std::uint32_t>(n));
  switch (in.below(30)) {
    case 0: c.sample_rate_hz = bad; return "sample_rate_hz";
    case 1: entry(c.target_frequency_hz); return "target_frequency_hz";
    case 2: entry(c.target_damping); return "target_damping";
    case 3: entry(c.geophone_frequency_hz); return "geophone_frequency_hz";
    case 4: entry(c.corrected_damping); return "corrected_damping";
    case 5: c.relative_velocity_pole_hz = bad; return "relative_velocity_pole_hz";
    case 6: c.kd(i, i) = bad; return "kd";
    case 7: {
      const Eigen::Index k = static_cast<Eigen::Index>(in.u16() % static_cast<std::uint32_t>(c.P.rows()));
      c.P(k, k) = bad;
      return "P";
    }
    case 8: entry(c.initial_estimates); return "initial_estimates";
    case 9: c.B.row(i).setZero(); return "B";
    case 10: entry(c.output_min); return "output_min";
    case 11: c.output_max = c.output_min; return "output_max";
    case 12: c.fault_output = static_cast<FaultOutput>(2 + in.below(250)); return "fault_output";
    case 13: c.projection = static_cast<Projection>(3 + in.below(250)); return "projection";
    case 14: c.leakage = static_cast<Leakage>(3 + in.below(250)); return "leakage";
    case 15: c.projection_tolerance = bad; return "projection_tolerance";
    case 16: c.dead_zone = bad; return "dead_zone";
    case 17: c.leakage_rate = bad; return "leakage_rate";
    case 18: c.friction_boundary_layer = bad; return "friction_boundary_layer";
    case 19: c.clip_samples = -1 - in.below(3); return "clip_samples";
    case 20:
      c.clip_fraction = bad;
      c.clip_samples = 1 + in.below(3);
      return "clip_fraction";
    case 21: c.frozen_samples = in.percent(50) ? 1 : -5; return "frozen_samples";
    case 22:
      c.disconnect_samples = 2 + in.below(9);
      c.disconnect_geophone_range = bad;
      return "disconnect_geophone_range";
    case 23: c.disengage_after_faults = -1 - in.below(1000); return "disengage_after_faults";
    case 24:
      fit_size(c.max_relative_displacement, n, 1);
      c.max_relative_displacement.setConstant(1e-3);
      entry(c.max_relative_displacement);
      return "max_relative_displacement";
    case 25:
      fit_size(c.max_geophone_slew, n, 1);
      c.max_geophone_slew.setConstant(1.0);
      entry(c.max_geophone_slew);
      return "max_geophone_slew";
    case 26:
      c.projection = Projection::Box;
      c.projection_min = (c.initial_estimates.array() - 1.0).matrix();
      c.projection_max = (c.initial_estimates.array() + 1.0).matrix();
      entry(in.percent(50) ? c.projection_min : c.projection_max);
      return "projection_min";
    case 27:
      c.projection = Projection::Ellipsoid;
      c.nominal_estimates = c.initial_estimates;
      c.projection_radius = decltype(c.projection_radius)::Constant(c.initial_estimates.size(), 1.0);
      entry(in.percent(50) ? c.projection_radius : c.nominal_estimates);
      return "projection_radius";
    case 28:
      if (resize(c.target_damping)) return "target_damping (size)";
      if (resize(c.kd)) return "kd (size)";
      c.kd(i, i) = -c.kd(i, i);
      return "kd";
    default:
      if (resize(c.initial_estimates)) return "initial_estimates (size)";
      if (resize(c.output_max)) return "output_max (size)";
      c.geophone_damping(i) = bad;
      return "geophone_damping";
  }
}

// Whether `field` names a configuration field: ControllerConfig's, or for the model-reference law
// "law." + one of those or its own.
bool names_a_field(const char* field, bool model_reference) {
  if (model_reference) {
    for (const char* f : model_reference_config_fields)
      if (std::strcmp(field, f) == 0) return true;
    if (std::strncmp(field, "law.", 4) != 0) return false;
    field += 4;
  }
  for (const char* f : controller_config_fields)
    if (std::strcmp(field, f) == 0) return true;
  return false;
}

// ------------------------------------------------------------------------------------ stream
// One channel's next reading: the oscillation with noise, quantised, unless an episode or a hostile
// value replaces it.
struct Channel {
  double amp = 0.0, cos_phase = 1.0, sin_phase = 0.0, offset = 0.0;
  double last = 0.0;     // the last reading (frozen episodes repeat it)
  int episode_left = 0;  // samples left of the current episode
  Episode episode = eFrozen;
  double episode_value = 0.0;
};

double hostile(Rng& rng, double bound, Hostile& which) {
  which = static_cast<Hostile>(rng.below(hHostile));
  const double s = rng.sign();
  switch (which) {
    case hNaN: return rng.chance(0.5) ? kNaN : -kNaN;
    case hInf: return s * kInf;
    case hDenormal: return s * std::ldexp(rng.unit() + 1e-3, -1040);      // double subnormal
    case hFloatDenormal: return s * std::ldexp(rng.unit() + 1e-3, -140);  // subnormal as a float
    case hTiny: return s * 1e-300;
    case hHuge: return s * 1e300;
    case hMax: return s * std::numeric_limits<double>::max();
    case hBeyondFloat: return s * 3.5e38;  // finite in double, Inf as a float
    case hAtBound: return s * bound;
    case hPastBound: return s * std::nextafter(bound, kInf);
    case hZero: return rng.chance(0.5) ? 0.0 : -0.0;
    case hHostile: break;
  }
  return 0.0;
}

// The bound a controller applies to a channel (the plausible range as configured, or its default).
template <int N>
double bound_of(const Vector<double, N>& v, Eigen::Index i, double fallback) {
  return v.size() == 0 ? fallback : v(i);
}

struct Stream {
  StreamShape sh;
  Rng rng;
  double c = 1.0, s = 0.0, dc = 1.0, ds = 0.0;  // the oscillation by rotation: no sin() per sample
  Channel d[3], g[3], v0[3];

  Stream(const StreamShape& shape, std::uint64_t seed, Eigen::Index n) : sh(shape), rng{seed} {
    const double w = 2.0 * 3.141592653589793 * sh.freq_hz / sh.fs;
    dc = std::cos(w);
    ds = std::sin(w);
    for (Eigen::Index i = 0; i < n; ++i) {
      d[i].amp = sh.d_amp * (0.5 + rng.unit());
      g[i].amp = sh.g_amp * (0.5 + rng.unit());
      v0[i].amp = sh.v0_amp * (0.5 + rng.unit());
      const double phase[3] = {rng.unit() * 6.283185307179586, 0.0, rng.unit() * 6.283185307179586};
      Channel* chs[3] = {&d[i], &g[i], &v0[i]};
      for (int k = 0; k < 3; ++k) {
        const double ph = k == 1 ? phase[0] + 1.5707963267948966 : phase[k];  // geophone: d's phase + 90 deg
        chs[k]->cos_phase = std::cos(ph);
        chs[k]->sin_phase = std::sin(ph);
      }
      d[i].offset = rng.chance(0.2) ? sh.d_amp * rng.symmetric() : 0.0;
    }
  }

  void advance() {
    const double c2 = c * dc - s * ds, s2 = s * dc + c * ds;
    // Renormalise now and then (the rotation's rounding would slowly change the amplitude).
    const double r = 1.5 - 0.5 * (c2 * c2 + s2 * s2);
    c = c2 * r;
    s = s2 * r;
  }

  // The clean reading of a channel: amp sin(theta + phase) + noise, quantised.
  double clean(const Channel& ch) {
    double x = ch.offset + ch.amp * (s * ch.cos_phase + c * ch.sin_phase);
    if (sh.noise > 0.0) x += ch.amp * sh.noise * rng.symmetric();
    if (sh.lsb > 0.0) {
      const double q = sh.lsb * (ch.amp + std::abs(ch.offset));
      x = q * std::nearbyint(x / q);
    }
    return x;
  }

  double next(Channel& ch, double bound, double full_scale, double flat) {
    double x = clean(ch);
    if (ch.episode_left == 0 && rng.chance(sh.p_episode)) {
      ch.episode = static_cast<Episode>(rng.below(eEpisodes));
      ch.episode_left = 1 + rng.below(ch.episode == eSpike ? 3 : 600);
      ++g_stats.episodes[ch.episode];
      switch (ch.episode) {
        case eFrozen: ch.episode_value = ch.last; break;
        case eClipped: ch.episode_value = rng.sign() * full_scale * (1.0 - 1e-4 * rng.unit()); break;
        case eSpike: ch.episode_value = rng.sign() * (ch.amp + bound) * rng.unit(); break;
        case eDisconnected: ch.episode_value = rng.chance(0.5) ? 0.0 : ch.last; break;
        case eDropout: ch.episode_value = 0.0; break;
        case eStep: ch.episode_value = rng.symmetric() * bound * 0.5; break;
        case eEpisodes: break;
      }
    }
    if (ch.episode_left > 0) {
      --ch.episode_left;
      switch (ch.episode) {
        case eFrozen:
        case eClipped:
        case eDropout:
        case eSpike: x = ch.episode_value; break;
        case eDisconnected: x = ch.episode_value + (flat > 0.0 ? flat * rng.symmetric() : 0.0); break;
        case eStep: x += ch.episode_value; break;
        case eEpisodes: break;
      }
    }
    if (rng.chance(sh.p_hostile)) {
      Hostile which;
      x = hostile(rng, bound, which);
      ++g_stats.hostile[which];
    }
    ch.last = x;
    return x;
  }
};

// ------------------------------------------------------------------------------------ checks
template <typename Scalar>
bool subnormal(Scalar x) {
  return std::fpclassify(x) == FP_SUBNORMAL;
}

template <class Ctl, class Cfg>
void check_projection(const Ctl& ctl, const Cfg& c) {
  const auto& a = ctl.estimates();
  if (!c.adaptation) return;
  if (c.projection == Projection::Box) {
    for (Eigen::Index k = 0; k < a.size(); ++k) {
      const double ak = static_cast<double>(a(k));
      if (!(ak >= c.projection_min(k) && ak <= c.projection_max(k)))
        violation("a-hat left the projection box", ak,
                  ak < c.projection_min(k) ? c.projection_min(k) : c.projection_max(k));
    }
  } else if (c.projection == Projection::Ellipsoid) {
    const auto q = ctl.adaptation_law().ellipsoid_level(a);
    if (!(q <= 1)) violation("a-hat left the projection ellipsoid (level q > 1)", static_cast<double>(q), 1.0);
  }
}

// The model-reaching or model-reference controller behind one interface (law_access.hpp: Config,
// model_reference, law(), step()), and what the harness adds: make() and spoil() of a
// configuration, and the law's own states' subnormal check.
template <class Ctl>
struct Law;

template <typename Scalar, int N, int R, int P>
struct Law<Controller<Scalar, N, R, P>> : skyreach_test::LawAccess<Controller<Scalar, N, R, P>> {
  using Config = ControllerConfig<N, R, P>;
  static Config make(const Config& c, double) { return c; }
  static const char* spoil(Bytes& in, Config& c) { return ::spoil(in, c); }
  static bool states_subnormal(const Controller<Scalar, N, R, P>& ctl) {
    for (Eigen::Index i = 0; i < ctl.manifold_state().size(); ++i)
      if (subnormal(ctl.manifold_state()(i))) return true;
    return false;
  }
};

template <typename Scalar, int N, int R, int P>
struct Law<ModelReferenceController<Scalar, N, R, P>>
    : skyreach_test::LawAccess<ModelReferenceController<Scalar, N, R, P>> {
  using Config = ModelReferenceConfig<N, R, P>;
  static const char* spoil(Bytes& in, Config& c) {
    if (!in.percent(15)) return ::spoil(in, c.law);
    c.tracking_bandwidth_hz(0) = in.percent(50) ? kNaN : in.percent(50) ? 0.0 : 0.06 * c.law.sample_rate_hz;
    return "tracking_bandwidth_hz";
  }
  static Config make(const ControllerConfig<N, R, P>& law, double tracking_hz) {
    Config c;
    c.law = law;
    fit_size(c.tracking_bandwidth_hz, law.target_frequency_hz.size(), 1);
    c.tracking_bandwidth_hz.setConstant(tracking_hz);
    return c;
  }
  static bool states_subnormal(const ModelReferenceController<Scalar, N, R, P>& ctl) {
    for (Eigen::Index i = 0; i < ctl.reference_displacement().size(); ++i)
      if (subnormal(ctl.reference_displacement()(i)) || subnormal(ctl.reference_velocity()(i))) return true;
    return false;
  }
};

// After a refused configure(): the status names a field, the controller is unconfigured, and step()
// returns NotConfigured with a zero output, whatever it is given.
template <class Ctl>
void refused_run(Ctl& ctl, const ConfigStatus& status, Eigen::Index n, const StreamShape& sh, Bytes& in,
                 const char* spoilt) {
  using L = Law<Ctl>;
  ++g_stats.refused;
  const bool terminated = std::memchr(status.field, '\0', sizeof status.field) != nullptr &&
                          std::memchr(status.message, '\0', sizeof status.message) != nullptr;
  if (!terminated) violation("a ConfigStatus field or message is not NUL-terminated");
  if (status.code == ConfigCode::Ok || status.message[0] == '\0' || !names_a_field(status.field, L::model_reference)) {
    std::fprintf(stderr, "fuzz_step: spoilt %s, refused as \"%s: %s\"\n", spoilt, status.field, status.message);
    violation("a refused configuration does not name a configuration field");
  }
  if (ctl.configured()) violation("configure() refused the configuration but the controller is configured");
  Stream stream(sh, in.u64(), n);
  Eigen::VectorXd d(n), g(n), v0(n);
  const std::uint64_t before = ctl.counters().count(StepStatus::NotConfigured);
  if (in.percent(50)) ctl.engage();
  const int steps = 64;
  for (int k = 0; k < steps; ++k) {
    g_where.step = k;
    stream.advance();
    for (Eigen::Index i = 0; i < n; ++i) {
      d(i) = stream.next(stream.d[i], 1.0, 1.0, 0.0);
      g(i) = stream.next(stream.g[i], 10.0, 10.0, 0.0);
      v0(i) = stream.next(stream.v0[i], 10.0, 10.0, 0.0);
    }
    if (L::step(ctl, d, g, v0) != StepStatus::NotConfigured) violation("an unconfigured controller did not say so");
    if (!ctl.output().isZero(0)) violation("an unconfigured controller's output is not zero");
  }
  if (ctl.counters().count(StepStatus::NotConfigured) != before + steps) violation("NotConfigured miscounted");
  g_stats.status[static_cast<int>(StepStatus::NotConfigured)] += steps;
  g_stats.steps += steps;
}

// One run: configure from the bytes, then step the stream, checking every sample.
template <class Ctl, int N, int R, int P>
void run(Bytes& in, const StreamShape& sh, Eigen::Index n, Eigen::Index r, const RegressorLayout& layout) {
  using L = Law<Ctl>;
  using Scalar = typename Ctl::ParamVec::Scalar;
  ControllerConfig<N, R, P> law_cfg;
  double tracking_hz = 0.0;
  draw_config(in, sh, n, r, layout, L::model_reference, std::is_same<Scalar, float>::value, law_cfg, tracking_hz);
  const typename L::Config valid = L::make(law_cfg, tracking_hz);
  typename L::Config cfg = valid;
  const char* spoilt = in.below(7) == 0 ? L::spoil(in, cfg) : nullptr;
  const ControllerConfig<N, R, P>& c = L::law(cfg);
  Ctl ctl;
  if (spoilt != nullptr && in.percent(50) && !ctl.configure(valid))  // refused after a success
    violation("configure() refused a configuration the harness built as valid");
  const ConfigStatus status = ctl.configure(cfg);
  if (spoilt != nullptr) ++g_stats.spoilt;
  if (!status) {
    if (spoilt == nullptr) {
      std::fprintf(stderr, "fuzz_step: a valid configuration was refused: %s: %s\n", status.field, status.message);
      violation("configure() refused a configuration the harness built as valid");
    }
    refused_run(ctl, status, n, sh, in, spoilt);
    return;
  }
  if (spoilt != nullptr) ++g_stats.spoilt_accepted;

  Stream stream(sh, in.u64(), n);
  const bool start_engaged = in.percent(80);
  if (start_engaged) {
    ctl.engage();
    ++g_stats.engages;
  }
  bool seat_pending = start_engaged;

  using DofVec = Eigen::Matrix<double, N, 1>;
  DofVec d(n), g(n), v0(n);
  typename Ctl::ParamVec a_prev = ctl.estimates();
  typename Ctl::ActVec good_prev = ctl.last_good_output();
  StepCounters counted = ctl.counters();
  const double max_d = default_max_relative_displacement, max_g = default_max_geophone_velocity,
               max_v0 = default_max_base_velocity;

  // An accepted actuator range holds 0, the safe output (configure() refuses one that does not).
  if (!((c.output_min.array() <= 0.0).all() && (c.output_max.array() >= 0.0).all()))
    violation("configure() accepted an actuator range without 0, the safe output");
  for (long k = 0; k < sh.steps; ++k) {
    g_where.step = k;
    // Control events between samples.
    if (stream.rng.chance(sh.p_control)) {
      const int e = stream.rng.below(5);
      if (e <= 1) {
        if (!ctl.engaged()) seat_pending = true;
        ctl.engage();
        ++g_stats.engages;
      } else if (e <= 3) {
        ctl.disengage();
        seat_pending = false;
        ++g_stats.disengages;
      } else {
        ctl.reset();
        seat_pending = false;
        ++g_stats.resets;
        counted = ctl.counters();
        if (counted.steps != 0) violation("reset() did not clear the counters", static_cast<double>(counted.steps));
        if (!(ctl.estimates() == ctl.adaptation_law().initial_estimates()))
          violation("reset() did not restore a-hat(0)");
      }
      a_prev = ctl.estimates();
      good_prev = ctl.last_good_output();
    }

    stream.advance();
    for (Eigen::Index i = 0; i < n; ++i) {
      const double bd = bound_of(c.max_relative_displacement, i, max_d);
      const double bg = bound_of(c.max_geophone_velocity, i, max_g);
      d(i) = stream.next(stream.d[i], bd, bd * c.clip_fraction, 0.0);
      // A disconnected geophone: flat, or moving by less than the detector's range.
      const double flat = c.disconnect_samples > 0 ? 0.4 * c.disconnect_geophone_range : 0.0;
      g(i) = stream.next(stream.g[i], bg, bg * c.clip_fraction, flat);
      if (L::model_reference) v0(i) = stream.next(stream.v0[i], bound_of(c.max_base_velocity, i, max_v0), 0.0, 0.0);
    }

    const bool was_engaged = ctl.engaged();
#if defined(EIGEN_RUNTIME_NO_MALLOC)
    Eigen::internal::set_is_malloc_allowed(false);  // an Eigen heap allocation in step() asserts
#endif
    const StepStatus s = L::step(ctl, d, g, v0);
#if defined(EIGEN_RUNTIME_NO_MALLOC)
    Eigen::internal::set_is_malloc_allowed(true);
#endif
    const int si = static_cast<int>(s);
    if (si < 0 || si >= step_status_count) violation("step() returned a value outside StepStatus", si);
    ++g_stats.status[si];
    if (s == StepStatus::NotConfigured) violation("a configured controller returned NotConfigured");

    // The output: finite, inside the actuator range (the safe output too).
    const auto& u = ctl.output();
    for (Eigen::Index j = 0; j < u.size(); ++j) {
      const double uj = static_cast<double>(u(j));
      if (!std::isfinite(uj)) violation("output not finite", uj);
      if (uj < c.output_min(j)) violation("output below output_min", uj, c.output_min(j));
      if (uj > c.output_max(j)) violation("output above output_max", uj, c.output_max(j));
    }
    // a-hat: finite, inside its set.
    const auto& a = ctl.estimates();
    if (!a.allFinite()) violation("a-hat not finite");
    check_projection(ctl, c);
    if (!ctl.all_states_finite()) violation("a state is not finite");
    if (L::states_subnormal(ctl)) violation("a manifold / reference-model state is subnormal");

    // What each status promises.
    const bool fault = is_fault(s);
    // Recovering (recovery_samples after a sensor fault): engaged, at the safe output, a-hat held.
    const bool recovering = s == StepStatus::Recovering;
    if (recovering && !was_engaged) violation("Recovering from a disengaged controller");
    if (fault || recovering) {
      const bool hold = c.fault_output == FaultOutput::HoldLast;
      for (Eigen::Index j = 0; j < u.size(); ++j) {
        const Scalar expected = hold ? good_prev(j) : Scalar(0);
        if (!(u(j) == expected)) violation("a faulted sample's output is not the safe output", u(j), expected);
      }
    }
    if (s == StepStatus::Disengaged && !u.isZero(0)) violation("disengaged, but the output is not zero");
    const bool held = fault || recovering || s == StepStatus::Disengaged || !c.adaptation ||
                      (s == StepStatus::Saturated && c.freeze_adaptation_when_saturated);
    if (held && !(a == a_prev)) {
      // A second numeric fault in a row resets a-hat to a-hat(0) (README).
      if (!(s == StepStatus::NumericFault && a == ctl.adaptation_law().initial_estimates()))
        violation("a-hat moved on a sample that must hold it", si);
    }
    if ((s == StepStatus::Ok || s == StepStatus::Saturated) && !was_engaged)
      violation("Ok/Saturated from a disengaged controller", si);
    // Bumpless: sigma = 0 exactly on the first good sample after engage() (or after a refused one).
    if (s == StepStatus::Ok || s == StepStatus::Saturated) {
      if (seat_pending && !ctl.sigma().isZero(0))
        violation("sigma != 0 on the first good sample after a seat", static_cast<double>(ctl.sigma()(0)));
      seat_pending = false;
    } else if (s == StepStatus::NumericFault) {
      seat_pending = false;  // restored (seated) on the faulted sample itself
    } else if (fault && was_engaged && c.reseat_after_fault) {
      seat_pending = true;
    }

    // Counters: this step counted once, under its status.
    const StepCounters& now = ctl.counters();
    if (now.steps != counted.steps + 1) violation("counters().steps did not advance by one");
    for (int q = 0; q < step_status_count; ++q)
      if (now.samples[q] != counted.samples[q] + (q == si ? 1u : 0u)) violation("counters().samples miscounted", q);
    if (now.trips != counted.trips) {
      if (now.trips != counted.trips + 1 || ctl.engaged() || !fault) violation("a trip that did not disengage");
      if (!was_engaged) violation("a trip counted while the law was already disengaged");
      g_stats.trips += 1;
      seat_pending = false;
    }
    if (!ctl.engaged()) seat_pending = false;
    counted = now;
    a_prev = a;
    good_prev = ctl.last_good_output();
  }
  g_stats.steps += static_cast<std::uint64_t>(sh.steps);
}

RegressorLayout draw_layout(Bytes& in, Eigen::Index n) {
  RegressorLayout l;
  if (n > 1) {
    l.stiffness = static_cast<Structure>(in.below(3));
    l.damping = static_cast<Structure>(in.below(3));
    l.mass = static_cast<Structure>(in.below(3));
  }
  l.friction = n == 1 || !in.percent(20);
  return l;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  const int kind = in.below(kKinds);
  g_where.kind = kind;
  ++g_stats.runs[kind];
  ++g_stats.inputs;
  const StreamShape sh = draw_shape(in);
  if (sh.lsb > 0.0) ++g_stats.options[oQuantised];
  constexpr int X = Dynamic;
  if (kind < kDynCtlD) {  // fixed SDOF: the paper's layout (diagonal, friction), p = 4
    const RegressorLayout layout{};
    switch (kind) {
      case kCtlD: run<Controller<double, 1, 1, 4>, 1, 1, 4>(in, sh, 1, 1, layout); break;
      case kCtlF: run<Controller<float, 1, 1, 4>, 1, 1, 4>(in, sh, 1, 1, layout); break;
      case kMrcD: run<ModelReferenceController<double, 1, 1, 4>, 1, 1, 4>(in, sh, 1, 1, layout); break;
      default: run<ModelReferenceController<float, 1, 1, 4>, 1, 1, 4>(in, sh, 1, 1, layout); break;
    }
  } else {
    const Eigen::Index n = 1 + in.below(3), r = n + in.below(2);
    const RegressorLayout layout = draw_layout(in, n);
    switch (kind) {
      case kDynCtlD: run<Controller<double, X, X, X>, X, X, X>(in, sh, n, r, layout); break;
      case kDynCtlF: run<Controller<float, X, X, X>, X, X, X>(in, sh, n, r, layout); break;
      case kDynMrcD: run<ModelReferenceController<double, X, X, X>, X, X, X>(in, sh, n, r, layout); break;
      default: run<ModelReferenceController<float, X, X, X>, X, X, X>(in, sh, n, r, layout); break;
    }
  }
  ++g_where.input;
  return 0;
}

namespace {

// Every line starts with "fuzz_step: " (tests/test_cpp_suite.py repeats such lines in its summary).
template <std::size_t K>
void print_list(std::FILE* f, const char* title, const char* const* names, const std::uint64_t (&counts)[K]) {
  std::fprintf(f, "fuzz_step: %s:", title);
  for (std::size_t k = 0; k < K; ++k) std::fprintf(f, " %s %" PRIu64 "%s", names[k], counts[k], k + 1 < K ? "," : "\n");
}

void print_counts(std::FILE* f) {
  const Stats& s = g_stats;
  std::fprintf(f, "fuzz_step: %" PRIu64 " steps over %" PRIu64 " inputs; every invariant held\n", s.steps, s.inputs);
  print_list(f, "controllers", kKindNames, s.runs);
  const char* status_names[step_status_count];
  for (int k = 0; k < step_status_count; ++k) status_names[k] = to_string(static_cast<StepStatus>(k));
  print_list(f, "statuses", status_names, s.status);
  print_list(f, "hostile samples", kHostileNames, s.hostile);
  print_list(f, "episodes", kEpisodeNames, s.episodes);
  const char* const control_names[4] = {"engage", "disengage", "reset", "trips"};
  const std::uint64_t control[4] = {s.engages, s.disengages, s.resets, s.trips};
  print_list(f, "control", control_names, control);
  print_list(f, "configurations with", kOptionNames, s.options);
  std::fprintf(f,
               "fuzz_step: spoilt configurations: %" PRIu64 ", refused naming a field %" PRIu64
               ", still valid and run %" PRIu64 "\n",
               s.spoilt, s.refused, s.spoilt_accepted);
}

}  // namespace

#if !defined(SKYREACH_LIBFUZZER)
// The seeded driver: input k is 16..1040 bytes from splitmix64 seeded with (seed, k).
int main(int argc, char** argv) {
  std::uint64_t target = 10000000, seed = 1;
  long long replay = -1;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--steps") == 0)
      target = std::strtoull(argv[i + 1], nullptr, 10);
    else if (std::strcmp(argv[i], "--seed") == 0)
      seed = std::strtoull(argv[i + 1], nullptr, 10);
    else if (std::strcmp(argv[i], "--replay") == 0)
      replay = std::strtoll(argv[i + 1], nullptr, 10);
    else {
      std::fprintf(stderr, "usage: %s [--steps N] [--seed S] [--replay K]\n", argv[0]);
      return 2;
    }
  }
  static std::uint8_t buf[1040];
  for (std::uint64_t k = 0; replay >= 0 ? k <= static_cast<std::uint64_t>(replay) : g_stats.steps < target; ++k) {
    Rng r{seed * 0x9E3779B97F4A7C15ull + k};
    const std::size_t len = 16 + static_cast<std::size_t>(r.below(1025));
    for (std::size_t i = 0; i < len; ++i) buf[i] = static_cast<std::uint8_t>(r.next() >> 56);
    if (replay >= 0 && k != static_cast<std::uint64_t>(replay)) continue;
    g_where.input = k;
    LLVMFuzzerTestOneInput(buf, len);
  }
  print_counts(stdout);
  if (replay >= 0) return 0;
  // The run must have reached what it claims to cover: every controller type, every status,
  // every hostile value, episode and option, a trip and a refused configuration.
  int missing = 0;
  for (int k = 0; k < kKinds; ++k) missing += g_stats.runs[k] == 0;
  for (int k = 0; k < step_status_count; ++k) missing += g_stats.status[k] == 0;
  for (int k = 0; k < hHostile; ++k) missing += g_stats.hostile[k] == 0;
  for (int k = 0; k < eEpisodes; ++k) missing += g_stats.episodes[k] == 0;
  for (int k = 0; k < oOptions; ++k) missing += g_stats.options[k] == 0;
  missing += g_stats.trips == 0;
  missing += g_stats.refused == 0;
  if (missing != 0) {
    std::fprintf(stdout, "fuzz_step: FAILED: %d of the counts above are 0; the run did not cover them\n", missing);
    return 1;
  }
  return 0;
}
#else
// libFuzzer: the counts at exit.
namespace {
struct PrintAtExit {
  ~PrintAtExit() { print_counts(stderr); }
} g_print_at_exit;
}  // namespace
#endif
