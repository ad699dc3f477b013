// Amplitude and phase of a tone of known frequency in a record: the least-squares phasor of
// sim/phasor.hpp (a cos + b sin fitted by its 2 x 2 normal equations, exact for any window length),
// made available to the analysis without a second implementation.
//   phasor(record, col, f_hz, fs, first_row, last_row): complex X with x_k ~ Re(X e^{j 2 pi f t_k}),
//     t_k = k / fs (the phase is referred to t = 0, not to the window's start);
//   tone_amplitude(record, col, f_hz, fs, t_first, t_last): |X| over [t_first, t_last) s.
// check_window() (time_window.hpp) checks a window against the record before the call.
#pragma once

#include "../sim/phasor.hpp"

namespace skyreach::analysis {

using sim::phasor;
using sim::tone_amplitude;

}  // namespace skyreach::analysis
