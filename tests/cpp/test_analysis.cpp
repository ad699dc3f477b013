// Offline analysis (analysis/*.hpp) on cases with known answers: the FFT against a direct sum, the
// Welch PSD of a tone (peak height, Parseval), H1 and coherence of known filters driven by white
// noise, the eq. (14) Gram matrix of constructed signals with known column angles, settling of an
// exponential and windowed rms of a step. scipy agreement is tested in tests/python/test_analysis_scipy.py.
#include <cmath>
#include <complex>
#include <cstring>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>

#include <skyreach/analysis/analysis.hpp>
#include <skyreach/skyhook_target.hpp>

#include "check.hpp"

using namespace skyreach;
using namespace skyreach::analysis;

namespace {

const double two_pi = 2.0 * pi;

// Direct DFT with each phase reduced exactly, (k n) mod N, before the cosine.
std::vector<std::complex<double>> direct_dft(const std::vector<std::complex<double>>& x) {
  const long long N = static_cast<long long>(x.size());
  std::vector<std::complex<double>> X(x.size());
  for (long long k = 0; k < N; ++k) {
    std::complex<double> acc = 0.0;
    for (long long n = 0; n < N; ++n) {
      const double a = -two_pi * static_cast<double>((k * n) % N) / static_cast<double>(N);
      acc += x[static_cast<std::size_t>(n)] * std::complex<double>(std::cos(a), std::sin(a));
    }
    X[static_cast<std::size_t>(k)] = acc;
  }
  return X;
}

void fft_matches_direct_sum() {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  for (Eigen::Index n : {1, 2, 3, 5, 8, 12, 97, 100, 256, 1000, 1024, 1536}) {
    std::vector<std::complex<double>> x(static_cast<std::size_t>(n));
    for (auto& v : x) v = {g(rng), g(rng)};
    const auto X = direct_dft(x);
    Fft fft(n);
    std::vector<std::complex<double>> y = x;
    fft.forward(y.data());
    double err = 0.0, scale = 0.0;
    for (std::size_t k = 0; k < x.size(); ++k) {
      err = std::fmax(err, std::abs(y[k] - X[k]));
      scale = std::fmax(scale, std::abs(X[k]));
    }
    CHECK(err <= 1e-13 * scale);  // a few ulps of max|X| times log2 of the transform length
    // A plan is reusable: a second transform of the same data gives the same result.
    std::vector<std::complex<double>> z = x;
    fft.forward(z.data());
    CHECK(std::memcmp(z.data(), y.data(), y.size() * sizeof y[0]) == 0);
    // A real sequence (even N through the half-length transform, odd N through the full one) gives
    // the first N/2 + 1 bins of the same DFT.
    std::vector<double> re(static_cast<std::size_t>(n));
    std::vector<std::complex<double>> rc(static_cast<std::size_t>(n));
    for (std::size_t k = 0; k < re.size(); ++k) re[k] = x[k].real(), rc[k] = {x[k].real(), 0.0};
    const auto R = direct_dft(rc);
    RealFft rfft(n);
    std::vector<std::complex<double>> half(static_cast<std::size_t>(rfft.bins()));
    rfft.forward(re.data(), half.data());
    double rerr = 0.0, rscale = 0.0;
    for (std::size_t k = 0; k < half.size(); ++k) {
      rerr = std::fmax(rerr, std::abs(half[k] - R[k]));
      rscale = std::fmax(rscale, std::abs(R[k]));
    }
    CHECK_EQ(rfft.bins(), n / 2 + 1);
    CHECK(rerr <= 1e-13 * rscale);
  }
}

// A bin-centred tone A sin(2 pi f0 t): P(f0) = A^2 L / (3 fs) with a periodic Hann window (|X| = A L/4,
// sum w^2 = 3L/8, one-sided factor 2), its neighbours a quarter of that, and the integral of the PSD
// is the mean square A^2/2 (Parseval; exact because w^2 has no content at 2 f0).
void psd_of_a_tone() {
  const double fs = 1000.0, A = 0.3;
  const Eigen::Index L = 500, N = 20000;  // bins every 2 Hz; L is not a power of two (Bluestein)
  const double f0 = 62.0;
  Eigen::VectorXd x(N);
  for (Eigen::Index k = 0; k < N; ++k) x(k) = A * std::sin(two_pi * f0 * static_cast<double>(k) / fs + 0.4);
  RealSpectrum p;
  WelchOptions o;
  o.nperseg = L;
  CHECK(welch(x, fs, o, p).ok());
  CHECK_EQ(p.frequencies.size(), L / 2 + 1);
  CHECK_EQ(p.segments, (N - L / 2) / (L / 2));
  Eigen::Index peak = 0;
  p.values.col(0).maxCoeff(&peak);
  CHECK_NEAR(p.frequencies(peak), f0, 0.0);
  CHECK_REL(p.values(peak, 0), A * A * static_cast<double>(L) / (3.0 * fs), 1e-12);
  CHECK_REL(p.values(peak - 1, 0), 0.25 * p.values(peak, 0), 1e-12);
  CHECK_REL(p.values(peak + 1, 0), 0.25 * p.values(peak, 0), 1e-12);
  const double df = fs / static_cast<double>(L);
  CHECK_REL(p.values.col(0).sum() * df, A * A / 2.0, 1e-12);
}

// Parseval for any record and any nfft: sum_k P_k fs/nfft = mean over segments of sum w^2 x^2 / sum w^2.
void parseval_for_noise_with_zero_padding() {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 2.0);
  const double fs = 250.0;
  const Eigen::Index N = 3001, L = 300, O = 100, nfft = 777;  // odd nfft: no Nyquist bin
  Eigen::MatrixXd x(N, 2);
  for (Eigen::Index k = 0; k < N; ++k) x(k, 0) = g(rng), x(k, 1) = 1.5 + 0.01 * static_cast<double>(k) + g(rng);
  WelchOptions o;
  o.nperseg = L;
  o.noverlap = O;
  o.nfft = nfft;
  o.detrend = Detrend::None;
  RealSpectrum p;
  CHECK(welch(x, fs, o, p).ok());
  const Eigen::VectorXd w = hann_window(L);
  const Eigen::Index S = (N - O) / (L - O);
  CHECK_EQ(p.segments, S);
  for (Eigen::Index j = 0; j < 2; ++j) {
    double expect = 0.0;
    for (Eigen::Index s = 0; s < S; ++s)
      expect += (w.array() * x.col(j).segment(s * (L - O), L).array()).matrix().squaredNorm() / w.squaredNorm();
    expect /= static_cast<double>(S);
    CHECK_REL(p.values.col(j).sum() * fs / static_cast<double>(nfft), expect, 1e-12);
  }
  // Linear detrend removes a ramp entirely, constant detrend a constant.
  Eigen::VectorXd ramp(N), level = Eigen::VectorXd::Constant(N, 4.0);
  for (Eigen::Index k = 0; k < N; ++k) ramp(k) = 2.0 - 0.5 * static_cast<double>(k);
  o.detrend = Detrend::Linear;
  CHECK(welch(ramp, fs, o, p).ok());
  CHECK(p.values.maxCoeff() < 1e-20);
  o.detrend = Detrend::Constant;
  CHECK(welch(level, fs, o, p).ok());
  CHECK(p.values.maxCoeff() < 1e-25);
}

