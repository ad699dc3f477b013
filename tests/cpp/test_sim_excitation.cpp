// Base motion: the sine, the band-limited random process (rms, spectrum shape: not white,
// stationarity from the first sample), velocity = derivative of displacement, recorded data with
// spline-derived velocity, the ambient, seeds, the random-number source and validation.
#include <skyreach/sim/band_limited_noise.hpp>
#include <skyreach/sim/base_motion.hpp>
#include <skyreach/sim/excitation.hpp>
#include <skyreach/sim/hermite.hpp>
#include <skyreach/sim/random.hpp>

#include <cmath>
#include <complex>
#include <cstring>
#include <vector>

#include "check.hpp"
#include "status_checks.hpp"

using namespace skyreach;
using namespace skyreach::sim;

namespace {

// Welch estimate of the one-sided PSD of x at frequency f (Hann windows of L samples, 50 % overlap),
// by a direct DFT at f (complex exponential by recurrence, renormalised per segment).
double psd_at(const Eigen::VectorXd& x, double f, double fs, Eigen::Index L) {
  std::vector<double> win(static_cast<std::size_t>(L));
  double wsum = 0.0;
  for (Eigen::Index k = 0; k < L; ++k) {
    win[static_cast<std::size_t>(k)] = 0.5 - 0.5 * std::cos(2.0 * pi * static_cast<double>(k) / static_cast<double>(L));
    wsum += win[static_cast<std::size_t>(k)] * win[static_cast<std::size_t>(k)];
  }
  const std::complex<double> rot = std::polar(1.0, -2.0 * pi * f / fs);
  double acc = 0.0;
  int segments = 0;
  for (Eigen::Index s0 = 0; s0 + L <= x.size(); s0 += L / 2, ++segments) {
    std::complex<double> X = 0.0, e = 1.0;
    for (Eigen::Index k = 0; k < L; ++k, e *= rot) X += win[static_cast<std::size_t>(k)] * x(s0 + k) * e;
    acc += std::norm(X);
  }
  return 2.0 * acc / (segments * fs * wsum);
}

void test_sine() {
  ExcitationConfig c;  // 10 Hz, 5 um
  c.ambient_rms = 0.0;
  c.phase = 0.3;
  c.direction = Eigen::Vector2d(1.0, -0.5);
  Eigen::MatrixXd x, v;
  CHECK(c.validate(2, 1e4).ok());
  CHECK(generate_base_motion(c, 2, 1e4, 1000, 1, nullptr, nullptr, x, v).ok());
  CHECK_EQ(x.rows(), 1000);
  CHECK_EQ(x.cols(), 2);
  const double w = 2.0 * pi * 10.0;
  double err = 0.0;
  for (Eigen::Index k = 0; k < 1000; ++k) {
    const double t = static_cast<double>(k) / 1e4;
    err = std::max(err, std::abs(x(k, 0) - 5e-6 * std::sin(w * t + 0.3)));
    err = std::max(err, std::abs(v(k, 1) + 0.5 * 5e-6 * w * std::cos(w * t + 0.3)) / w);
  }
  CHECK(err < 1e-12 * 5e-6);  // sin/cos by rotation, re-anchored every 1024 samples (base_motion.hpp)
}

void test_random_band_and_rms() {
  const double fs = 1000.0;
  ExcitationConfig c;
  c.kind = ExcitationKind::Random;
  c.ambient_rms = 0.0;
  c.random_rms = 5e-6;
  c.band_low_hz = 2.0;
  c.band_high_hz = 40.0;
  CHECK(c.validate(1, fs).ok());
  Eigen::MatrixXd x, v;
  const Eigen::Index N = 2000000;  // 2000 s
  CHECK(generate_base_motion(c, 1, fs, N, 7, nullptr, nullptr, x, v).ok());
  const double rms = std::sqrt(x.col(0).squaredNorm() / static_cast<double>(N));
  CHECK_REL(rms, 5e-6, 0.02);
  CHECK_NEAR(x.col(0).mean(), 0.0, 0.02 * 5e-6);

  // Not white: the spectrum follows the shaping filter, flat in band, 80 dB/decade above and
  // 40 dB/decade below. Absolute level: the sampled process (noise held over each sample) has
  // PSD = rms^2 shape(f) sinc^2(f/fs) / integral of shape sinc^2. Welch estimates with 10 s windows
  // (0.1 Hz), ~400 averages, and 9 bins 0.2 Hz apart averaged: ~2 % scatter.
  BandLimitedNoise shape;
  shape.configure(2.0, 40.0, 5e-6, fs);
  auto sinc2 = [fs](double f) {
    const double a = pi * f / fs;
    return std::pow(std::sin(a) / a, 2);
  };
  double norm = 0.0;
  for (double f = 0.0005; f < fs / 2; f += 0.001) norm += shape.shape(f) * sinc2(f) * 0.001;
  const Eigen::VectorXd xs = x.col(0);
  const Eigen::Index L = 10000;
  auto averaged = [&](double f, bool model) {
    double acc = 0.0;
    for (int j = -4; j <= 4; ++j) {
      const double fj = f + 0.2 * j;
      acc += model ? 25e-12 * shape.shape(fj) * sinc2(fj) / norm : psd_at(xs, fj, fs, L);
    }
    return acc / 9.0;
  };
  for (double f : {5.0, 10.0, 20.0, 60.0}) CHECK_REL(averaged(f, false), averaged(f, true), 0.1);
  const double in_band = psd_at(xs, 10.0, fs, L);
  CHECK(psd_at(xs, 0.2, fs, L) < 1e-3 * in_band);    // 40 dB/decade below 2 Hz: ~1e-4
  CHECK(psd_at(xs, 200.0, fs, L) < 1e-4 * in_band);  // 80 dB/decade above 40 Hz: ~4e-6
  CHECK_NEAR(shape.shape(2.0), 0.5, 1e-3);           // -3 dB at both band edges
  CHECK_NEAR(shape.shape(40.0), 0.5, 1e-3);
}

// The velocity is an exact read-out of the shaping filter's state: cv = cd A and cd B = 0 (no noise
// feeds the displacement's derivative), and, with the fourth-order low-pass, cv B = 0 too (the
// acceleration is continuous).
void test_random_readouts() {
  BandLimitedNoise p;
  p.configure(2.0, 40.0, 5e-6, 1e4);
  CHECK_NEAR((p.displacement_readout() * p.A() - p.velocity_readout()).cwiseAbs().maxCoeff(), 0.0, 1e-9);
  CHECK_EQ(p.displacement_readout().dot(p.B()), 0.0);
  CHECK_EQ(p.velocity_readout().dot(p.B()), 0.0);
}

// Velocity is the derivative of displacement, at the simulator's 10 kHz: central differences agree
// to (w T)^2 / 6 (1e-4 at 40 Hz).
void test_random_derivative() {
  const double fs = 1e4, T = 1.0 / fs;
  ExcitationConfig c;
  c.kind = ExcitationKind::Random;  // 5 um rms, 2-40 Hz, plus the 1-200 Hz ambient
  Eigen::MatrixXd x, v;
  const Eigen::Index N = 200000;
  CHECK(generate_base_motion(c, 1, fs, N, 11, nullptr, nullptr, x, v).ok());
  double e2 = 0.0, v2 = 0.0;
  for (Eigen::Index k = 1; k + 1 < N; ++k) {
    const double d = (x(k + 1, 0) - x(k - 1, 0)) / (2.0 * T);
    e2 += (d - v(k, 0)) * (d - v(k, 0));
    v2 += v(k, 0) * v(k, 0);
  }
  CHECK(std::sqrt(e2 / v2) < 1e-3);
}

// Stationary from the first sample: x(0) over many seeds has the process variance.
void test_stationary_start() {
  ExcitationConfig c;
  c.kind = ExcitationKind::Random;
  c.ambient_rms = 0.0;
  double s2 = 0.0;
  const int seeds = 2000;
  Eigen::MatrixXd x, v;
  for (int s = 0; s < seeds; ++s) {
    CHECK(generate_base_motion(c, 1, 1e4, 2, static_cast<std::uint64_t>(s), nullptr, nullptr, x, v).ok());
    s2 += x(0, 0) * x(0, 0);
  }
  CHECK_REL(std::sqrt(s2 / seeds), c.random_rms, 0.05);
}

void test_ambient_and_seeds() {
  ExcitationConfig c;
  c.kind = ExcitationKind::None;  // ambient only
  c.ambient_rms = 2e-8;
  Eigen::MatrixXd x, v, x2, v2, x3, v3;
  const Eigen::Index N = 200000;
  CHECK(generate_base_motion(c, 2, 1e4, N, 3, nullptr, nullptr, x, v).ok());
  CHECK(generate_base_motion(c, 2, 1e4, N, 3, nullptr, nullptr, x2, v2).ok());
  CHECK(generate_base_motion(c, 2, 1e4, N, 4, nullptr, nullptr, x3, v3).ok());
  for (Eigen::Index i = 0; i < 2; ++i)
    CHECK_REL(std::sqrt(x.col(i).squaredNorm() / static_cast<double>(N)), 2e-8, 0.05);
  CHECK(x == x2 && v == v2);                     // same seed, same record
  CHECK((x - x3).cwiseAbs().maxCoeff() > 1e-9);  // another seed, another record
  // Independent per DOF.
  const double corr = x.col(0).dot(x.col(1)) / (x.col(0).norm() * x.col(1).norm());
  CHECK(std::abs(corr) < 0.1);
  // The ambient adds to a sine; the sine's realisation is unchanged by it.
  ExcitationConfig s;
  s.ambient_rms = 0.0;
  Eigen::MatrixXd xs, vs, xa, va;
  CHECK(generate_base_motion(s, 1, 1e4, 1000, 5, nullptr, nullptr, xs, vs).ok());
  s.ambient_rms = 2e-8;
  CHECK(generate_base_motion(s, 1, 1e4, 1000, 5, nullptr, nullptr, xa, va).ok());
  CHECK((xa - xs).cwiseAbs().maxCoeff() > 1e-10);
  CHECK((xa - xs).cwiseAbs().maxCoeff() < 2e-7);
}

void test_recorded() {
  const double fs = 1e4, w = 2.0 * pi * 7.0;
  const Eigen::Index N = 5000;
  Eigen::MatrixXd rec(N, 1);
  for (Eigen::Index k = 0; k < N; ++k) rec(k, 0) = 3e-6 * std::sin(w * static_cast<double>(k) / fs + 0.2);
  ExcitationConfig c;
  c.kind = ExcitationKind::Recorded;
  c.ambient_rms = 0.0;
  c.direction = Eigen::Vector2d(1.0, 2.0);
  Eigen::MatrixXd x, v;
  CHECK(generate_base_motion(c, 2, fs, 0, 1, &rec, nullptr, x, v).ok());
  CHECK_EQ(x.rows(), N);
  double err = 0.0;
  for (Eigen::Index k = 0; k < N; ++k) {
    const double vt = 3e-6 * w * std::cos(w * static_cast<double>(k) / fs + 0.2);
    err = std::max(err, std::abs(v(k, 0) - vt));
    CHECK_EQ(x(k, 1), 2.0 * rec(k, 0));
  }
  CHECK(err < 1e-8 * 3e-6 * w);  // spline slopes, including the ends
  CHECK_REL(v(100, 1), 2.0 * v(100, 0), 1e-14);
  // A given velocity is used as is.
  Eigen::MatrixXd rv = Eigen::MatrixXd::Constant(N, 1, 1.5);
  CHECK(generate_base_motion(c, 2, fs, 0, 1, &rec, &rv, x, v).ok());
  CHECK_EQ(v(17, 0), 1.5);
  // Shape errors name the array.
  Eigen::MatrixXd bad(N, 3);
  bad.setZero();
  ConfigStatus s = generate_base_motion(c, 2, fs, 0, 1, &bad, nullptr, x, v);
  CHECK(!s.ok() && std::strcmp(s.field, "base_displacement") == 0);
  Eigen::MatrixXd badv(N - 1, 1);
  badv.setZero();
  s = generate_base_motion(c, 2, fs, 0, 1, &rec, &badv, x, v);
  CHECK(!s.ok() && std::strcmp(s.field, "base_velocity") == 0);
  s = generate_base_motion(c, 2, fs, 0, 1, nullptr, nullptr, x, v);
  CHECK(!s.ok() && std::strcmp(s.field, "base_displacement") == 0);
}

void test_hermite() {
  // Exact for cubics; (w T)^4/384 for a sine.
  HermiteSegment h;
  auto p = [](double t) { return 1.0 + 2.0 * t - 3.0 * t * t + 0.5 * t * t * t; };
  auto dp = [](double t) { return 2.0 - 6.0 * t + 1.5 * t * t; };
  const double T = 0.3;
  h.fit(p(0.0), dp(0.0), p(T), dp(T), T);
  for (double tau : {0.0, 0.25, 0.5, 0.9, 1.0}) {
    CHECK_NEAR(h.position(tau), p(tau * T), 1e-14);
    CHECK_NEAR(h.velocity(tau), dp(tau * T), 1e-13);
  }
  const double w = 2.0 * pi * 10.0, Ts = 1e-4;
  h.fit(0.0, w, std::sin(w * Ts), w * std::cos(w * Ts), Ts);
  CHECK(std::abs(h.position(0.5) - std::sin(w * Ts / 2)) < std::pow(w * Ts, 4) / 384.0 * 1.01);
}

void test_normal_source() {
  NormalSource a(42), b(42), c(43);
  double s1 = 0.0, s2 = 0.0, s4 = 0.0;
  const int n = 1000000;
  bool same = true, differs = false;
  for (int i = 0; i < n; ++i) {
    const double x = a.normal();
    same = same && (x == b.normal());
    differs = differs || (x != c.normal());
    s1 += x;
    s2 += x * x;
    s4 += x * x * x * x;
  }
  CHECK(same);
  CHECK(differs);
  CHECK_NEAR(s1 / n, 0.0, 5.0 / std::sqrt(n));
  CHECK_NEAR(s2 / n, 1.0, 5.0 * std::sqrt(2.0 / n));
  CHECK_NEAR(s4 / n, 3.0, 5.0 * std::sqrt(96.0 / n));  // Gaussian kurtosis
  CHECK(stream_seed(1, 1) != stream_seed(1, 2));
  CHECK(stream_seed(1, 1) != stream_seed(2, 1));
  // The normals' distribution beyond the moments: the fraction beyond 2 sigma and beyond the
  // ziggurat's base edge r = 3.44 (where the tail algorithm takes over), 2 P(Z > z).
  {
    NormalSource t(17);
    const long m = 4000000;
    long beyond2 = 0, beyond_r = 0;
    for (long k = 0; k < m; ++k) {
      const double x = std::abs(t.normal());
      beyond2 += x > 2.0;
      beyond_r += x > 3.442619855899;
    }
    const double p2 = std::erfc(2.0 / std::sqrt(2.0)), pr = std::erfc(3.442619855899 / std::sqrt(2.0));
    CHECK_NEAR(static_cast<double>(beyond2) / m, p2, 5.0 * std::sqrt(p2 / m));
    CHECK_NEAR(static_cast<double>(beyond_r) / m, pr, 5.0 * std::sqrt(pr / m));
  }
}

using skyreach_test::refused_on;

void test_validation() {
  ExcitationConfig c;
  CHECK(c.validate(1, 1e4).ok());
  c.frequency_hz = 2000.0;  // above fs/10
  CHECK(refused_on(c.validate(1, 1e4), "excitation.frequency_hz"));
  c = ExcitationConfig{};
  c.amplitude = -1.0;
  CHECK(refused_on(c.validate(1, 1e4), "excitation.amplitude"));
  c = ExcitationConfig{};
  c.kind = ExcitationKind::Random;
  c.band_high_hz = 1.0;
  CHECK(refused_on(c.validate(1, 1e4), "excitation.band_high_hz"));
  c.band_high_hz = 40.0;
  c.band_low_hz = 0.0;
  CHECK(refused_on(c.validate(1, 1e4), "excitation.band_low_hz"));
  c.band_low_hz = 2.0;
  c.random_rms = -1.0;
  CHECK(refused_on(c.validate(1, 1e4), "excitation.random_rms"));
  c = ExcitationConfig{};
  c.kind = ExcitationKind::Sine;
  c.band_high_hz = 1.0;  // unused by the sine: accepted
  CHECK(c.validate(1, 1e4).ok());
  c.band_high_hz = std::nan("");  // but never NaN
  CHECK(refused_on(c.validate(1, 1e4), "excitation.band_high_hz"));
  c = ExcitationConfig{};
  c.ambient_high_hz = 5000.0;
  CHECK(refused_on(c.validate(1, 1e4), "excitation.ambient_high_hz"));
  c.ambient_rms = 0.0;  // no ambient: its band is unused
  CHECK(c.validate(1, 1e4).ok());
  c = ExcitationConfig{};
  c.direction = Eigen::Vector3d(1, 1, 1);
  CHECK(refused_on(c.validate(2, 1e4), "excitation.direction"));
  c = ExcitationConfig{};
  c.kind = static_cast<ExcitationKind>(9);
  CHECK(refused_on(c.validate(1, 1e4), "excitation.kind"));
  ExcitationKind k = ExcitationKind::None;
  CHECK(parse_excitation_kind("random", k) && k == ExcitationKind::Random);
  CHECK(!parse_excitation_kind("white", k));
}

}  // namespace

int main() {
  test_sine();
  test_random_band_and_rms();
  test_random_readouts();
  test_random_derivative();
  test_stationary_start();
  test_ambient_and_seeds();
  test_recorded();
  test_hermite();
  test_normal_source();
  test_validation();
  return check_summary("test_sim_excitation");
}
