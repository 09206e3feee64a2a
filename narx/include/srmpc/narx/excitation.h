// The excitation signal of a data-generation campaign: piecewise-constant input levels (f, Zc)
// held for random durations. Levels and durations come from one Latin hypercube in three
// dimensions (f, Zc, hold), so the levels fill the box evenly and the holds mix short
// transients (including choke steps that excite the water-hammer mode) with long steady holds
// (the level time constant is about 150 s, the slow settling about two hours).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "srmpc/esp_model/model.h"
#include "srmpc/esp_model/zones.h"

namespace srmpc::narx {

struct ExcitationOptions {
  // Box the levels are drawn in (f [Hz], Zc [fraction]); min < max, f > 0, 0 < Zc <= 1.
  esp::InputBox box;
  // Length of the signal in samples (one sample = one sampling interval), >= 1.
  int num_samples = 40000;
  // Hold duration of each level in samples, drawn uniformly (by LHS) from the integers
  // [hold_min_samples, hold_max_samples]; 1 <= min <= max.
  int hold_min_samples = 1;
  int hold_max_samples = 150;

  bool IsValid(std::string* error) const;
};

struct ExcitationSegment {
  int start = 0;         // first sample index that uses this level
  int length = 0;        // number of samples it is held (the last segment may be truncated)
  int drawn_length = 0;  // the hold drawn by the LHS (length <= drawn_length)
  esp::Inputs u;
};

struct Excitation {
  std::vector<ExcitationSegment> segments;
  // inputs[k]: the level applied over sample interval k (size num_samples).
  std::vector<esp::Inputs> inputs;
  int lhs_points = 0;  // size of the Latin hypercube (>= segments.size())
};

// Throws srmpc::Error if the options are invalid. The hypercube starts with
// M = ceil(num_samples / mean hold) points and grows by 10 % until its holds cover num_samples;
// the segments use its points in row order and the last one is cut at num_samples.
Excitation GenerateExcitation(const ExcitationOptions& options, std::uint64_t seed);

}  // namespace srmpc::narx
