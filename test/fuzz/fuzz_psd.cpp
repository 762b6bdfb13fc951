// libFuzzer target: the PSD reader (assets/psd.h) and what a berm does with
// a loaded curve: scale it (the resolution presets) and draw diameters from
// it (study/psd_sampler.h). Anything but an AssetError escaping, and a
// sampled diameter outside the curve's range or not finite, is a finding.
#include <cmath>
#include <cstdint>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/psd.h"
#include "berm_sim/study/psd_sampler.h"
#include "fuzz_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const berm_sim::fuzz::FuzzFile file(".yaml");
  const std::string& path = file.write(data, size);
  berm_sim::Psd psd;
  try {
    psd = berm_sim::loadPsd(path);
  } catch (const berm_sim::AssetError& e) {
    berm_sim::fuzz::refused(e.what());
    return 0;
  }
  for (const double scale : {1.0, 2.0}) {
    const berm_sim::Psd p = berm_sim::scaled(psd, scale);
    const double lo = p.d.front(), hi = p.d.back();
    for (const double d : berm_sim::sampleDiameters(p, 64, 1)) {
      // Inverse CDF per segment (psd_sampler.h): d within [d_first, d_last],
      // up to rounding.
      if (!(std::isfinite(d) && d >= lo * (1 - 1e-9) && d <= hi * (1 + 1e-9))) __builtin_trap();
    }
    const double v = berm_sim::numberMeanVolume(p);
    if (!(std::isfinite(v) && v > 0.0)) __builtin_trap();
    berm_sim::psdMassFraction(p, 0.5 * (lo + hi));
  }
  return 0;
}
