// Discrete Fourier transform of any length N, X_k = sum_n x_n e^{-j 2 pi k n / N} (numpy.fft.fft's
// sign and scaling), for the spectral estimates of spectral.hpp. Analysis only: plans allocate.
//
// Why our own and not Eigen's unsupported FFT: that module carries no API guarantee and is not part
// of every Eigen packaging, and the analysis needs segment lengths that are not powers of two (2 s
// at 10 kHz is 20000 samples). A power of two runs an iterative radix-2 transform; any other N runs
// Bluestein's chirp-z algorithm on a power-of-two convolution of length M >= 2N - 1. Every twiddle
// and chirp is computed directly from its exact integer phase (k^2 mod 2N for the chirp), never by
// recurrence, so the error stays at a few ulps of max|X| times log2 M (test_analysis checks against
// a direct O(N^2) sum).
#pragma once

#include <cmath>
#include <complex>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace skyreach::analysis {

inline bool is_power_of_two(Eigen::Index n) { return n > 0 && (n & (n - 1)) == 0; }

// a * b without the C99 Annex G inf/nan recovery that std::complex's operator* calls (__muldc3):
// every operand here is finite, and the plain formula is several times faster.
inline std::complex<double> mul(std::complex<double> a, std::complex<double> b) {
  return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()};
}

// In-place iterative radix-2 transform of a fixed power-of-two length.
class Radix2Fft {
 public:
  Radix2Fft() = default;
  explicit Radix2Fft(Eigen::Index n) { plan(n); }

  // n must be a power of two.
  void plan(Eigen::Index n) {
    n_ = n;
    twiddle_.resize(static_cast<std::size_t>(n / 2));
    const double two_pi = 6.283185307179586476925286766559;
    for (Eigen::Index k = 0; k < n / 2; ++k) {
      const double a = -two_pi * static_cast<double>(k) / static_cast<double>(n);
      twiddle_[static_cast<std::size_t>(k)] = {std::cos(a), std::sin(a)};
    }
    reversed_.resize(static_cast<std::size_t>(n));
    int bits = 0;
    while ((Eigen::Index{1} << bits) < n) ++bits;
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Index r = 0;
      for (int b = 0; b < bits; ++b)
        if (i & (Eigen::Index{1} << b)) r |= Eigen::Index{1} << (bits - 1 - b);
      reversed_[static_cast<std::size_t>(i)] = r;
    }
  }

  Eigen::Index size() const { return n_; }

  // Forward (e^{-j...}) or inverse (e^{+j...}, unnormalised) transform of a[0..n).
  void transform(std::complex<double>* a, bool inverse) const {
    for (Eigen::Index i = 0; i < n_; ++i) {
      const Eigen::Index r = reversed_[static_cast<std::size_t>(i)];
      if (i < r) std::swap(a[i], a[r]);
    }
    for (Eigen::Index len = 2; len <= n_; len <<= 1) {
      const Eigen::Index half = len / 2, stride = n_ / len;
      for (Eigen::Index i = 0; i < n_; i += len)
        for (Eigen::Index j = 0; j < half; ++j) {
          std::complex<double> w = twiddle_[static_cast<std::size_t>(j * stride)];
          if (inverse) w = std::conj(w);
          const std::complex<double> u = a[i + j], v = mul(a[i + j + half], w);
          a[i + j] = u + v;
          a[i + j + half] = u - v;
        }
    }
  }

 private:
  Eigen::Index n_ = 0;
  std::vector<std::complex<double>> twiddle_;  // e^{-j 2 pi k / n}, k < n/2
  std::vector<Eigen::Index> reversed_;         // bit-reversal permutation
};

// Forward DFT of one fixed length N >= 1 (any N). forward() uses an internal work buffer, so one
// plan must not be used from two threads at once.
class Fft {
 public:
  Fft() = default;
  explicit Fft(Eigen::Index n) { plan(n); }

  void plan(Eigen::Index n) {
    n_ = n;
    if (is_power_of_two(n)) {
      radix2_.plan(n);
      chirp_.clear();
      kernel_.clear();
      work_.clear();
      return;
    }
    // Bluestein: 2kn = k^2 + n^2 - (k - n)^2, so X_k = w_k sum_n (x_n w_n) conj(w_{k-n}) with the
    // chirp w_k = e^{-j pi k^2 / N}: a convolution, done as a cyclic one of power-of-two length m.
    Eigen::Index m = 1;
    while (m < 2 * n - 1) m <<= 1;
    radix2_.plan(m);
    const double pi = 3.14159265358979323846264338327950;
    chirp_.resize(static_cast<std::size_t>(n));
    const std::uint64_t period = 2 * static_cast<std::uint64_t>(n);  // w_k depends on k^2 mod 2N only
    for (Eigen::Index k = 0; k < n; ++k) {
      const std::uint64_t kk = static_cast<std::uint64_t>(k);
      const double a = -pi * static_cast<double>((kk * kk) % period) / static_cast<double>(n);
      chirp_[static_cast<std::size_t>(k)] = {std::cos(a), std::sin(a)};
    }
    kernel_.assign(static_cast<std::size_t>(m), {0.0, 0.0});
    kernel_[0] = std::conj(chirp_[0]);
    for (Eigen::Index k = 1; k < n; ++k) {
      kernel_[static_cast<std::size_t>(k)] = std::conj(chirp_[static_cast<std::size_t>(k)]);
      kernel_[static_cast<std::size_t>(m - k)] = std::conj(chirp_[static_cast<std::size_t>(k)]);
    }
    radix2_.transform(kernel_.data(), false);
    work_.resize(static_cast<std::size_t>(m));
  }

