#include "berm_sim/assets/psd.h"

#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "berm_sim/assets/yaml_util.h"

namespace berm_sim {

namespace {
std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

Psd loadPsd(const std::string& file) {
  const YamlNode root = YamlNode::loadFile(file);
  if (!root.isMap()) root.fail("expected a map with format, name, density and points");
  root.checkKeys({"format", "name", "density", "points"});
  const std::string format = root.getString("format");
  if (format != "berm_sim_psd/1") {
    root.child("format").fail("unknown format '" + format + "' (this build reads berm_sim_psd/1)");
  }
  Psd p;
  p.file = file;
  p.name = root.getString("name");
  p.density = root.getDouble("density", 2600.0);
  if (!(p.density >= kPsdMinDensity && p.density <= kPsdMaxDensity)) {
    root.child("density").fail("must be in [" + num(kPsdMinDensity) + ", " + num(kPsdMaxDensity) + "] kg/m^3, got " +
                               num(p.density));
  }

  const YamlNode points = root.child("points");
  if (!points.isSequence()) points.fail("expected a list of [diameter_m, mass_fraction] points");
  const std::vector<YamlNode> items = points.items();
  if (items.size() < 2) {
    points.fail("needs at least 2 points, got " + std::to_string(items.size()));
  }
  for (std::size_t i = 0; i < items.size(); ++i) {
    const std::array<double, 2> pt = items[i].asArray<2>();
    const double d = pt[0];
    const double f = pt[1];
    if (!(d >= kPsdMinDiameter && d <= kPsdMaxDiameter)) {
      items[i].fail("diameter must be in [" + num(kPsdMinDiameter) + ", " + num(kPsdMaxDiameter) + "] m, got " + num(d));
    }
    if (f < 0.0 || f > 1.0) items[i].fail("mass fraction must be in [0, 1], got " + num(f));
    if (i > 0 && !(d > p.d.back())) {
      items[i].fail("diameters must increase: " + num(d) + " after " + num(p.d.back()));
    }
    if (i > 0 && f < p.F.back()) {
      items[i].fail("mass fractions must not decrease: " + num(f) + " after " + num(p.F.back()));
    }
    p.d.push_back(d);
    p.F.push_back(f);
  }
  if (p.F.front() != 0.0) items.front().fail("the first mass fraction must be 0, got " + num(p.F.front()));
  if (p.F.back() != 1.0) items.back().fail("the last mass fraction must be 1, got " + num(p.F.back()));
  return p;
}

Psd scaled(const Psd& psd, double factor) {
  if (!(factor > 0.0) || !std::isfinite(factor)) {
    throw std::invalid_argument("PSD scale factor must be > 0 and finite, got " + num(factor));
  }
  Psd out = psd;
  for (double& d : out.d) d *= factor;
  return out;
}

}  // namespace berm_sim