// H1 of white noise through known filters. With a noise-free output the only error is the filter's
// memory crossing segment edges, so a 3-tap FIR is recovered to ~1e-3 and the coherence is ~1; with
// noise on the output the scatter of H1 and of the coherence is the textbook one.
void transfer_function_of_known_filters() {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  const double fs = 2000.0;
  const Eigen::Index N = 400000, L = 2000;
  Eigen::VectorXd x(N);
  for (Eigen::Index k = 0; k < N; ++k) x(k) = g(rng);
  // y0: FIR 0.5 + 0.3 z^-1 + 0.1 z^-2 (|B| >= 0.3); y1: IIR (1 - a) / (1 - a z^-1), a = 0.8; y2: y0 + white noise.
  const double b0 = 0.5, b1 = 0.3, b2 = 0.1, a = 0.8, noise = 0.25;
  Eigen::MatrixXd y(N, 3);
  double state = 0.0;
  for (Eigen::Index k = 0; k < N; ++k) {
    y(k, 0) = b0 * x(k) + (k >= 1 ? b1 * x(k - 1) : 0.0) + (k >= 2 ? b2 * x(k - 2) : 0.0);
    state = a * state + (1.0 - a) * x(k);
    y(k, 1) = state;
    y(k, 2) = y(k, 0) + noise * g(rng);
  }
  WelchOptions o;
  o.nperseg = L;
  TransferFunctionEstimate e;
  CHECK(transfer_function(x, y, fs, o, e).ok());
  CHECK_EQ(e.response.rows(), L / 2 + 1);
  CHECK_EQ(e.response.cols(), 3);
  CHECK_EQ(e.input_psd.cols(), 1);
  // With noise on y the error is random. Bendat & Piersol's large-sample results for n_d independent
  // averages (50%-overlapped Hann segments: n_d = S / 1.056): |H1 - H| / |H| is complex Gaussian with
  // variance (1 - g) / (g n_d), mean sqrt(pi/4) times its rms; the coherence estimate has standard
  // deviation sqrt(2) sqrt(g) (1 - g) / sqrt(n_d), mean absolute error sqrt(2/pi) times that, where g is
  // the true coherence |B|^2 / (|B|^2 + noise^2) (unit input variance).
  const double n_d = static_cast<double>(e.segments) / 1.056;
  double err_fir = 0.0, err_iir = 0.0, coh_fir = 1.0, err_noisy = 0.0, coh_err = 0.0, pred_h = 0.0, pred_c = 0.0;
  for (Eigen::Index k = 1; k < e.frequencies.size() - 1; ++k) {
    const double w = two_pi * e.frequencies(k) / fs;
    const std::complex<double> z1 = std::polar(1.0, -w);
    const std::complex<double> h_fir = b0 + b1 * z1 + b2 * z1 * z1;
    const std::complex<double> h_iir = (1.0 - a) / (1.0 - a * z1);
    err_fir = std::fmax(err_fir, std::abs(e.response(k, 0) - h_fir) / std::abs(h_fir));
    err_iir = std::fmax(err_iir, std::abs(e.response(k, 1) - h_iir) / std::abs(h_iir));
    coh_fir = std::fmin(coh_fir, e.coherence(k, 0));
    err_noisy += std::abs(e.response(k, 2) - h_fir) / std::abs(h_fir);
    // Coherence of a filtered input plus independent noise: |B|^2 / (|B|^2 + noise^2) (unit input variance).
    const double gamma = std::norm(h_fir) / (std::norm(h_fir) + noise * noise);
    coh_err += std::abs(e.coherence(k, 2) - gamma);
    pred_h += std::sqrt(pi / 4.0 * (1.0 - gamma) / (gamma * n_d));
    pred_c += std::sqrt(2.0 / pi) * std::sqrt(2.0 * gamma) * (1.0 - gamma) / std::sqrt(n_d);
  }
  const double bins = static_cast<double>(e.frequencies.size() - 2);
  std::printf("H1: FIR max rel err %.3g, IIR %.3g, min coherence %.6f; noisy FIR mean rel err %.3g "
              "(predicted %.3g), mean |coherence - expected| %.3g (predicted %.3g), %d segments\n",
              err_fir, err_iir, coh_fir, err_noisy / bins, pred_h / bins, coh_err / bins, pred_c / bins,
              static_cast<int>(e.segments));
  // Noise-free: only the impulse response leaking across segment edges (damped by the Hann window's
  // zero ends) biases H1; relative to |H| that is largest where |H| is smallest (the IIR's Nyquist
  // gain is 1/9 of its DC gain, its time constant 1/(1 - a) = 5 samples). Measured 6e-4 and 4e-3.
  CHECK(err_fir < 2e-3);
  CHECK(err_iir < 1e-2);
  CHECK(coh_fir > 0.999);
  // Means over ~1000 bins (about 500 independent: neighbouring Hann bins are correlated): a few percent
  // of scatter, so within 15% of the prediction.
  CHECK(std::abs(err_noisy / pred_h - 1.0) < 0.15);
  CHECK(std::abs(coh_err / pred_c - 1.0) < 0.15);

  // csd and coherence are the same numbers as the transfer-function estimate's parts.
  ComplexSpectrum c;
  RealSpectrum coh;
  CHECK(csd(x, y, fs, o, c).ok());
  CHECK(coherence(x, y, fs, o, coh).ok());
  CHECK((c.values - e.cross_psd).cwiseAbs().maxCoeff() == 0.0);
  CHECK((coh.values - e.coherence).cwiseAbs().maxCoeff() == 0.0);

  // A band keeps the bins in [f_lo, f_hi] (bins every 1 Hz here).
  TransferFunctionEstimate band;
  CHECK(in_band(e, 8.0, 12.0, band).ok());
  CHECK_EQ(band.frequencies.size(), 5);
  CHECK_NEAR(band.frequencies(0), 8.0, 1e-12);
  CHECK(band.response.col(1) == e.response.col(1).segment(8, 5));
  BinRange r;
  CHECK(!band_bins(e.frequencies, 8.2, 8.7, r).ok());
  CHECK(!band_bins(e.frequencies, 12.0, 8.0, r).ok());
}

