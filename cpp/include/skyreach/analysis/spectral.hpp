// Welch's averaged-periodogram estimates: power spectral density, cross spectral density, the H1
// transfer-function estimate and magnitude-squared coherence. Definitions and scaling are exactly
// scipy.signal.welch / csd / coherence with their defaults (window 'hann', detrend 'constant',
// scaling 'density', one-sided, average 'mean'), so a number here can be checked against scipy:
//
//   segments   s = 0 .. S-1 start at row s (L - O), L = nperseg, O = noverlap (default L/2, rounded
//              down), S = floor((N - O) / (L - O)); trailing samples that fill no segment are unused.
//   segment    x_s[n] = detrend(x[s (L - O) + n]), n < L: 'constant' removes the segment's mean,
//              'linear' its least-squares line, 'none' nothing.
//   window     w[n] = 0.5 - 0.5 cos(2 pi n / L) (periodic Hann, scipy.signal.get_window('hann', L)).
//   DFT        X_s[k] = sum_n w[n] x_s[n] e^{-j 2 pi k n / nfft} (nfft >= L zero-pads; default L),
//              bins k = 0 .. nfft/2 (rounded down) at f_k = k fs / nfft.
//   density    P_xy[k] = c_k / (fs sum_n w[n]^2) * (1/S) sum_s conj(X_s[k]) Y_s[k], with c_k = 2 for the
//              bins that stand for a +/- pair (every k > 0 but the Nyquist bin of an even nfft), else 1.
//              Units: (unit of x)(unit of y) / Hz; P_xx is real and sum_k P_xx[k] fs/nfft ~ var(x).
//   H1         H[k] = P_xy[k] / P_xx[k]: the response from input x to output y, unbiased by noise on y.
//   coherence  C_xy[k] = |P_xy[k]|^2 / (P_xx[k] P_yy[k]) in [0, 1].
//
// Records are N x m matrices, one column per channel, rows sampled at fs. Cross estimates pair
// column j of y with column j of x, or with x's only column when x has one (one input, m outputs).
// Analysis only (allocates); errors come back as a ConfigStatus naming the argument.
#pragma once

#include <cmath>
#include <complex>
#include <cstdint>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "../status.hpp"
#include "fft.hpp"
#include "time_window.hpp"

