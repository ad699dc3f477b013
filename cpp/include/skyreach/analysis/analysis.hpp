// Umbrella header of the offline analysis (not part of the real-time core, and not included by
// skyreach.hpp): Welch spectra and H1 transfer functions, the persistent-excitation Gram matrix of
// eq. (14), settling and windowed rms, tone amplitudes. Everything here allocates and may take time
// proportional to the record; none of it belongs on the real-time path.
#pragma once

#include "excitation.hpp"
#include "fft.hpp"
#include "settling.hpp"
#include "spectral.hpp"
#include "time_window.hpp"
#include "tone.hpp"
