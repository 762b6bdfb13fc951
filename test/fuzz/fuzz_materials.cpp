// libFuzzer target: the contact materials file (assets/materials_config.h),
// read and applied to a MaterialTable as a run does (both ways of treating
// missing pairs). Anything but an AssetError escaping is a finding.
#include <cstdint>
#include <limits>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/materials_config.h"
#include "berm_sim/core/material.h"
#include "fuzz_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const berm_sim::fuzz::FuzzFile file(".yaml");
  const std::string& path = file.write(data, size);
  try {
    const berm_sim::MaterialsConfig mc = berm_sim::loadMaterials(path);
    mc.missingPairs();
    for (const auto& p : mc.pairs) mc.find(p.b, p.a);
    berm_sim::MaterialTable table;
    berm_sim::applyMaterials(mc, table);
    // A loaded pair gives a finite, positive contact stiffness (the solver's
    // compliance is its inverse) for a 0.2 m rock at a 1 mm overlap.
    for (const auto& p : mc.pairs) {
      const double k = berm_sim::hertzSecantStiffness(table.pair(table.id(p.a), table.id(p.b)), 0.1, 1e-3);
      if (!(k > 0.0 && k < std::numeric_limits<double>::infinity())) __builtin_trap();
    }
    berm_sim::MaterialTable strict;
    berm_sim::applyMaterials(mc, strict, berm_sim::MissingPairs::Throw);
  } catch (const berm_sim::AssetError& e) {
    berm_sim::fuzz::refused(e.what());
  }
  return 0;
}