  Eigen::Index size() const { return n_; }

  // data[0..N) <- its DFT.
  void forward(std::complex<double>* data) {
    if (chirp_.empty()) {
      radix2_.transform(data, false);
      return;
    }
    const Eigen::Index m = radix2_.size();
    for (Eigen::Index k = 0; k < n_; ++k) work_[static_cast<std::size_t>(k)] = mul(data[k], chirp_[static_cast<std::size_t>(k)]);
    for (Eigen::Index k = n_; k < m; ++k) work_[static_cast<std::size_t>(k)] = {0.0, 0.0};
    radix2_.transform(work_.data(), false);
    for (Eigen::Index k = 0; k < m; ++k)
      work_[static_cast<std::size_t>(k)] = mul(work_[static_cast<std::size_t>(k)], kernel_[static_cast<std::size_t>(k)]);
    radix2_.transform(work_.data(), true);
    const double inv_m = 1.0 / static_cast<double>(m);
    for (Eigen::Index k = 0; k < n_; ++k)
      data[k] = mul(work_[static_cast<std::size_t>(k)], chirp_[static_cast<std::size_t>(k)]) * inv_m;
  }

 private:
  Eigen::Index n_ = 0;
  Radix2Fft radix2_;                         // length N, or the Bluestein convolution length m
  std::vector<std::complex<double>> chirp_;  // e^{-j pi k^2 / N}; empty for a power of two
  std::vector<std::complex<double>> kernel_; // DFT of the conjugate chirp, wrapped to length m
  std::vector<std::complex<double>> work_;
};

// One-sided DFT X_0 .. X_{N/2} of a real sequence of length N (the other half is conj-symmetric).
// An even N costs one complex transform of N/2: z_n = x_2n + j x_2n+1, Z = DFT(z), then
// X_k = (Z_k + conj Z_{N/2-k})/2 - j e^{-j 2 pi k/N} (Z_k - conj Z_{N/2-k})/2, k <= N/2 (Z_{N/2} = Z_0).
class RealFft {
 public:
  RealFft() = default;
  explicit RealFft(Eigen::Index n) { plan(n); }

  void plan(Eigen::Index n) {
    n_ = n;
    const bool even = n % 2 == 0 && n >= 2;
    fft_.plan(even ? n / 2 : n);
    buffer_.resize(static_cast<std::size_t>(even ? n / 2 : n));
    twiddle_.clear();
    if (!even) return;
    const double two_pi = 6.283185307179586476925286766559;
    twiddle_.resize(static_cast<std::size_t>(n / 2 + 1));
    for (Eigen::Index k = 0; k <= n / 2; ++k) {
      const double a = -two_pi * static_cast<double>(k) / static_cast<double>(n);
      twiddle_[static_cast<std::size_t>(k)] = {std::cos(a), std::sin(a)};
    }
  }

  Eigen::Index size() const { return n_; }
  Eigen::Index bins() const { return n_ / 2 + 1; }

  // out[0 .. N/2] <- X_k of x[0 .. N).
  void forward(const double* x, std::complex<double>* out) {
    if (twiddle_.empty()) {  // odd N: a full complex transform
      for (Eigen::Index k = 0; k < n_; ++k) buffer_[static_cast<std::size_t>(k)] = {x[k], 0.0};
      fft_.forward(buffer_.data());
      for (Eigen::Index k = 0; k < bins(); ++k) out[k] = buffer_[static_cast<std::size_t>(k)];
      return;
    }
    const Eigen::Index h = n_ / 2;
    for (Eigen::Index k = 0; k < h; ++k) buffer_[static_cast<std::size_t>(k)] = {x[2 * k], x[2 * k + 1]};
    fft_.forward(buffer_.data());
    for (Eigen::Index k = 0; k <= h; ++k) {
      const std::complex<double> zk = buffer_[static_cast<std::size_t>(k == h ? 0 : k)];
      const std::complex<double> zr = std::conj(buffer_[static_cast<std::size_t>(k == 0 ? 0 : h - k)]);
      const std::complex<double> even_part = 0.5 * (zk + zr), odd_part = 0.5 * (zk - zr);  // E_k, j O_k
      out[k] = even_part + mul(std::complex<double>(0.0, -1.0) * twiddle_[static_cast<std::size_t>(k)], odd_part);
    }
  }

 private:
  Eigen::Index n_ = 0;
  Fft fft_;
  std::vector<std::complex<double>> buffer_;
  std::vector<std::complex<double>> twiddle_;  // e^{-j 2 pi k / N}, k <= N/2; empty for odd N
};

}  // namespace skyreach::analysis
