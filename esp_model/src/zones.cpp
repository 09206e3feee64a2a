#include "srmpc/esp_model/zones.h"

#include <algorithm>
#include <string>

#include "srmpc/common/error.h"

namespace srmpc::esp {

int ClassifyZone(const Inputs& u) {
  const double f = std::clamp(u.f_Hz, kFMin, kFMax);
  const double zc = std::clamp(u.zc, kZcMin, kZcMax);
  const bool high_f = f >= kZoneFSplit;
  const bool wide_open = zc >= kZoneZcSplit;
  if (high_f) return wide_open ? 2 : 1;
  return wide_open ? 3 : 4;
}

InputBox ZoneBox(int zone) {
  switch (zone) {
    case 1:
      return {kZoneFSplit, kFMax, kZcMin, kZoneZcSplit};
    case 2:
      return {kZoneFSplit, kFMax, kZoneZcSplit, kZcMax};
    case 3:
      return {kFMin, kZoneFSplit, kZoneZcSplit, kZcMax};
    case 4:
      return {kFMin, kZoneFSplit, kZcMin, kZoneZcSplit};
    default:
      throw Error("zone must be 1, 2, 3 or 4 (got " + std::to_string(zone) + ")");
  }
}

}  // namespace srmpc::esp
