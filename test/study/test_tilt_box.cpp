// The tilt-box calibration rig (issue #4, test 2; model.md section 3).
//
// The full test (0.72 m rig, PSD x 0.1, ~90,000 particles) takes hours on
// two cores: `berm_sim validate tilt-box` runs it. CI runs a reduced rig:
// half the inside width (0.36 m), compartments 0.1 m high, a narrow test PSD
// (25-35 mm, so the rig is still ~12 particles wide and 3 high per
// compartment; a coarse scaling of the study's PSD, x 0.25 with 175 mm
// boulders, jams such a small rig), ~900 particles, tilted at 4 deg/s. What
// is checked is the rig's physics: a low-friction sample slides off at a
// low angle, the calibrated friction pair holds it clearly steeper (the
// study's parametric result: the angle rises with mu_s and mu_r), and the
// frame rises as the shear zone dilates.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "berm_sim/assets/materials_config.h"
#include "berm_sim/assets/psd.h"
#include "berm_sim/study/tilt_box.h"

namespace berm_sim {
namespace {

std::string src(const std::string& rel) { return std::string(BERM_SIM_SOURCE_DIR) + "/" + rel; }

TiltBoxSpec reducedRig(double mu_s, double mu_r) {
  TiltBoxSpec s;
  s.psd = loadPsd(src("config/psd/narrow_25_35mm.yaml"));
  s.psd_scale = 1.0;
  s.compartment_height = 0.1;
  s.materials = loadMaterials(src("config/materials.yaml"));
  s.mu_s = mu_s;
  s.mu_r = mu_r;
  s.inside = 0.36;
  s.seed = 3;
  s.h = 2e-3;
  s.iterations = 50;
  s.tilt_rate_deg_s = 4.0;
  s.threads = 2;
  return s;
}

void print(const char* what, const TiltBoxResult& r) {
  std::printf(
      "%s: tilt %.2f deg (slid %d), onset %.2f deg, total slide 10 mm at %.2f deg, creep %.2f mm, %zu particles (%zu upper, %zu unplaced), packing %.3f, "
      "rock %.1f kg, frame %.1f kg, lift %.2f mm, %.1f sweeps/step, %llu steps, wall %.1f s\n",
      what, r.tilt_deg, r.slid, r.onset_deg, r.slide_deg, 1e3 * r.creep_m, r.particles, r.particles_upper, r.unplaced, r.packing_fraction,
      r.rock_mass_kg, r.frame_mass_kg, 1e3 * r.max_lift_m, r.mean_iterations, (unsigned long long)r.steps,
      r.wall_s);
}

TEST(TiltBox, ReducedRigAngleRisesWithFriction) {
  const TiltBoxResult low = runTiltBox(reducedRig(0.1, 0.0));
  print("mu_s 0.1 mu_r 0", low);
  const TiltBoxResult cal = runTiltBox(reducedRig(0.5, 0.2));
  print("mu_s 0.5 mu_r 0.2", cal);
  for (const TiltBoxResult* r : {&low, &cal}) {
    ASSERT_GT(r->particles, 700u);
    EXPECT_GT(r->particles_upper, r->particles / 3);
    EXPECT_GT(r->packing_fraction, 0.4);
    EXPECT_LT(r->packing_fraction, 0.7);
    EXPECT_TRUE(r->slid);
    // By default the upper compartment slides off where its total slide
    // passes 10 mm, after the 1 mm onset; creep is only defined with a
    // slip window.
    EXPECT_GT(r->slide_deg, 0.0);
    EXPECT_LE(r->onset_deg, r->slide_deg);
    EXPECT_EQ(r->slide_deg, r->tilt_deg);
    EXPECT_EQ(r->creep_m, 0.0);
  }
  // Plywood frame: 4 walls 0.035 m x 0.1 m, 600 kg/m^3.
  EXPECT_NEAR(low.frame_mass_kg, 600 * 0.035 * 0.1 * (2 * (0.36 + 0.07) + 2 * 0.36), 1e-9);
  // Spheres with mu_s = 0.1 and free rolling shear at a low angle. On this
  // small rig the angle scatters with the sample: 36.1 deg for seed 3 (this
  // test) and 27.1 deg for seed 1 when written, 32.4 deg for seed 3 since
  // the spin-friction row (33.4 deg by a slip of 10 mm within 0.5 s), hence
  // the loose bands.
  EXPECT_LT(low.tilt_deg, 40.0);
  EXPECT_GT(low.tilt_deg, 10.0);
  // The calibrated pair holds the same-seed sample steeper: 43.9 deg (seed 3)
  // and 39.6 deg (seed 1) when written, 42.9 deg (seed 3) since the
  // spin-friction row (43.1 deg by a slip of 10 mm within 0.5 s); the
  // 39-43 deg target is for the full rig.
  EXPECT_GT(cal.tilt_deg, low.tilt_deg + 5.0);
  EXPECT_GT(cal.tilt_deg, 33.0);
  EXPECT_LT(cal.tilt_deg, 48.0);
  // The dense, rough sample dilates as it shears: the frame rises.
  EXPECT_GT(cal.max_lift_m, 1e-4);
}

TEST(TiltBox, ASlipWindowWaitsForASlip) {
  // With a slip window the compartment slides off only when it has slid
  // 10 mm within the window; the creep before it does not count. The CI rig
  // at mu_s 0.1 crept 6.7 mm before a slip at 33.4 deg, 1 deg after its
  // total slide passed 10 mm (32.4 deg).
  TiltBoxSpec s = reducedRig(0.1, 0.0);
  s.slip_window_s = 0.5;
  const TiltBoxResult r = runTiltBox(s);
  print("mu_s 0.1 mu_r 0, slip window 0.5 s", r);
  ASSERT_TRUE(r.slid);
  EXPECT_GT(r.slide_deg, 0.0);
  EXPECT_GT(r.tilt_deg, r.slide_deg);
  EXPECT_GT(r.creep_m, 0.0);
  EXPECT_LT(r.tilt_deg, 40.0);
}

TEST(TiltBox, RejectsBadInput) {
  TiltBoxSpec s = reducedRig(0.5, 0.2);
  s.tilt_rate_deg_s = 0.0;
  EXPECT_THROW(runTiltBox(s), std::invalid_argument);
  s = reducedRig(0.5, 0.2);
  s.compartment_height = 0.03;  // smaller than the largest particle (35 mm)
  EXPECT_THROW(runTiltBox(s), std::invalid_argument);
  s = reducedRig(-0.1, 0.2);
  EXPECT_THROW(runTiltBox(s), std::invalid_argument);
  s = reducedRig(0.5, 0.2);
  s.max_tilt_deg = 95.0;
  EXPECT_THROW(runTiltBox(s), std::invalid_argument);
  s = reducedRig(0.5, 0.2);
  s.slip_window_s = 0.5 * s.h;  // shorter than a step (0 is the total slide)
  EXPECT_THROW(runTiltBox(s), std::invalid_argument);
  s.slip_window_s = 1.0 / 0.0;
  EXPECT_THROW(runTiltBox(s), std::invalid_argument);
  s.slip_window_s = -0.5;
  EXPECT_THROW(runTiltBox(s), std::invalid_argument);
  s = reducedRig(0.5, 0.2);
  s.materials.names = {"rock"};
  EXPECT_THROW(runTiltBox(s), std::invalid_argument);
}

}  // namespace
}  // namespace berm_sim
