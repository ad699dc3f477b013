// Analog-to-digital and digital-to-analog converters: a bipolar two's-complement converter of
// `bits` bits over +/- range volts has 2^bits codes of lsb = 2 range / 2^bits, from -range to
// range - lsb; values outside are clamped to the end codes (a real converter saturates, it does not
// wrap). Rounding is to the nearest code (ties upwards), independent of the FPU rounding mode.
// With quantise = false the converter is ideal inside its range and still clamps at +/- range.
#pragma once

#include <cmath>

namespace skyreach::sim {

class Converter {
 public:
  Converter() = default;
  Converter(int bits, double range, bool quantise = true) { configure(bits, range, quantise); }

  // bits in [2, 52] and range > 0 are checked by SensorConfig::validate().
  void configure(int bits, double range, bool quantise = true) {
    bits_ = bits;
    range_ = range;
    quantise_ = quantise;
    lsb_ = std::ldexp(2.0 * range, -bits);
    code_max_ = std::ldexp(1.0, bits - 1) - 1.0;
    code_min_ = -std::ldexp(1.0, bits - 1);
  }

  int bits() const { return bits_; }
  double range() const { return range_; }
  double lsb() const { return lsb_; }
  bool quantising() const { return quantise_; }

  // Output code for input volts (as a double: exact for bits <= 52). NaN maps to code 0.
  double code(double volts) const {
    if (!(volts == volts)) return 0.0;
    const double c = std::floor(volts / lsb_ + 0.5);
    return c > code_max_ ? code_max_ : (c < code_min_ ? code_min_ : c);
  }

  // Converted value in volts.
  double operator()(double volts) const {
    if (quantise_) return code(volts) * lsb_;
    if (!(volts == volts)) return 0.0;
    return volts > range_ ? range_ : (volts < -range_ ? -range_ : volts);
  }

  // True if the input is outside the convertible range (the output is clamped).
  bool clips(double volts) const {
    return quantise_ ? (volts / lsb_ + 0.5 >= code_max_ + 1.0 || volts / lsb_ + 0.5 < code_min_)
                     : (volts > range_ || volts < -range_);
  }

 private:
  int bits_ = 16;
  double range_ = 10.0;
  bool quantise_ = true;
  double lsb_ = 20.0 / 65536.0;
  double code_max_ = 32767.0, code_min_ = -32768.0;
};

}  // namespace skyreach::sim
