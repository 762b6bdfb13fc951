// libFuzzer target: the berm-file reader (assets/berm_file.h) and the mapping
// of a loaded berm's material names onto a run's table (study/berm.h).
//
// Every input is read twice: as it is (so the checksum test is fuzzed), and
// with its last 8 bytes replaced by the FNV-1a 64 checksum of the bytes
// before them, so that mutations reach the header and array checks behind the
// checksum. FNV-1a: offset basis 0xcbf29ce484222325, prime 2^40 + 2^8 + 0xb3
// (Fowler, Noll, Vo; draft-eastlake-fnv, section 2), as berm_file.cpp.
// Anything but an AssetError escaping, and any sanitizer report, is a finding.
#include <cstdint>
#include <cstring>
#include <vector>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/berm_file.h"
#include "berm_sim/core/material.h"
#include "berm_sim/study/berm.h"
#include "fuzz_file.h"

namespace {

using berm_sim::AssetError;

std::uint64_t fnv1a64(const std::uint8_t* p, std::size_t n) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

/// The run's table: default, rock and terrain (as config/materials.yaml, in
/// another order than a berm file's ids so that the mapping is exercised).
const berm_sim::MaterialTable& runTable() {
  static const berm_sim::MaterialTable table = [] {
    berm_sim::MaterialTable t;
    t.addMaterial("terrain");
    t.addMaterial("rock");
    t.addMaterial("tyre");
    return t;
  }();
  return table;
}

void readOnce(const std::string& path) {
  try {
    berm_sim::readBermStateHeader(path);
  } catch (const AssetError& e) {
    berm_sim::fuzz::refused(e.what());
  }
  try {
    berm_sim::BermState s = berm_sim::loadBermState(path);
    berm_sim::mapBermMaterials(s, runTable(), path);
    for (std::size_t i = 0; i < s.particles.size(); ++i)
      if (!runTable().defined(s.particles.material[i])) __builtin_trap();  // mapped: the run's ids only
  } catch (const AssetError& e) {
    berm_sim::fuzz::refused(e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const berm_sim::fuzz::FuzzFile file(".berm");
  readOnce(file.write(data, size));
  if (size >= 8) {
    std::vector<std::uint8_t> fixed(data, data + size);
    const std::uint64_t h = fnv1a64(fixed.data(), size - 8);
    for (int i = 0; i < 8; ++i) fixed[size - 8 + i] = static_cast<std::uint8_t>(h >> (8 * i));
    if (std::memcmp(fixed.data(), data, size) != 0) readOnce(file.write(fixed.data(), size));
  }
  return 0;
}
