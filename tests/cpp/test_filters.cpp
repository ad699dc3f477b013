// Discrete filters against their continuous designs: pole placement, frequency response, steady
// state, and float behaviour of the slow sections (the notes' float pitfall).
#include <cmath>
#include <complex>

#include <skyreach/filters.hpp>

#include "check.hpp"
#include "phasor.hpp"

using namespace skyreach;
using skyreach::testing::phasor;
using skyreach::testing::tone_amplitude;
using cd = std::complex<double>;

namespace {

constexpr double fs = 10000.0;

cd continuous_pole(const SectionDesign& d, int which) {
  if (d.order == 1) return cd(-d.omega, 0.0);
  const double wd = d.omega * std::sqrt(std::max(0.0, 1.0 - d.zeta * d.zeta));
  return cd(-d.zeta * d.omega, which == 0 ? -wd : wd);
}

template <typename Scalar, int Order>
void check_poles(const SectionDesign& d, double rel_tol) {
  FilterBank<Scalar, Order, 1> f;
  CHECK(f.configure_channel(0, d, fs, "d").ok());
  const auto p = f.equivalent_poles(0, fs);
  for (int i = 0; i < Order; ++i) {
    // Match each discrete pole with the nearest continuous one.
    const cd c0 = continuous_pole(d, 0), c1 = continuous_pole(d, 1);
    const cd c = std::abs(p(i) - c0) < std::abs(p(i) - c1) ? c0 : c1;
    CHECK_NEAR(std::abs(p(i) - c) / std::abs(c), 0.0, rel_tol);
  }
}

template <int Order>
void check_response(const SectionDesign& d, double rel_tol) {
  FilterBank<double, Order, 1> f;
  CHECK(f.configure_channel(0, d, fs, "d").ok());
  double worst = 0.0;
  for (double lf = -1.0; lf <= 2.0 + 1e-9; lf += 0.01) {
    const double fhz = std::pow(10.0, lf);
    const double mc = std::abs(d.response(fhz));
    const double md = std::abs(f.frequency_response(0, fhz, fs));
    worst = std::max(worst, std::abs(md - mc) / mc);
  }
  CHECK_NEAR(worst, 0.0, rel_tol);
}

// Time-domain amplitude of a sine through the filter, by a least-squares phasor on whole periods
// after the transient.
template <typename Scalar, int Order>
double sine_gain(const SectionDesign& d, double fhz) {
  FilterBank<Scalar, Order, 1> f;
  f.configure_channel(0, d, fs, "d");
  const double w = 2.0 * pi * fhz;
  const long settle = static_cast<long>(40.0 * fs), periods = static_cast<long>(std::ceil(4.0 * fhz));
  const long len = static_cast<long>(std::lround(static_cast<double>(periods) * fs / fhz));
  Eigen::VectorXd y(settle + len);
  for (long k = 0; k < settle + len; ++k)
    y(k) = static_cast<double>(f.step_channel(0, static_cast<Scalar>(std::sin(w * static_cast<double>(k) / fs))));
  return std::abs(phasor(y, 0, fhz, fs, settle, settle + len));
}

}  // namespace

int main() {
  const SectionDesign correction = design::geophone_correction(2 * pi * 5.0, 0.7, 2 * pi * 0.5, 0.7);
  const SectionDesign skyhook = design::lowpass2(2 * pi * 1.2, 0.7);
  const SectionDesign geophone = design::geophone(2 * pi * 5.0, 0.7);
  const SectionDesign velocity = design::derivative(1.0 / (2 * pi * 1500.0));
  const SectionDesign manifold_pole = design::lowpass1(2 * 0.7 * 2 * pi * 1.2);

  // Poles to 1e-6 relative in double (Tustin's ln(z)/T error is (sT)^2/12 ~ 1e-8 here).
  check_poles<double, 2>(correction, 1e-6);
  check_poles<double, 2>(skyhook, 1e-6);
  check_poles<double, 2>(geophone, 1e-6);
  check_poles<double, 1>(manifold_pole, 1e-6);
  // Float keeps them to 1e-5: the delta form stores G = O(omega T) to full relative precision.
  check_poles<float, 2>(correction, 1e-5);
  check_poles<float, 2>(skyhook, 1e-5);

  // Magnitude within 0.1% of the continuous design over 0.1-100 Hz.
  check_response<2>(correction, 1e-3);
  check_response<2>(skyhook, 1e-3);
  check_response<2>(geophone, 1e-3);
  check_response<1>(velocity, 1e-3);

  // The frequency-response formula agrees with the filter actually stepped, in double and float.
  for (double fhz : {0.3, 1.0, 10.0, 80.0}) {
    FilterBank<double, 2, 1> f;
    f.configure_channel(0, correction, fs, "d");
    const double analytic = std::abs(f.frequency_response(0, fhz, fs));
    CHECK_REL((sine_gain<double, 2>(correction, fhz)), analytic, 1e-4);
    CHECK_REL((sine_gain<float, 2>(correction, fhz)), analytic, 2e-3);
  }

  // DC: correction network gain omega1^2/omega2^2 = 100; steady state via reset().
  {
    FilterBank<float, 2, 1> f;
    f.configure_channel(0, correction, fs, "d");
    Eigen::Matrix<float, 1, 1> u;
    u(0) = 1.0f;
    f.reset(u);
    float y = 0;
    for (int k = 0; k < 100000; ++k) y = f.step_channel(0, 1.0f);
    CHECK_REL(static_cast<double>(y), 100.0, 1e-4);
  }

  // Validation: corners above fs/4 and bad parameters are refused, naming the field.
  {
    FilterBank<double, 2, 1> f;
    ConfigStatus s = f.configure_channel(0, design::lowpass2(2 * pi * 3000.0, 0.7), fs, "sensors.anti_aliasing_hz");
    CHECK(s.code == ConfigCode::SampleRateTooLow);
    CHECK(std::string(s.field) == "sensors.anti_aliasing_hz");
    s = f.configure_channel(0, design::lowpass2(2 * pi * 3000.0, 0.7), 1e5, "x");
    CHECK(s.ok());
    s = f.configure_channel(0, design::lowpass2(-1.0, 0.7), fs, "x");
    CHECK(s.code == ConfigCode::NotPositive);
    s = f.configure_channel(0, design::lowpass2(1.0, 0.0), fs, "x");
    CHECK(s.code == ConfigCode::NotPositive);
    s = f.configure_channel(0, design::lowpass1(1.0), fs, "x");
    CHECK(s.code == ConfigCode::InvalidOption);
  }
  return check_summary("filters");
}