void spectral_errors_name_the_argument() {
  Eigen::VectorXd x = Eigen::VectorXd::Ones(100), y = Eigen::VectorXd::Ones(99);
  Eigen::MatrixXd three = Eigen::MatrixXd::Ones(100, 3), two = Eigen::MatrixXd::Ones(100, 2);
  RealSpectrum p;
  TransferFunctionEstimate e;
  WelchOptions o;
  o.nperseg = 101;
  CHECK(std::strcmp(welch(x, 10.0, o, p).field, "nperseg") == 0);
  o.nperseg = 1;
  CHECK(std::strcmp(welch(x, 10.0, o, p).field, "nperseg") == 0);
  o.nperseg = 50;
  o.noverlap = 50;
  CHECK(std::strcmp(welch(x, 10.0, o, p).field, "noverlap") == 0);
  o.noverlap = -1;
  o.nfft = 49;
  CHECK(std::strcmp(welch(x, 10.0, o, p).field, "nfft") == 0);
  o.nfft = -1;
  CHECK(std::strcmp(welch(x, 0.0, o, p).field, "fs") == 0);
  CHECK(std::strcmp(transfer_function(x, y, 10.0, o, e).field, "y") == 0);
  CHECK(std::strcmp(transfer_function(two, three, 10.0, o, e).field, "x") == 0);
  x(17) = std::nan("");
  const ConfigStatus s = welch(x, 10.0, o, p);
  CHECK(std::strcmp(s.field, "x") == 0 && std::strstr(s.message, "sample 17") != nullptr);
}

