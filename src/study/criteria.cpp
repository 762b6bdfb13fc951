#include "berm_sim/study/criteria.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace berm_sim {

CriteriaLines criteriaLines(const BermGeometry& g, Scenario scenario, std::optional<double> c1_override) {
  g.validate();
  CriteriaLines l;
  l.c1_x = g.top_width > 0.0 ? 0.5 * g.top_width : 0.0;
  if (c1_override) l.c1_x = *c1_override;
  l.c2_x = 0.5 * g.baseWidth();
  l.c2_applies = scenarioFacts(scenario).c2_applies;
  return l;
}

CriteriaResult evaluateCriteria(const std::vector<WheelTrack>& tracks, const CriteriaLines& lines) {
  if (tracks.empty()) throw std::invalid_argument("criteria: no wheel tracks");
  CriteriaResult r;
  r.max_wheel_pos_m = -std::numeric_limits<double>::infinity();
  for (const WheelTrack& tr : tracks) {
    if (tr.samples.empty()) throw std::invalid_argument("criteria: wheel track '" + tr.name + "' has no samples");
    WheelFigures f;
    f.name = tr.name;
    f.max_x_m = -std::numeric_limits<double>::infinity();
    double x0 = 0.0, z0 = 0.0, t_prev = -std::numeric_limits<double>::infinity();
    for (const WheelSample& s : tr.samples) {
      if (!(s.t >= t_prev)) throw std::invalid_argument("criteria: wheel track '" + tr.name + "' is not in time order");
      t_prev = s.t;
      const double x = s.centre.x(), z = s.centre.z();
      f.max_x_m = std::max(f.max_x_m, x);
      if (!f.touched && s.berm_contact) {
        f.touched = true;
        f.first_contact_t = s.t;
        x0 = x;
        z0 = z;
      }
      if (f.touched) {
        f.disp_m = std::max(f.disp_m, x - x0);
        f.climb_m = std::max(f.climb_m, z - z0);
      }
      if (x >= lines.c1_x) r.passed_c1 = true;
      if (lines.c2_applies && x >= lines.c2_x) r.passed_c2 = true;
    }
    r.touched = r.touched || f.touched;
    r.max_wheel_x_m = std::max(r.max_wheel_x_m, f.disp_m);
    r.max_wheel_pos_m = std::max(r.max_wheel_pos_m, f.max_x_m);
    r.max_climb_m = std::max(r.max_climb_m, f.climb_m);
    r.wheels.push_back(f);
  }
  return r;
}

}  // namespace berm_sim
