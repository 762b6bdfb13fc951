// The verification pile of the core tests (test_pile.cpp, test_active_set.cpp):
// PSD 60-700 mm (dominated in number by small particles), Table 6 contacts,
// the box growing with the count so that the pile keeps its height.
#pragma once

#include <cmath>
#include <cstdint>

#include "berm_sim/core/pile_scene.h"

namespace berm_sim {

inline PileSpec verificationPile(std::uint32_t count) {
  PileSpec spec;
  spec.count = count;
  spec.d_min = 0.06;
  spec.d_max = 0.7;
  spec.exponent = 3.0;
  spec.box_side = 3.0 * std::sqrt(count / 3000.0);
  spec.seed = 7;
  return spec;
}

}  // namespace berm_sim