// Gram matrix of eq. (14) for a 10 Hz record whose columns have known angles: d = sin(wt),
// d' = sin(wt + 30 deg), mass signal = the high-pass -kbar s/(s + cbar) of d in steady state (phase
// lead atan(cbar/w) over -kbar d: the angle between the K and M columns, 9.5 deg for the paper's target
// at 10 Hz), friction sgn of a cosine. Whole periods per window make the sums exact.
void gram_of_constructed_signals() {
  const double fs = 10000.0, f = 10.0, w = two_pi * f, phi = pi / 6.0;
  const SkyhookTarget target = SkyhookTarget::from_hz(1.2, 0.7);
  const double kbar = target.kbar(), cbar = target.cbar(), lead = std::atan(cbar / w);
  const double gain = kbar * w / std::hypot(w, cbar);
  const Eigen::Index N = 60000;  // 6 s
  Eigen::MatrixXd d(N, 1), dd(N, 1), m(N, 1), fr(N, 1);
  for (Eigen::Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) / fs;
    d(k) = std::sin(w * t);
    dd(k) = std::sin(w * t + phi);
    m(k) = -gain * std::sin(w * t + lead);
    fr(k) = std::cos(w * t + 0.1) >= 0.0 ? 1.0 : -1.0;
  }
  const RegressorLayout layout{};  // SDOF: a = [k, c, m, f]
  GramWindows g;
  CHECK(excitation_gram({d, dd, m, fr}, layout, fs, 1.0, 2.0, 0, g).ok());
  CHECK_EQ(g.gram.size(), 2u);  // [1, 3) and [3, 5); [5, 7) does not fit in 6 s
  CHECK(g.parameter_names == std::vector<std::string>({"k", "c", "m", "f"}));
  const Eigen::MatrixXd& G = g.gram[0];
  CHECK_REL(G(0, 0), 1.0, 1e-12);              // integral of sin^2 over 2 s
  CHECK_REL(G(3, 3), 2.0, 1e-15);              // sgn^2 = 1 over 2 s, as the paper's G_44 = 2.0
  CHECK_REL(G(0, 1), std::cos(phi), 1e-12);
  CHECK_REL(G(0, 2), -gain * std::cos(lead), 1e-12);
  CHECK_NEAR((G - G.transpose()).cwiseAbs().maxCoeff(), 0.0, 0.0);
  CHECK_NEAR(g.angle_deg[0](0, 1), 30.0, 1e-9);
  CHECK_NEAR(g.angle_deg[0](0, 2), lead * 180.0 / pi, 1e-9);
  CHECK(std::abs(lead * 180.0 / pi - 9.537) < 1e-3);
  CHECK_NEAR(g.angle_deg[0](1, 0), 30.0, 1e-9);
  CHECK_NEAR(g.angle_deg[0](2, 2), 0.0, 0.0);
  CHECK_NEAR(g.correlation[0](0, 1), std::cos(phi), 1e-12);
  // The singular values are G's eigenvalues. Three columns at one frequency span only {sin, cos}, so
  // G has rank 3: one singular value is zero up to rounding and the condition number is beyond 1e12,
  // the paper's "singular values 2.0, 8.64e-8, 7.18e-8, and 0".
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(G);
  for (int i = 0; i < 3; ++i) CHECK_NEAR(g.singular_values(0, i), eig.eigenvalues()(3 - i), 1e-12 * eig.eigenvalues()(3));
  CHECK(g.singular_values(0, 3) < 1e-12 * g.singular_values(0, 0));
  CHECK(g.condition_number(0) > 1e12);
  CHECK(g.correlation_condition_number(0) > 1e12);
  // A zero column makes its angles and the correlation NaN; a second frequency makes G regular.
  RegressorLayout no_m{};
  const Eigen::MatrixXd zero_m = Eigen::MatrixXd::Zero(N, 1);
  CHECK(excitation_gram({d, dd, zero_m, fr}, no_m, fs, 1.0, 2.0, 1, g).ok());
  CHECK(std::isnan(g.angle_deg[0](0, 2)) && std::isnan(g.correlation_condition_number(0)));  // zero column
  GramWindows kcf;
  Eigen::MatrixXd m2(N, 1);  // a mass column at 20 Hz: a fourth independent direction
  for (Eigen::Index k = 0; k < N; ++k) m2(k) = std::sin(2.0 * w * static_cast<double>(k) / fs);
  CHECK(excitation_gram({d, dd, m2, fr}, no_m, fs, 1.0, 2.0, 1, kcf).ok());
  const Eigen::MatrixXd& H = kcf.gram[0];
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eh(H);
  CHECK(eh.eigenvalues()(0) > 1e-3);
  CHECK_REL(kcf.condition_number(0), eh.eigenvalues()(3) / eh.eigenvalues()(0), 1e-9);
  // Exactly collinear columns (m = -kbar d): angle 0 up to acos's conditioning at 1 (sqrt(2 eps) rad),
  // and a singular G (condition number beyond 1e12).
  const Eigen::MatrixXd m_collinear = -kbar * d;
  CHECK(excitation_gram({d, dd, m_collinear, fr}, layout, fs, 1.0, 2.0, 1, g).ok());
  CHECK_NEAR(g.angle_deg[0](0, 2), 0.0, 1e-5);
  CHECK(g.correlation_condition_number(0) > 1e12);
  // Consecutive windows partition the record: their Grams add up to the Gram of the union.
  GramWindows two, one;
  CHECK(excitation_gram({d, dd, m, fr}, layout, fs, 0.5, 2.5, 2, two).ok());
  CHECK(excitation_gram({d, dd, m, fr}, layout, fs, 0.5, 5.0, 1, one).ok());
  CHECK(((two.gram[0] + two.gram[1]) - one.gram[0]).cwiseAbs().maxCoeff() <= 1e-12 * one.gram[0].cwiseAbs().maxCoeff());
  CHECK_NEAR(two.t_last(1), 5.5, 1e-15);
  // Friction off: three parameters, the friction record is not needed.
  RegressorLayout no_f{};
  no_f.friction = false;
  CHECK(excitation_gram({d, dd, m, Eigen::MatrixXd()}, no_f, fs, 0.0, 2.0, 3, g).ok());
  CHECK_EQ(g.gram[0].rows(), 3);
  // Errors name the argument.
  CHECK(std::strcmp(excitation_gram({d, dd, m, fr}, layout, fs, 1.0, 2.0, 3, g).field, "count") == 0);
  CHECK(std::strcmp(excitation_gram({d, dd, m, fr}, layout, fs, 7.0, 2.0, 1, g).field, "start") == 0);
  CHECK(std::strcmp(excitation_gram({d, dd, m, fr}, layout, fs, 0.0, -2.0, 1, g).field, "window") == 0);
  CHECK(std::strcmp(excitation_gram({d, dd.topRows(10), m, fr}, layout, fs, 0.0, 1.0, 1, g).field,
                    "relative_velocity") == 0);
  CHECK(std::strcmp(excitation_gram({d, dd, m, Eigen::MatrixXd()}, layout, fs, 0.0, 1.0, 1, g).field,
                    "friction_signal") == 0);
}

