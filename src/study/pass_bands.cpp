// The validations' checks on their results (pass_bands.h).
#include "berm_sim/study/pass_bands.h"

#include "berm_sim/study/berm.h"
#include "berm_sim/study/scenario.h"
#include "berm_sim/study/tilt_box.h"
#include "berm_sim/study/truck_validation.h"

namespace berm_sim {

bool passes(const AxleLoads& a) {
  const double table_pct = 100.0 * a.table_front_kN / (a.table_front_kN + a.table_rear_kN);
  return axleLoadPasses(a.front_kN / a.table_front_kN - 1.0) && axleLoadPasses(a.rear_kN / a.table_rear_kN - 1.0) &&
         frontSharePasses(a.front_pct, table_pct);
}

bool passes(const CoastDownResult& r) { return coastDownPasses(r.rolling_resistance_pct, r.r2); }

bool passes(const BounceResult& r) { return bounceFrequencyPasses(r.f_measured_hz / r.f_heave_2dof_hz); }

bool passes(const StraightLineResult& r, double required_distance_m) {
  return r.distance_m >= required_distance_m && headingPasses(r.max_heading_change_deg) &&
         jointErrorsPass(r.joint_pos_first_m, r.joint_pos_last_m, r.joint_ang_first_rad, r.joint_ang_last_rad);
}

bool passes(const BermReport& b) { return batterPasses(b.batter_deg_left, b.batter_deg_right); }

std::optional<bool> passes(const TiltBoxResult& r, double mu_s, double mu_r) {
  if (!isTiltBoxCalibration(mu_s, mu_r)) return std::nullopt;
  return tiltPasses(r.slid, r.tilt_deg);
}

bool passes(const SideFigures& s) { return backAnalysisSidePasses(s.climb_m, s.disp_m); }

}  // namespace berm_sim
