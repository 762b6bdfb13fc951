// PSD files (config/psd/*.yaml, format berm_sim_psd/1): loading and errors.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "asset_test_util.h"
#include "berm_sim/assets/psd.h"

namespace berm_sim {
namespace {

using test::TempDir;
using test::throwsAssetError;

const std::string kDefault = std::string(BERM_SIM_SOURCE_DIR) + "/config/psd/waste_rock.yaml";

TEST(Psd, LoadsTheDefaultCurve) {
  const Psd p = loadPsd(kDefault);
  EXPECT_EQ(p.file, kDefault);
  EXPECT_EQ(p.name, "waste_rock_60_700mm");
  EXPECT_DOUBLE_EQ(p.density, 2600.0);
  ASSERT_EQ(p.d.size(), 12u);
  ASSERT_EQ(p.F.size(), 12u);
  EXPECT_DOUBLE_EQ(p.d.front(), 0.06);
  EXPECT_DOUBLE_EQ(p.d.back(), 0.7);
  EXPECT_DOUBLE_EQ(p.F.front(), 0.0);
  EXPECT_DOUBLE_EQ(p.F.back(), 1.0);
  EXPECT_DOUBLE_EQ(p.d[6], 0.25);
  EXPECT_DOUBLE_EQ(p.F[6], 0.422);
  for (std::size_t i = 1; i < p.d.size(); ++i) {
    EXPECT_GT(p.d[i], p.d[i - 1]);
    EXPECT_GE(p.F[i], p.F[i - 1]);
  }
}

TEST(Psd, DensityIsOptional) {
  TempDir dir("psd_density");
  const std::string f = dir.write("p.yaml", "format: berm_sim_psd/1\nname: two\npoints: [[0.1, 0], [0.2, 1]]\n");
  const Psd p = loadPsd(f);
  EXPECT_DOUBLE_EQ(p.density, 2600.0);
  EXPECT_EQ(p.d, (std::vector<double>{0.1, 0.2}));
  EXPECT_EQ(p.F, (std::vector<double>{0.0, 1.0}));
}

TEST(Psd, ScaledMultipliesDiametersOnly) {
  const Psd p = loadPsd(kDefault);
  const Psd s = scaled(p, 0.1);
  ASSERT_EQ(s.d.size(), p.d.size());
  for (std::size_t i = 0; i < p.d.size(); ++i) {
    EXPECT_DOUBLE_EQ(s.d[i], 0.1 * p.d[i]);
    EXPECT_DOUBLE_EQ(s.F[i], p.F[i]);
  }
  EXPECT_EQ(s.density, p.density);
  EXPECT_THROW(scaled(p, 0.0), std::invalid_argument);
  EXPECT_THROW(scaled(p, -1.0), std::invalid_argument);
}

struct BadCase {
  const char* what;
  const char* text;
  const char* element;
  const char* message;
};

TEST(Psd, ErrorsNameFileAndKey) {
  const std::string head = "format: berm_sim_psd/1\nname: bad\n";
  const BadCase cases[] = {
      {"wrong format", "format: berm_sim_psd/2\nname: x\npoints: [[0.1, 0], [0.2, 1]]\n", "format",
       "unknown format 'berm_sim_psd/2'"},
      {"missing points", "format: berm_sim_psd/1\nname: x\n", "", "points"},
      {"unknown key", "format: berm_sim_psd/1\nname: x\ncolour: red\npoints: [[0.1, 0], [0.2, 1]]\n", "colour",
       ""},
      {"one point", "points: [[0.1, 0]]\n", "points", "at least 2 points"},
      {"not a pair", "points: [[0.1, 0], [0.2, 1, 3]]\n", "points[1]", ""},
      {"zero diameter", "points: [[0.0, 0], [0.2, 1]]\n", "points[0]", "diameter must be in [1e-06, 100] m"},
      {"negative diameter", "points: [[-0.1, 0], [0.2, 1]]\n", "points[0]", "diameter must be in [1e-06, 100] m"},
      {"non-increasing diameter", "points: [[0.1, 0], [0.3, 0.5], [0.3, 1]]\n", "points[2]",
       "diameters must increase"},
      {"decreasing fraction", "points: [[0.1, 0], [0.2, 0.6], [0.3, 0.5], [0.4, 1]]\n", "points[2]",
       "must not decrease"},
      {"not starting at 0", "points: [[0.1, 0.1], [0.2, 1]]\n", "points[0]", "first mass fraction must be 0"},
      {"not ending at 1", "points: [[0.1, 0], [0.2, 0.9]]\n", "points[1]", "last mass fraction must be 1"},
      {"fraction above 1", "points: [[0.1, 0], [0.2, 1.5]]\n", "points[1]", "in [0, 1]"},
      {"zero density", "density: 0\npoints: [[0.1, 0], [0.2, 1]]\n", "density", "must be in [100, 30000] kg/m^3"},
  };
  TempDir dir("psd_errors");
  int k = 0;
  for (const BadCase& c : cases) {
    const std::string text = std::string(c.text).rfind("format:", 0) == 0 ? c.text : head + c.text;
    const std::string f = dir.write("bad" + std::to_string(k++) + ".yaml", text);
    EXPECT_TRUE(throwsAssetError([&] { loadPsd(f); }, f, c.element, c.message)) << c.what;
  }
  EXPECT_TRUE(throwsAssetError([&] { loadPsd(dir.path().string() + "/none.yaml"); },
                               dir.path().string() + "/none.yaml", "", ""));
}

// Diameters and the density are bounded to a physical range (#30, found by
// the PSD fuzz target's check: a point at 1e-200 m was accepted, the
// sampler's number weights (d^-3) overflowed and it drew NaN diameters; a
// density of 1e-300 kg/m^3 was accepted too).
TEST(Psd, DiametersAndDensityOutsideTheirPhysicalRangeAreRefused) {
  const std::string head = "format: berm_sim_psd/1\nname: bad\n";
  const BadCase cases[] = {
      {"tiny diameter", "points: [[1e-200, 0], [1, 1]]\n", "points[0]", "diameter must be in [1e-06, 100] m, got 1e-200"},
      {"huge diameter", "points: [[1, 0], [1e300, 1]]\n", "points[1]", "diameter must be in [1e-06, 100] m, got 1e+300"},
      {"tiny density", "density: 1e-300\npoints: [[0.1, 0], [0.2, 1]]\n", "density", "must be in [100, 30000]"},
      {"huge density", "density: 1e6\npoints: [[0.1, 0], [0.2, 1]]\n", "density", "must be in [100, 30000]"},
  };
  TempDir dir("psd_range");
  int k = 0;
  for (const BadCase& c : cases) {
    const std::string f = dir.write("bad" + std::to_string(k++) + ".yaml", head + c.text);
    EXPECT_TRUE(throwsAssetError([&] { loadPsd(f); }, f, c.element, c.message)) << c.what;
  }
  // The range's ends load.
  const Psd p = loadPsd(dir.write("ends.yaml", head + "density: 100\npoints: [[1e-6, 0], [100, 1]]\n"));
  EXPECT_EQ(p.d, (std::vector<double>{1e-6, 100.0}));
}

}  // namespace
}  // namespace berm_sim