// Multi-DOF columns follow Regressor::dense(): diagonal K has one DOF per column (K0 and K1 are
// orthogonal), a symmetric K's off-diagonal column is [d1; d0].
void gram_of_two_dof_layouts() {
  const double fs = 1000.0;
  const Eigen::Index N = 4000;
  Eigen::MatrixXd d(N, 2), dd(N, 2), m(N, 2), fr(N, 2);
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0.0, 1.0);
  for (Eigen::Index k = 0; k < N; ++k)
    for (Eigen::Index i = 0; i < 2; ++i) d(k, i) = g(rng), dd(k, i) = g(rng), m(k, i) = g(rng), fr(k, i) = g(rng);
  GramWindows diag, sym;
  CHECK(excitation_gram({d, dd, m, fr}, RegressorLayout{}, fs, 0.0, 4.0, 1, diag).ok());
  const Eigen::MatrixXd& G = diag.gram[0];
  CHECK_EQ(G.rows(), 8);
  CHECK_REL(G(0, 0), d.col(0).squaredNorm() / fs, 1e-12);
  CHECK_NEAR(G(0, 1), 0.0, 0.0);
  CHECK_REL(G(0, 2), d.col(0).dot(dd.col(0)) / fs, 1e-12);
  RegressorLayout layout{};
  layout.stiffness = Structure::Symmetric;
  CHECK(excitation_gram({d, dd, m, fr}, layout, fs, 0.0, 4.0, 1, sym).ok());
  CHECK_EQ(sym.gram[0].rows(), 9);
  CHECK(sym.parameter_names[1] == "K[0,1]");
  CHECK_REL(sym.gram[0](1, 1), (d.col(0).squaredNorm() + d.col(1).squaredNorm()) / fs, 1e-12);
  CHECK_REL(sym.gram[0](0, 1), d.col(0).dot(d.col(1)) / fs, 1e-12);
}

