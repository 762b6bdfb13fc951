// A particle size distribution (config/psd/*.yaml, format berm_sim_psd/1): the
// cumulative mass fraction passing F at sphere diameters d. See
// config/psd/README.md; sampling is in berm_sim/study/psd_sampler.h.
#pragma once

#include <string>
#include <vector>

namespace berm_sim {

struct Psd {
  std::string name;
  std::string file;        // the file it was read from (as named by the caller)
  double density = 2600.0; // solid density [kg/m^3]
  std::vector<double> d;   // diameters [m], > 0, strictly increasing
  std::vector<double> F;   // cumulative mass fraction passing, non-decreasing, 0 ... 1
};

/// The physical range of a PSD file's diameters [m] and density [kg/m^3]:
/// 1 um to 100 m (the sampler's number weights go as d^-3, issue #30: a
/// 1e-200 m point made them infinite and the drawn diameters NaN) and the
/// berm file's density range.
constexpr double kPsdMinDiameter = 1e-6, kPsdMaxDiameter = 100.0;
constexpr double kPsdMinDensity = 100.0, kPsdMaxDensity = 30000.0;

/// Reads a PSD file. Every problem (missing file, wrong format, fewer than 2
/// points, a point that is not [diameter, fraction], a non-positive or
/// non-increasing diameter, a decreasing fraction, a first fraction that is not
/// 0 or a last that is not 1, a diameter or density outside the range above,
/// an unknown key) is an
/// AssetError naming the file and the key path (e.g. "points[3]").
Psd loadPsd(const std::string& file);

/// The same curve with every diameter multiplied by `factor` (mass fractions
/// unchanged). 0.1 is the study's tilt box; factors > 1 (coarser) are an
/// approximation for quick runs. Throws std::invalid_argument unless factor > 0
/// and finite.
Psd scaled(const Psd& psd, double factor);

}  // namespace berm_sim
