// The four operating zones of the paper (Table tab:zones, docs/plant.md section 6) and the input
// box.
#pragma once

#include "srmpc/esp_model/model.h"

namespace srmpc::esp {

// The admissible input box (docs/plant.md section 6).
inline constexpr double kFMin = 30.0, kFMax = 60.0;  // [Hz]
inline constexpr double kZcMin = 0.10, kZcMax = 0.58;
// Zone boundaries: f = 45 Hz and Zc = 0.30.
inline constexpr double kZoneFSplit = 45.0;
inline constexpr double kZoneZcSplit = 0.30;

struct InputBox {
  double f_min_Hz = kFMin, f_max_Hz = kFMax;
  double zc_min = kZcMin, zc_max = kZcMax;
  // True when u lies in the box, allowing a relative slack `rel_tol` on every bound (used for
  // inputs computed by root finding, which land on a bound only to within rounding).
  bool Contains(const Inputs& u, double rel_tol = 0.0) const {
    return u.f_Hz >= f_min_Hz * (1 - rel_tol) && u.f_Hz <= f_max_Hz * (1 + rel_tol) &&
           u.zc >= zc_min * (1 - rel_tol) && u.zc <= zc_max * (1 + rel_tol);
  }
};

// Zones: 1 = f 45-60, Zc 0.10-0.30; 2 = f 45-60, Zc 0.30-0.58; 3 = f 30-45, Zc 0.30-0.58;
// 4 = f 30-45, Zc 0.10-0.30. On a boundary the higher f and the larger Zc win (f = 45 is in
// zones 1/2, Zc = 0.30 in zones 2/3). Inputs outside the box are classified after clamping
// them to it, i.e. to the nearest zone; use InputBox::Contains to tell them apart.
int ClassifyZone(const Inputs& u);

// The input box of zone 1..4 (throws srmpc::Error for another number).
InputBox ZoneBox(int zone);

}  // namespace srmpc::esp