// y = y_ref + A e^{-(t - t_e)/tau} after t_e: settled when A e^{-(t - t_e)/tau} <= h, at the first sample
// at or after t_e + tau ln(A/h).
void settling_of_an_exponential() {
  const double fs = 1000.0, te = 2.0, tau = 0.3, A = 5.0, ref = 10.0, h = 0.05;
  const Eigen::Index N = 8000;
  Eigen::MatrixXd y(N, 2);
  for (Eigen::Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) / fs;
    y(k, 0) = t < te ? 0.0 : ref + A * std::exp(-(t - te) / tau);
    y(k, 1) = t < te ? 0.0 : ref - A * std::exp(-(t - te) / tau) * std::cos(20.0 * t);
  }
  std::vector<Settling> s;
  Eigen::Vector2d refs(ref, ref);
  CHECK(settling_time(y, fs, te, refs, SettlingBand{h, 0.0}, s).ok());
  const double expect = std::ceil((te + tau * std::log(A / h)) * fs) / fs;
  CHECK(s[0].settled);
  CHECK_NEAR(s[0].settled_at, expect, 1e-12);
  CHECK_NEAR(s[0].time, expect - te, 1e-12);
  CHECK_NEAR(s[0].peak_deviation, A, 1e-12);
  CHECK(s[1].settled && s[1].settled_at <= expect);  // the cosine only lets it in earlier
  // The same band as 0.5% of |y_ref|.
  CHECK(settling_time(y, fs, te, refs, SettlingBand{0.0, 0.005}, s).ok());
  CHECK_NEAR(s[0].settled_at, expect, 1e-12);
  CHECK_NEAR(s[0].band, 0.05, 1e-15);
  // The final value as reference: the mean of the last second is within 1e-6 of y_ref here.
  Eigen::VectorXd fin;
  CHECK(final_value(y, fs, 1.0, fin).ok());
  CHECK_NEAR(fin(0), ref, 1e-6);
  // A signal inside the band from the event on settles at the event; one that leaves it at the last
  // sample has not settled.
  CHECK(settling_time(y, fs, 6.0, refs, SettlingBand{h, 0.0}, s).ok());
  CHECK_NEAR(s[0].time, 0.0, 1e-15);
  Eigen::MatrixXd late = y.col(0);
  late(N - 1) = ref + 1.0;
  CHECK(settling_time(late, fs, te, Eigen::VectorXd::Constant(1, ref), SettlingBand{h, 0.0}, s).ok());
  CHECK(!s[0].settled && std::isnan(s[0].time));
  // Errors name the argument.
  CHECK(std::strcmp(settling_time(y, fs, 9.0, refs, SettlingBand{h, 0.0}, s).field, "event_time") == 0);
  CHECK(std::strcmp(settling_time(y, fs, te, refs, SettlingBand{0.0, 0.0}, s).field, "atol") == 0);
  CHECK(std::strcmp(settling_time(y, fs, te, Eigen::VectorXd::Ones(3), SettlingBand{h, 0.0}, s).field,
                    "reference") == 0);
  CHECK(std::strcmp(final_value(y, fs, 9.0, fin).field, "final_window") == 0);
}

