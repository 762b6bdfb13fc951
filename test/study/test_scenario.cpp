// End-to-end truck-berm runs (issue #5), CI-sized: S1 (reversing) into a
// short Tri H = 2 m berm (10 m long) at the coarse resolution (PSD x 2,
// ~2,500 particles), 3 s after the release, once slowly and once fast. The slow truck must stop before
// the centreline (C1); the fast one must pass it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <optional>
#include <string>
#include <unistd.h>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/berm_file.h"
#include "berm_sim/assets/materials_config.h"
#include "berm_sim/assets/psd.h"
#include "berm_sim/assets/yaml_util.h"
#include "berm_sim/core/world.h"
#include "berm_sim/study/berm.h"
#include "berm_sim/study/scenario.h"
#include "berm_sim/study/truck.h"

namespace berm_sim {
namespace {

std::string src(const std::string& rel) { return std::string(BERM_SIM_SOURCE_DIR) + "/" + rel; }

/// Rewrites a format-2 berm file as format 1: version 1, no material header
/// lines (the rest of the layout is the same), header length and checksum
/// fixed.
void toFormat1(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  std::string b((std::istreambuf_iterator<char>(in)), {});
  in.close();
  auto u32 = [&](std::size_t off) {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(static_cast<unsigned char>(b[off + i])) << (8 * i);
    return v;
  };
  auto put = [&](std::size_t off, std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b[off + i] = static_cast<char>(v >> (8 * i));
  };
  ASSERT_EQ(u32(8), 2u);
  const std::size_t h = u32(12);
  std::string header = b.substr(16, h), kept;
  for (std::size_t pos = 0; pos < header.size();) {
    const std::size_t end = header.find('\n', pos) + 1;
    if (header.compare(pos, 9, "material.") != 0) kept += header.substr(pos, end - pos);
    pos = end;
  }
  b.replace(16, h, kept);
  put(8, 1, 4);
  put(12, kept.size(), 4);
  std::uint64_t f = 0xcbf29ce484222325ull;
  for (std::size_t i = 0; i + 8 < b.size(); ++i) {
    f ^= static_cast<unsigned char>(b[i]);
    f *= 0x100000001b3ull;
  }
  put(b.size() - 8, f, 8);
  std::ofstream(file, std::ios::binary | std::ios::trunc) << b;
}

ScenarioSpec s1(double kmh, const std::string& berm_file) {
  ScenarioSpec s;
  s.scenario = Scenario::S1;
  s.speed_kmh = kmh;
  s.berm = bermGeometry("Tri", 2.0, 10.0);
  s.psd_scale = 2.0;
  s.psd = scaled(loadPsd(src("config/psd/waste_rock.yaml")), 2.0);
  s.resolution = "coarse";
  s.berm_file = berm_file;
  s.materials_file = src("config/materials.yaml");
  s.truck_config = src("config/truck.yaml");
  s.max_time_s = 3.0;  // the slow truck stops within it, the fast one has crossed C1
  s.threads = 2;
  return s;
}

void print(const ScenarioResult& r) {
  std::printf(
      "S1 %.0f km/h: %s (%s) after %.2f s, C1 %d, wheel %.2f m past contact, max wheel x %.2f m (C1 %.2f), climb "
      "%.2f m, first contact %.2f s, %zu particles, max penetration %.3g m, wall %.1f s\n",
      r.speed_kmh, r.stopped ? "stopped" : "not stopped", r.end_reason.c_str(), r.stop_time_s, r.criteria.passed_c1,
      r.criteria.max_wheel_x_m, r.criteria.max_wheel_pos_m, r.lines.c1_x, r.criteria.max_climb_m, r.first_contact_t,
      r.particles, r.max_penetration_m, r.wall_s);
}

TEST(Scenario, ReversingTruckStopsSlowAndPassesFast) {
  // The berm is generated once by the first run and reused (a sweep's use).
  const std::string file = "/tmp/test_scenario_" + std::to_string(::getpid()) + ".berm";
  ScenarioSpec slow = s1(5.0, "");
  slow.save_berm_file = file;
  const ScenarioResult a = runScenario(slow);
  print(a);
  const ScenarioResult b = runScenario(s1(30.0, file));
  print(b);
  // The generated file records what scenarioBermParams says, so a sweep that
  // finds it accepts it (checkScenarioBerm).
  EXPECT_EQ(readBermStateHeader(file).params, scenarioBermParams(s1(5.0, "")));
  EXPECT_NO_THROW(checkScenarioBerm(s1(5.0, ""), file));
  std::remove(file.c_str());

  EXPECT_EQ(a.particles, b.particles);
  EXPECT_GT(a.particles, 1500u);
  EXPECT_FALSE(a.lines.c2_applies);  // S1: C1 only
  EXPECT_EQ(a.lines.c1_x, 0.0);
  // Both reached the berm with the rear wheels first.
  EXPECT_GT(a.first_contact_t, 0.0);
  EXPECT_GT(b.first_contact_t, 0.0);
  EXPECT_LT(b.first_contact_t, a.first_contact_t);
  // The truck's leading point below the crest (the dump body's tail) starts
  // 0.5 m from the toe; the rear tyres, ~1.3 m further back, touch the
  // flank after ~1.3 s at 5 km/h (1.39 m/s).
  EXPECT_LT(a.first_contact_t, 2.0);
  // Slow: arrested on the near flank (it bounces back), short of the
  // centreline.
  EXPECT_TRUE(a.stopped);
  EXPECT_FALSE(a.criteria.passed_c1);
  EXPECT_LT(a.criteria.max_wheel_pos_m, a.lines.c1_x);
  // Fast: up the berm and over the centreline.
  EXPECT_TRUE(b.criteria.passed_c1);
  EXPECT_GT(b.criteria.max_wheel_x_m, a.criteria.max_wheel_x_m);
  EXPECT_GT(b.criteria.max_climb_m, 0.5);
  // Reversing: the truck faces away from the berm (yaw ~180 deg).
  const Vec3 fwd = a.final_pose.rot * Vec3::UnitX();
  EXPECT_LT(fwd.x(), -0.9);
  // No rock went through the soft tyre contacts (elasticity 1e8, Table 7):
  // the deepest overlap stays well below a tyre's 2 m radius.
  EXPECT_LT(a.max_penetration_m, 0.5);
  EXPECT_LT(b.max_penetration_m, 0.5);
}

// model.md section 6 and issue #5's initial state, checked at the release
// (no step taken), on an empty berm file so that only the truck is built:
// heading from beta (reversing in S1), every body at the approach velocity,
// each tyre rolling (its contact point at rest along the heading), and in S4
// the body parallel to the berm with half the speed toward it.
TEST(Scenario, EachScenarioReleasesTheTruckAsSectionSixSays) {
  const std::string file = "/tmp/test_scenario_empty_" + std::to_string(::getpid()) + ".berm";
  BermState st;
  st.params = scenarioBermParams(s1(10.0, ""));
  st.params.length_m = 60.0;
  saveBermState(file, st);
  struct Case {
    const char* scenario;
    std::optional<double> beta_deg;  // unset: the scenario's default
    double heading_deg;       // chassis x axis from the berm's x axis (toward the berm)
    double toward, along;     // velocity components / v: +x (toward the berm), +y (along it)
  };
  const std::optional<double> unset;
  const double c30 = std::cos(30.0 * M_PI / 180.0), c10 = std::cos(10.0 * M_PI / 180.0);
  const Case cases[] = {
      {"S1", unset, 180.0, 1.0, 0.0},   // reversing, beta 90: the rear faces the berm
      {"S2", unset, 0.0, 1.0, 0.0},     // head-on
      {"S3", 30.0, 60.0, 0.5, c30},   // beta from the berm axis: sin(beta) toward it
      {"S3", 10.0, 80.0, std::sin(10.0 * M_PI / 180.0), c10},
      {"S4", unset, 90.0, 0.5, std::sqrt(0.75)},  // body along the berm, skid ratio 0.5
  };
  const double v = 20.0 / 3.6;
  for (const Case& c : cases) {
    ScenarioSpec spec = s1(20.0, file);
    spec.scenario = parseScenario(c.scenario);
    spec.angle_deg = c.beta_deg;
    spec.threads = 1;
    ScenarioRun run(spec);
    const World& w = run.world();
    const Truck& truck = run.truck();
    const Body& chassis = w.body(truck.chassis());
    const Vec3 fwd = chassis.pose.rot * Vec3::UnitX();
    const double heading = std::atan2(fwd.y(), fwd.x()) * 180.0 / M_PI;
    std::printf("%s beta %g deg: heading %.3f deg (expected %.1f), v/v0 = (%.4f, %.4f, %.4f)\n", c.scenario,
                run.partial().angle_deg, heading, c.heading_deg, chassis.v.x() / v, chassis.v.y() / v,
                chassis.v.z() / v);
    EXPECT_NEAR(std::remainder(heading - c.heading_deg, 360.0), 0.0, 0.1) << c.scenario;
    EXPECT_NEAR(std::fabs(fwd.z()), 0.0, 0.02) << c.scenario;  // the chassis rests level
    // Every body moves with the chassis (its axis carries the settled
    // pitch, so the horizontal parts are within cos(pitch) of the target).
    for (std::uint32_t b : truck.bodies()) {
      const Body& body = w.body(b);
      if (body.shaft) continue;
      EXPECT_NEAR(body.v.x(), c.toward * v, 1e-3 * v) << c.scenario << " body " << b;
      EXPECT_NEAR(body.v.y(), c.along * v, 1e-3 * v) << c.scenario << " body " << b;
      EXPECT_NEAR(body.v.z(), 0.0, 0.02 * v) << c.scenario << " body " << b;
      EXPECT_LT((body.v - chassis.v).norm(), 1e-12 * v) << c.scenario << " body " << b;
    }
    // Rolling along the heading: the point of each tyre under its centre
    // (on the terrain, z = 0) moves only across the heading (S4's skid).
    // The wheels are spun up with the tyre ring's radius, and the ring rests
    // on the terrain with only its contact overlap (the tyre's compliance is
    // between hub and ring), so the slip is a small fraction of a per cent.
    const double rolling = std::fabs(c.toward * fwd.x() + c.along * fwd.y()) * v;
    ASSERT_EQ(run.tyres().size(), 6u);
    double worst = 0.0;
    for (std::uint32_t t : run.tyres()) {
      const Body& tyre = w.body(t);
      const Vec3 contact_v = tyre.v + tyre.w.cross(Vec3(0.0, 0.0, -tyre.pose.pos.z()));
      const double slip = contact_v.dot(fwd);
      worst = std::max(worst, std::fabs(slip) / v);
      EXPECT_LT(std::fabs(slip), 5e-3 * v) << c.scenario << " tyre " << t;
      EXPECT_NEAR(tyre.w.norm() * tyre.pose.pos.z(), rolling, 5e-3 * v) << c.scenario << " tyre " << t;
    }
    std::printf("  largest tyre slip along the heading %.2e of v; rolling speed %.4f of v\n", worst, rolling / v);
  }
  std::remove(file.c_str());
}

// A truck that rides along the berm beyond one of its ends ends the run as
// "berm_end" (docs/fidelity.md, S3 at beta 10 deg: past the end, the end wall
// holds the rock; the study's berm has no such wall). On a berm file without
// particles, S3 at beta 10 deg runs along y at v cos 10 deg and toward the
// berm at only v sin 10 deg: it reaches y = 61 m (about 7 s) long before its
// wheels are 2.5 m past the far toe ("passed": over 10 s).
TEST(Scenario, ATruckThatRidesBeyondABermEndEndsTheRunThere) {
  const BermEndLimits inside = bermEndLimits(10.0, 25.0, 60.0);
  EXPECT_EQ(inside.y_lo, -1.0);
  EXPECT_EQ(inside.y_hi, 61.0);
  EXPECT_FALSE(beyondBermEnd(inside, 0.5, 60.9));
  EXPECT_TRUE(beyondBermEnd(inside, 0.5, 61.1));
  EXPECT_TRUE(beyondBermEnd(inside, -1.1, 20.0));
  // A truck wider than the berm is long starts beyond both ends: 1 m more.
  const BermEndLimits wide = bermEndLimits(-2.0, 8.0, 6.0);
  EXPECT_EQ(wide.y_lo, -3.0);
  EXPECT_EQ(wide.y_hi, 9.0);
  EXPECT_FALSE(beyondBermEnd(wide, -2.9, 8.9));
  EXPECT_TRUE(beyondBermEnd(wide, -2.0, 9.1));

  const std::string file = "/tmp/test_scenario_berm_end_" + std::to_string(::getpid()) + ".berm";
  BermState st;
  st.params = scenarioBermParams(s1(10.0, ""));
  st.params.length_m = 60.0;
  saveBermState(file, st);
  ScenarioSpec spec = s1(20.0, file);
  spec.scenario = Scenario::S3;
  spec.angle_deg = 10.0;
  spec.max_time_s = 12.0;
  spec.threads = 1;
  const ScenarioResult r = runScenario(spec);
  std::remove(file.c_str());
  ASSERT_FALSE(r.chassis.empty());
  const double y_end = r.chassis.back().pose.pos.y();
  std::printf("S3 beta 10 deg on an empty 60 m berm: %s after %.2f s, chassis at y %.2f m\n", r.end_reason.c_str(),
              r.chassis.back().t, y_end);
  EXPECT_EQ(r.end_reason, "berm_end");
  EXPECT_FALSE(r.stopped);
  // The bumper is about 7.5 m ahead of the chassis centre, along y here.
  EXPECT_GT(y_end, 60.0 - 9.0);
  EXPECT_LT(y_end, 60.0);
  EXPECT_LT(r.chassis.back().t, spec.max_time_s - 1.0);
}

TEST(Scenario, BackAnalysisBermIsTheFullScaleTest) {
  // model.md section 3: height 1.8 m, top width 3.2 m, base width 9.5 m, 30 m.
  const BermGeometry g = backAnalysisBerm();
  EXPECT_DOUBLE_EQ(g.height, 1.8);
  EXPECT_DOUBLE_EQ(g.top_width, 3.2);
  EXPECT_NEAR(g.baseWidth(), 9.5, 1e-12);
  EXPECT_NEAR(g.batter_deg, 29.74, 0.01);
  EXPECT_DOUBLE_EQ(g.length, 30.0);
  // Per-side figures: the largest over each side's tyres.
  ScenarioResult r;
  WheelFigures a, b, c;
  a.name = "tyre_rear_left_outer";
  a.climb_m = 0.7;
  a.disp_m = 1.2;
  b.name = "tyre_rear_left_inner";
  b.climb_m = 0.5;
  b.disp_m = 1.6;
  c.name = "tyre_rear_right_outer";
  c.climb_m = 0.57;
  c.disp_m = 2.0;
  r.criteria.wheels = {a, b, c};
  SideFigures l, rt;
  sideFigures(r, l, rt);
  EXPECT_EQ(l.climb_m, 0.7);
  EXPECT_EQ(l.disp_m, 1.6);
  EXPECT_EQ(rt.climb_m, 0.57);
  EXPECT_EQ(rt.disp_m, 2.0);
}

TEST(Scenario, RejectsBadSpecs) {
  ScenarioSpec s = s1(250.0, "");
  EXPECT_THROW(runScenario(s), std::invalid_argument);
  s = s1(10.0, "");
  s.angle_deg = 95.0;
  EXPECT_THROW(runScenario(s), std::invalid_argument);
  s = s1(10.0, "/nonexistent/berm.berm");
  EXPECT_ANY_THROW(runScenario(s));
}

// Issue #30: a berm file's material ids are any uint16 and its checksum may
// be valid; an id the run's material table does not hold is refused when the
// berm goes into the world (before: id 6 silently took the default material,
// an id of 32 or more read outside the pair table and crashed the run).
// Format 2 names its ids (a name the run lacks is refused:
// Scenario.ABermFileKeepsItsMaterialsWhenTheMaterialsFileIsReordered), so the
// id check is for a format-1 file: written here as format 2 and turned into
// format 1 byte by byte (the layouts differ only in the version and the
// material header lines).
TEST(Scenario, ABermFileWithAnUnknownMaterialIdIsRefused) {
  const std::string file = "/tmp/test_scenario_material_" + std::to_string(::getpid()) + ".berm";
  for (const std::uint16_t id : {std::uint16_t(6), std::uint16_t(40), std::uint16_t(65535)}) {
    BermState st;
    st.params = scenarioBermParams(s1(5.0, ""));
    st.particles.add(Vec3(0.0, 5.0, 0.1), 0.1, 2600.0, 1);  // rock
    st.particles.add(Vec3(0.0, 5.5, 0.1), 0.1, 2600.0, id);
    st.materials = {{1, "rock"}, {id, "unnamed"}};
    saveBermState(file, st);  // a valid file: the saver computes the checksum
    toFormat1(file);
    ScenarioSpec spec = s1(10.0, file);
    spec.presettle_s = 0.0;
    spec.threads = 1;
    try {
      ScenarioRun run(spec);
      ADD_FAILURE() << "material id " << id << " was accepted";
    } catch (const AssetError& e) {
      const std::string m = e.what();
      EXPECT_EQ(e.file(), file) << m;
      EXPECT_EQ(e.element(), "particle 1 material") << m;
      EXPECT_NE(m.find("material id " + std::to_string(id) + " is not in the material table"), std::string::npos) << m;
      EXPECT_NE(m.find("1 rock"), std::string::npos) << m;
    }
  }
  std::remove(file.c_str());
}

// Issue #30 (failure 5): a berm file stored material-table indices, so
// reordering config/materials.yaml's materials changed every run on an
// existing berm (a probe moved the stopping position 1.19 -> 1.66 m). Format 2
// stores the names and the run maps them to its ids by name.
TEST(Scenario, ABermFileKeepsItsMaterialsWhenTheMaterialsFileIsReordered) {
  const std::string tag = std::to_string(::getpid());
  const std::string file = "/tmp/test_scenario_names_" + tag + ".berm";
  const std::string reordered = "/tmp/test_scenario_materials_" + tag + ".yaml";
  const std::string defaults = src("config/materials.yaml");
  {
    std::ifstream in(defaults);
    std::stringstream text;
    text << in.rdbuf();
    std::string yaml = text.str();
    const std::string list = "materials: [rock, terrain, tyre, steel]";
    const std::size_t at = yaml.find(list);
    ASSERT_NE(at, std::string::npos);
    yaml.replace(at, list.size(), "materials: [terrain, tyre, steel, rock]");
    std::ofstream(reordered) << yaml;
  }
  // Saved from a world with the materials in their default order.
  World gen;
  const BermMaterials gm = setupBermMaterials(gen.materials(), loadMaterials(defaults));
  BermState st;
  st.params = scenarioBermParams(s1(5.0, ""));
  for (int i = 0; i < 4; ++i) st.particles.add(Vec3(0.0, 5.0 + 0.5 * i, 0.1), 0.1, 2600.0, gm.rock);
  st.materials = bermMaterialNames(gen.materials());
  saveBermState(file, st);
  EXPECT_EQ(st.materials.at(gm.rock), "rock");

  ScenarioSpec spec = s1(10.0, file);
  spec.presettle_s = 0.0;
  spec.threads = 1;
  spec.materials_file = reordered;
  {
    ScenarioRun run(spec);
    const MaterialTable& mt = run.world().materials();
    ASSERT_NE(mt.id("rock"), gm.rock) << "the reordered file must give rock another id";
    EXPECT_EQ(mt.id("terrain"), gm.rock);  // the id the file's particles have
    ASSERT_EQ(run.world().particles().size(), 4u);
    for (std::uint16_t m : run.world().particles().material) EXPECT_EQ(m, mt.id("rock"));
  }
  spec.materials_file.clear();
  {
    ScenarioRun run(spec);
    for (std::uint16_t m : run.world().particles().material) EXPECT_EQ(m, run.world().materials().id("rock"));
  }

  // A material the run's materials lack is refused, by name.
  st.materials[gm.rock] = "granite";
  saveBermState(file, st);
  try {
    ScenarioRun run(spec);
    ADD_FAILURE() << "a berm of granite was accepted";
  } catch (const AssetError& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.file(), file) << m;
    EXPECT_EQ(e.element(), "material 'granite'") << m;
    EXPECT_NE(m.find("the berm file's material 'granite' (file id " + std::to_string(gm.rock) + ", 4 particles) is "
                     "not among this run's materials"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("1 rock"), std::string::npos) << m;
  }
  std::remove(file.c_str());
  std::remove(reordered.c_str());
}

// Format-1 berm files (no material names; docs/berm_file_format.md "Format 1
// files") load with their ids taken as the run's, and a warning saying so.
TEST(Scenario, ABermFileOfFormat1LoadsWithTheRunsMaterialIdsAndAWarning) {
  ScenarioSpec spec = s1(10.0, std::string(BERM_SIM_TEST_DATA) + "/berm/format1_rock_terrain.berm");
  spec.presettle_s = 0.0;
  spec.threads = 1;
  ::testing::internal::CaptureStderr();
  ScenarioRun run(spec);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("berm_sim: warning: " + spec.berm_file +
                     ": berm file format 1 stores material ids without their names; assuming they are this run's "
                     "material ids (0 default, 1 rock, 2 terrain"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("regenerate the berm"), std::string::npos) << err;
  const MaterialTable& mt = run.world().materials();
  std::size_t rock = 0, terrain = 0;
  for (std::uint16_t m : run.world().particles().material) {
    rock += m == mt.id("rock");
    terrain += m == mt.id("terrain");
  }
  EXPECT_EQ(rock, 2u);  // the fixture's ids 1, 1, 2 under the default order
  EXPECT_EQ(terrain, 1u);
}

// Issue #30: a run on a berm file reported the resolution of its options
// (the default "coarse") whatever the file's PSD scale; the label now comes
// from the file: 1 full, 2 coarse, anything else custom.
TEST(Scenario, TheResolutionOfABermFileRunIsTheFilesPsdScale) {
  const std::string file = "/tmp/test_scenario_resolution_" + std::to_string(::getpid()) + ".berm";
  const std::pair<double, const char*> cases[] = {{1.0, "full"}, {1.4, "medium"}, {2.0, "coarse"}, {0.5, "custom"}};
  for (const auto& [scale, label] : cases) {
    BermState st;
    st.params = scenarioBermParams(s1(5.0, ""));
    st.params.psd_scale = scale;
    st.particles.add(Vec3(0.0, 5.0, 0.1), 0.1, 2600.0, 1);
    st.materials = {{1, "rock"}};
    saveBermState(file, st);
    ScenarioSpec spec = s1(10.0, file);  // resolution "coarse", PSD x 2
    spec.presettle_s = 0.0;
    spec.threads = 1;
    ScenarioRun run(spec);
    EXPECT_EQ(run.partial().resolution, label) << "psd_scale " << scale;
    EXPECT_EQ(run.partial().psd_scale, scale);
    EXPECT_EQ(resolutionLabel(scale), label);
  }
  std::remove(file.c_str());
}

// Issue #30: strings from a berm file's header (the geometry becomes
// "berm") went into result.json with only '"' and '\' escaped, so a
// control character in them made the JSON invalid.
TEST(Scenario, ResultJsonEscapesEveryControlCharacter) {
  ScenarioResult r;
  r.scenario = Scenario::S2;
  r.berm = "Tri\x01\ttab\nline\"q\\b\x1f\x7f";
  r.resolution = "coarse";
  const std::string json = scenarioJson(r);
  for (const char c : json) {
    EXPECT_FALSE(static_cast<unsigned char>(c) < 0x20 || c == 0x7f) << "raw control character " << int(c) << " in " << json;
  }
  EXPECT_NE(json.find("\"berm\": \"Tri\\u0001\\u0009tab\\u000aline\\\"q\\\\b\\u001f\\u007f\""), std::string::npos) << json;
  // It reads back (JSON is YAML) to the same string.
  const YamlNode y = YamlNode::parse(json, "result.json");
  EXPECT_EQ(y.getString("berm"), r.berm);
}

TEST(Scenario, ABermFileMadeWithOtherGenerationParametersIsRefused) {
  const std::string file = "/tmp/test_scenario_params_" + std::to_string(::getpid()) + ".berm";
  const ScenarioSpec spec = s1(5.0, "");
  BermState st;
  st.params = scenarioBermParams(spec);
  st.particles.add(Vec3(0, 0, 0.1), 0.1, 2600.0, 0);
  st.materials = {{0, "default"}};
  saveBermState(file, st);
  EXPECT_NO_THROW(checkScenarioBerm(spec, file));
  // A berm of an earlier version, relaxed on the fill's threshold: no
  // relax_ke_factor note.
  BermState old = st;
  old.params.notes.erase(std::remove_if(old.params.notes.begin(), old.params.notes.end(),
                                        [](const auto& kv) { return kv.first == "relax_ke_factor"; }),
                         old.params.notes.end());
  ASSERT_EQ(old.params.notes.size() + 1, st.params.notes.size());
  saveBermState(file, old);
  try {
    checkScenarioBerm(spec, file);
    ADD_FAILURE() << "accepted a berm without relax_ke_factor";
  } catch (const AssetError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(file), std::string::npos) << m;
    EXPECT_NE(m.find("note.relax_ke_factor: (absent) in the file, 0.01 expected"), std::string::npos) << m;
  }
  // Another seed is another berm.
  BermState seeded = st;
  seeded.params.seed += 1;
  saveBermState(file, seeded);
  EXPECT_THROW(checkScenarioBerm(spec, file), AssetError);
  std::remove(file.c_str());
  // Not a berm file at all.
  EXPECT_THROW(checkScenarioBerm(spec, "/nonexistent/berm.berm"), AssetError);
}

// The presets of --resolution: each name gives its PSD scale and back; a
// study spec at a preset has its PSD scaled by it (the largest diameter of
// the 60-700 mm curve times the scale).
TEST(Scenario, ResolutionPresetsNameTheirPsdScale) {
  for (const ResolutionPreset& p : kResolutionPresets) {
    EXPECT_EQ(resolutionLabel(resolutionPsdScale(p.name)), p.name);
    const ScenarioSpec s = studyScenarioSpec(Scenario::S1, "tri", 2.0, 10.0, p.name);
    EXPECT_EQ(s.psd_scale, p.psd_scale);
    EXPECT_NEAR(s.psd.d.back(), 0.7 * p.psd_scale, 1e-12) << p.name;
  }
  EXPECT_DOUBLE_EQ(resolutionPsdScale("medium"), 1.4);
  EXPECT_THROW(resolutionPsdScale("fine"), std::invalid_argument);
  EXPECT_EQ(resolutionNames(), "coarse, medium or full");
}

// The node bounds a request's particles by this estimate before generating
// (issue #30): it matches the counts of berms generated at full resolution
// (berm.h: Tri H 2 m, 30 m: 61,031; Tra2 H 4 m, 60 m: 696,843) within 10 %,
// and grows with the resolution (coarse: 1/8 of the particles).
TEST(Scenario, EstimatedBermParticlesMatchGeneratedBerms) {
  const ScenarioSpec tri = studyScenarioSpec(Scenario::S2, "tri", 2.0, 20.0, "full", 30.0);
  EXPECT_NEAR(estimatedBermParticles(tri), 61031.0, 6100.0);
  const ScenarioSpec tra2 = studyScenarioSpec(Scenario::S3, "tra2", 4.0, 20.0, "full", 60.0);
  EXPECT_NEAR(estimatedBermParticles(tra2), 696843.0, 69700.0);
  const ScenarioSpec coarse = studyScenarioSpec(Scenario::S2, "tri", 2.0, 20.0, "coarse", 30.0);
  EXPECT_NEAR(estimatedBermParticles(coarse) * 8.0, estimatedBermParticles(tri), 1e-6 * estimatedBermParticles(tri));
}

}  // namespace
}  // namespace berm_sim