namespace skyreach::analysis {

// Per-segment trend removal before windowing (scipy's `detrend` argument).
enum class Detrend : std::uint8_t { None = 0, Constant = 1, Linear = 2 };

inline const char* to_string(Detrend d) {
  switch (d) {
    case Detrend::None: return "none";
    case Detrend::Constant: return "constant";
    case Detrend::Linear: return "linear";
  }
  return "unknown";
}

inline bool parse_detrend(const char* s, Detrend& out) {
  for (Detrend d : {Detrend::None, Detrend::Constant, Detrend::Linear})
    if (std::string_view(s) == to_string(d)) {
      out = d;
      return true;
    }
  return false;
}

struct WelchOptions {
  Eigen::Index nperseg = 0;   // L, samples per segment: 2 <= L <= N (any length, not only powers of two)
  Eigen::Index noverlap = -1; // O, samples shared by consecutive segments, 0 <= O < L; -1: L / 2
  Eigen::Index nfft = -1;     // DFT length >= L (zero-padding); -1: L
  Detrend detrend = Detrend::Constant;
};

// The segmentation of an N-sample record under WelchOptions, with defaults resolved.
struct WelchPlan {
  Eigen::Index nperseg = 0, noverlap = 0, nfft = 0;
  Eigen::Index step = 0;      // L - O
  Eigen::Index segments = 0;  // S
  Eigen::Index bins = 0;      // nfft / 2 + 1
  Detrend detrend = Detrend::Constant;
};

inline ConfigStatus plan_welch(Eigen::Index samples, double fs, const WelchOptions& o, WelchPlan& plan) {
  ConfigStatus s = check_sample_rate(fs);
  if (!s) return s;
  if (o.nperseg < 2)
    return ConfigStatus::error(ConfigCode::InvalidRange, "nperseg",
                               "a segment needs at least 2 samples (a 1-sample Hann window is 0), got %d",
                               static_cast<int>(o.nperseg));
  if (o.nperseg > samples)
    return ConfigStatus::error(ConfigCode::InvalidRange, "nperseg",
                               "%d samples per segment but the record has only %d; shorten the segment (frequency "
                               "resolution fs/nperseg) or lengthen the record",
                               static_cast<int>(o.nperseg), static_cast<int>(samples));
  const Eigen::Index noverlap = o.noverlap < 0 ? o.nperseg / 2 : o.noverlap;
  if (o.noverlap < -1 || noverlap >= o.nperseg)
    return ConfigStatus::error(ConfigCode::InvalidRange, "noverlap",
                               "the overlap must be in [0, nperseg) = [0, %d) samples (or None for nperseg/2), got %d",
                               static_cast<int>(o.nperseg), static_cast<int>(o.noverlap));
  const Eigen::Index nfft = o.nfft < 0 ? o.nperseg : o.nfft;
  if (o.nfft < -1 || nfft < o.nperseg)
    return ConfigStatus::error(ConfigCode::InvalidRange, "nfft",
                               "the DFT length must be >= nperseg = %d (or None for nperseg), got %d",
                               static_cast<int>(o.nperseg), static_cast<int>(o.nfft));
  if (o.detrend != Detrend::None && o.detrend != Detrend::Constant && o.detrend != Detrend::Linear)
    return ConfigStatus::error(ConfigCode::InvalidOption, "detrend", "must be 'none', 'constant' or 'linear'");
  plan.nperseg = o.nperseg;
  plan.noverlap = noverlap;
  plan.nfft = nfft;
  plan.step = o.nperseg - noverlap;
  plan.segments = (samples - noverlap) / plan.step;
  plan.bins = nfft / 2 + 1;
  plan.detrend = o.detrend;
  return ConfigStatus::success();
}

// Periodic Hann window of length n: w[k] = 0.5 - 0.5 cos(2 pi k / n).
inline Eigen::VectorXd hann_window(Eigen::Index n) {
  const double two_pi = 6.283185307179586476925286766559;
  Eigen::VectorXd w(n);
  for (Eigen::Index k = 0; k < n; ++k)
    w(k) = 0.5 - 0.5 * std::cos(two_pi * static_cast<double>(k) / static_cast<double>(n));
  return w;
}

// Bin frequencies f_k = k fs / nfft, k = 0 .. nfft/2.
inline Eigen::VectorXd bin_frequencies(const WelchPlan& plan, double fs) {
  Eigen::VectorXd f(plan.bins);
  for (Eigen::Index k = 0; k < plan.bins; ++k) f(k) = static_cast<double>(k) * fs / static_cast<double>(plan.nfft);
  return f;
}

// One-sided DFTs of detrended, windowed segments; reusable across segments and channels.
class SegmentTransform {
 public:
  explicit SegmentTransform(const WelchPlan& plan)
      : plan_(plan), window_(hann_window(plan.nperseg)), fft_(plan.nfft), padded_(plan.nfft),
        segment_(plan.nperseg) {}

  const WelchPlan& plan() const { return plan_; }
  const Eigen::VectorXd& window() const { return window_; }

  // out (bins entries) <- X_s for column col of x, segment s.
  template <typename Derived>
  void transform(const Eigen::DenseBase<Derived>& x, Eigen::Index col, Eigen::Index s,
                 Eigen::Ref<Eigen::VectorXcd> out) {
    const Eigen::Index L = plan_.nperseg, first = s * plan_.step;
    for (Eigen::Index n = 0; n < L; ++n) segment_(n) = static_cast<double>(x.derived().coeff(first + n, col));
    remove_trend();
    padded_.head(L) = window_.cwiseProduct(segment_);
    padded_.tail(plan_.nfft - L).setZero();
    fft_.forward(padded_.data(), out.data());
  }