void windowed_rms_and_its_settling() {
  const double fs = 1000.0;
  const Eigen::Index N = 6000;
  Eigen::MatrixXd x(N, 2);
  for (Eigen::Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) / fs;
    x(k, 0) = 2.0 * std::sin(two_pi * 5.0 * t);  // rms sqrt(2) over whole periods (0.2 s)
    x(k, 1) = t < 3.0 ? 1.0 : 0.01;
  }
  WindowedRms w;
  CHECK(windowed_rms(x, fs, 0.0, 1.0, 1.0, 0, w).ok());
  CHECK_EQ(w.rms.rows(), 6);
  CHECK_REL(w.rms(4, 0), std::sqrt(2.0), 1e-12);
  CHECK_NEAR(w.rms(2, 1), 1.0, 1e-15);
  CHECK_NEAR(w.rms(3, 1), 0.01, 1e-15);
  CHECK_NEAR(w.t_first(5), 5.0, 0.0);
  // Windows of 0.5 s every 0.1 s from t_e = 1 s: the first whose rms stays <= 0.1 starts at 3.0 s, so
  // the rms has settled at its end, 3.5 s, 2.5 s after the event.
  std::vector<RmsSettling> r;
  CHECK(rms_settling_time(x, fs, 1.0, 0.5, 0.1, Eigen::Vector2d(1.0, 0.1), r).ok());
  CHECK(r[1].settled);
  CHECK_NEAR(r[1].settled_at, 3.5, 1e-12);
  CHECK_NEAR(r[1].time, 2.5, 1e-12);
  CHECK_NEAR(r[1].final_rms, 0.01, 1e-15);
  CHECK(!r[0].settled);  // rms sqrt(2) > 1 (the last window holds whole periods)
  CHECK(std::strcmp(rms_settling_time(x, fs, 1.0, 0.5, 0.1, Eigen::Vector2d(1.0, 0.0), r).field, "level") == 0);
  CHECK(std::strcmp(windowed_rms(x, fs, 0.0, 1.0, 1.0, 7, w).field, "count") == 0);
  CHECK(std::strcmp(windowed_rms(x, fs, 0.0, 1.0, 0.0, 0, w).field, "step") == 0);
}

void tone_amplitude_is_the_simulator_phasor() {
  const double fs = 10000.0;
  Eigen::MatrixXd x(30000, 1);
  for (Eigen::Index k = 0; k < x.rows(); ++k) x(k, 0) = 0.7 * std::cos(two_pi * 10.0 * static_cast<double>(k) / fs + 0.3);
  CHECK_REL(analysis::tone_amplitude(x, 0, 10.0, fs, 0.5, 2.23), 0.7, 1e-12);
  CHECK_NEAR(std::arg(analysis::phasor(x, 0, 10.0, fs, 100, 20000)), 0.3, 1e-12);
  CHECK(check_window(0.5, 3.5, fs, x.rows(), "t_last").code == ConfigCode::InvalidRange);
  CHECK(check_window(0.5, 3.0, fs, x.rows(), "t_last").ok());
}

}  // namespace

int main() {
  fft_matches_direct_sum();
  psd_of_a_tone();
  parseval_for_noise_with_zero_padding();
  transfer_function_of_known_filters();
  spectral_errors_name_the_argument();
  gram_of_constructed_signals();
  gram_of_two_dof_layouts();
  settling_of_an_exponential();
  windowed_rms_and_its_settling();
  tone_amplitude_is_the_simulator_phasor();
  return check_summary("test_analysis");
}