 private:
  void remove_trend() {
    const Eigen::Index L = plan_.nperseg;
    if (plan_.detrend == Detrend::None) return;
    const double mean = segment_.mean();
    if (plan_.detrend == Detrend::Constant) {
      segment_.array() -= mean;
      return;
    }
    // Least-squares line over n = 0 .. L-1, about the centre n_c = (L - 1)/2.
    const double centre = 0.5 * static_cast<double>(L - 1);
    double sxy = 0.0, sxx = 0.0;
    for (Eigen::Index n = 0; n < L; ++n) {
      const double dn = static_cast<double>(n) - centre;
      sxy += dn * (segment_(n) - mean);
      sxx += dn * dn;
    }
    const double slope = sxy / sxx;
    for (Eigen::Index n = 0; n < L; ++n) segment_(n) -= mean + slope * (static_cast<double>(n) - centre);
  }

  WelchPlan plan_;
  Eigen::VectorXd window_;
  RealFft fft_;
  Eigen::VectorXd padded_;  // windowed segment, zero-padded to nfft
  Eigen::VectorXd segment_;
};

// 1 / (fs sum w^2) times the one-sided factor c_k of bin k.
inline double density_scale(const WelchPlan& plan, const Eigen::VectorXd& window, double fs, Eigen::Index k) {
  const bool paired = k > 0 && !(plan.nfft % 2 == 0 && k == plan.bins - 1);
  return (paired ? 2.0 : 1.0) / (fs * window.squaredNorm());
}

// A real density per bin and channel: PSD, or coherence.
struct RealSpectrum {
  Eigen::VectorXd frequencies;  // Hz, bins entries
  Eigen::MatrixXd values;       // bins x channels
  Eigen::Index segments = 0;    // S, segments averaged
};

struct ComplexSpectrum {
  Eigen::VectorXd frequencies;  // Hz
  Eigen::MatrixXcd values;      // bins x channels
  Eigen::Index segments = 0;
};

// H1 estimate from input x to output(s) y, with the spectra it is made of.
struct TransferFunctionEstimate {
  Eigen::VectorXd frequencies;  // Hz, bins entries
  Eigen::MatrixXcd response;    // H = P_xy / P_xx, bins x m
  Eigen::MatrixXd coherence;    // |P_xy|^2 / (P_xx P_yy), bins x m
  Eigen::MatrixXd input_psd;    // P_xx, bins x (1 or m): one column per x column
  Eigen::MatrixXd output_psd;   // P_yy, bins x m
  Eigen::MatrixXcd cross_psd;   // P_xy, bins x m
  Eigen::Index segments = 0;
};

namespace detail {

template <typename Derived>
ConfigStatus check_record(const Eigen::DenseBase<Derived>& x, const char* field) {
  if (x.rows() == 0 || x.cols() == 0)
    return ConfigStatus::error(ConfigCode::SizeMismatch, field, "the record is empty (%d samples x %d channels)",
                               static_cast<int>(x.rows()), static_cast<int>(x.cols()));
  return check_record_finite(x, field);
}

template <typename DX, typename DY>
ConfigStatus check_pair(const Eigen::DenseBase<DX>& x, const Eigen::DenseBase<DY>& y) {
  ConfigStatus s = check_record(x, "x");
  if (!s) return s;
  if (!(s = check_record(y, "y"))) return s;
  if (y.rows() != x.rows())
    return ConfigStatus::error(ConfigCode::SizeMismatch, "y", "has %d samples but x has %d; both records must be "
                               "sampled over the same time", static_cast<int>(y.rows()), static_cast<int>(x.rows()));
  if (x.cols() != 1 && x.cols() != y.cols())
    return ConfigStatus::error(ConfigCode::SizeMismatch, "x",
                               "has %d columns; it needs 1 (one input for every column of y) or as many as y (%d)",
                               static_cast<int>(x.cols()), static_cast<int>(y.cols()));
  return ConfigStatus::success();
}

// Accumulates the averaged, scaled spectra of every segment: P_xx per x column, and, when y is given,
// P_yy per y column and P_xy per pair.
template <typename DX, typename DY>
void accumulate(const Eigen::DenseBase<DX>& x, const Eigen::DenseBase<DY>* y, const WelchPlan& plan, double fs,
                Eigen::MatrixXd& pxx, Eigen::MatrixXd* pyy, Eigen::MatrixXcd* pxy) {
  SegmentTransform seg(plan);
  const Eigen::Index mx = x.cols(), my = y ? y->cols() : 0, bins = plan.bins;
  pxx.setZero(bins, mx);
  if (y) {
    pyy->setZero(bins, my);
    pxy->setZero(bins, my);
  }
  Eigen::MatrixXcd X(bins, mx);
  Eigen::VectorXcd Y(bins);
  for (Eigen::Index s = 0; s < plan.segments; ++s) {
    for (Eigen::Index j = 0; j < mx; ++j) {
      seg.transform(x, j, s, X.col(j));
      pxx.col(j) += X.col(j).cwiseAbs2();
    }
    for (Eigen::Index j = 0; j < my; ++j) {
      seg.transform(*y, j, s, Y);
      pyy->col(j) += Y.cwiseAbs2();
      pxy->col(j) += X.col(mx == 1 ? 0 : j).conjugate().cwiseProduct(Y);
    }
  }
  for (Eigen::Index k = 0; k < bins; ++k) {
    const double c = density_scale(plan, seg.window(), fs, k) / static_cast<double>(plan.segments);
    pxx.row(k) *= c;
    if (y) {
      pyy->row(k) *= c;
      pxy->row(k) *= c;
    }
  }
}

}  // namespace detail

// Power spectral density of every column of x (scipy.signal.welch). out.values: bins x m.
template <typename Derived>
ConfigStatus welch(const Eigen::DenseBase<Derived>& x, double fs, const WelchOptions& options, RealSpectrum& out) {
  ConfigStatus s = detail::check_record(x, "x");
  if (!s) return s;
  WelchPlan plan;
  if (!(s = plan_welch(x.rows(), fs, options, plan))) return s;
  detail::accumulate<Derived, Derived>(x, nullptr, plan, fs, out.values, nullptr, nullptr);
  out.frequencies = bin_frequencies(plan, fs);
  out.segments = plan.segments;
  return ConfigStatus::success();
}

// H1 = P_xy / P_xx and coherence |P_xy|^2 / (P_xx P_yy), from input x (N x 1, or N x m paired with y)
// to output y (N x m). A bin where P_xx or P_yy is 0 (no power) gives a non-finite H or coherence.
template <typename DX, typename DY>
ConfigStatus transfer_function(const Eigen::DenseBase<DX>& x, const Eigen::DenseBase<DY>& y, double fs,
                               const WelchOptions& options, TransferFunctionEstimate& out) {
  ConfigStatus s = detail::check_pair(x, y);
  if (!s) return s;
  WelchPlan plan;
  if (!(s = plan_welch(x.rows(), fs, options, plan))) return s;
  detail::accumulate(x, &y, plan, fs, out.input_psd, &out.output_psd, &out.cross_psd);
  const Eigen::Index m = y.cols();
  out.response.resize(plan.bins, m);
  out.coherence.resize(plan.bins, m);
  for (Eigen::Index j = 0; j < m; ++j) {
    const auto pxx = out.input_psd.col(x.cols() == 1 ? 0 : j);
    out.response.col(j) = out.cross_psd.col(j).cwiseQuotient(pxx.template cast<std::complex<double>>());
    out.coherence.col(j) =
        out.cross_psd.col(j).cwiseAbs2().cwiseQuotient(pxx.cwiseProduct(out.output_psd.col(j)));
  }
  out.frequencies = bin_frequencies(plan, fs);
  out.segments = plan.segments;
  return ConfigStatus::success();
}

// Cross spectral density P_xy = E[conj(X) Y] (scipy.signal.csd(x, y)). out.values: bins x y.cols().
template <typename DX, typename DY>
ConfigStatus csd(const Eigen::DenseBase<DX>& x, const Eigen::DenseBase<DY>& y, double fs, const WelchOptions& options,
                 ComplexSpectrum& out) {
  TransferFunctionEstimate e;
  ConfigStatus s = transfer_function(x, y, fs, options, e);
  if (!s) return s;
  out.frequencies = std::move(e.frequencies);
  out.values = std::move(e.cross_psd);
  out.segments = e.segments;
  return s;
}

// Magnitude-squared coherence (scipy.signal.coherence(x, y)). out.values: bins x y.cols().
template <typename DX, typename DY>
ConfigStatus coherence(const Eigen::DenseBase<DX>& x, const Eigen::DenseBase<DY>& y, double fs,
                       const WelchOptions& options, RealSpectrum& out) {
  TransferFunctionEstimate e;
  ConfigStatus s = transfer_function(x, y, fs, options, e);
  if (!s) return s;
  out.frequencies = std::move(e.frequencies);
  out.values = std::move(e.coherence);
  out.segments = e.segments;
  return s;
}

// ---- frequency bands ----

// The bins [first, first + count) whose frequency lies in the closed band [f_lo, f_hi].
struct BinRange {
  Eigen::Index first = 0;
  Eigen::Index count = 0;
};

// Errors: a non-finite or inverted band, or a band that holds no bin (then the message quotes the
// bin spacing, so the caller can widen the band or lengthen the segments).
inline ConfigStatus band_bins(const Eigen::Ref<const Eigen::VectorXd>& frequencies, double f_lo, double f_hi,
                              BinRange& out) {
  if (!std::isfinite(f_lo) || !std::isfinite(f_hi))
    return ConfigStatus::error(ConfigCode::NotFinite, "f_lo", "the band [%g, %g] Hz must have finite ends", f_lo, f_hi);
  if (f_lo > f_hi)
    return ConfigStatus::error(ConfigCode::InvalidRange, "f_hi", "the band [%g, %g] Hz is inverted (f_hi < f_lo)", f_lo,
                               f_hi);
  Eigen::Index first = 0;
  while (first < frequencies.size() && frequencies(first) < f_lo) ++first;
  Eigen::Index last = first;
  while (last < frequencies.size() && frequencies(last) <= f_hi) ++last;
  if (last == first) {
    const double spacing = frequencies.size() > 1 ? frequencies(1) - frequencies(0) : 0.0;
    return ConfigStatus::error(ConfigCode::InvalidRange, "f_lo",
                               "no frequency bin lies in [%g, %g] Hz (bins every %g Hz from %g to %g Hz); widen the "
                               "band or use longer segments",
                               f_lo, f_hi, spacing, frequencies.size() ? frequencies(0) : 0.0,
                               frequencies.size() ? frequencies(frequencies.size() - 1) : 0.0);
  }
  out = {first, last - first};
  return ConfigStatus::success();
}

// The estimate restricted to the bins in [f_lo, f_hi].
inline ConfigStatus in_band(const TransferFunctionEstimate& e, double f_lo, double f_hi, TransferFunctionEstimate& out) {
  BinRange b;
  ConfigStatus s = band_bins(e.frequencies, f_lo, f_hi, b);
  if (!s) return s;
  TransferFunctionEstimate r;
  r.frequencies = e.frequencies.segment(b.first, b.count);
  r.response = e.response.middleRows(b.first, b.count);
  r.coherence = e.coherence.middleRows(b.first, b.count);
  r.input_psd = e.input_psd.middleRows(b.first, b.count);
  r.output_psd = e.output_psd.middleRows(b.first, b.count);
  r.cross_psd = e.cross_psd.middleRows(b.first, b.count);
  r.segments = e.segments;
  out = std::move(r);
  return s;
}

}  // namespace skyreach::analysis
