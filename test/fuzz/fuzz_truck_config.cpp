// libFuzzer target: the truck's two files, the URDF (assets/robot_model.h,
// urdfdom underneath) and the truck extension file truck.yaml
// (assets/truck_config.h), and their cross-check (checkTruckConfig).
//
// Input: the truck.yaml text, optionally followed by a line "%%URDF%%" and
// the URDF text. Without that line the URDF is the file truck.yaml names
// (package://berm_sim/... resolves to the source folder), so mutations of the
// yaml alone are checked against the real truck. Anything but an AssetError
// escaping is a finding.
#include <cstdint>
#include <cstring>
#include <string>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/package_path.h"
#include "berm_sim/assets/robot_model.h"
#include "berm_sim/assets/truck_config.h"
#include "fuzz_file.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  berm_sim::setPackageFallbackRoot("berm_sim", BERM_SIM_SOURCE_DIR);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const berm_sim::fuzz::FuzzFile file(".yaml");
  static const std::string kSplit = "\n%%URDF%%\n";
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::size_t split = text.find(kSplit);
  const std::string yaml = text.substr(0, split);
  const std::string& path = file.write(reinterpret_cast<const std::uint8_t*>(yaml.data()), yaml.size());
  try {
    berm_sim::RobotModel model;
    if (split != std::string::npos) {
      // Relative mesh paths: from the urdf/ folder, as the shipped URDF's.
      model = berm_sim::loadUrdfString(text.substr(split + kSplit.size()), BERM_SIM_SOURCE_DIR "/urdf/fuzz.urdf");
    }
    const berm_sim::TruckConfig config = berm_sim::loadTruckConfig(path);
    if (split == std::string::npos) model = berm_sim::loadUrdf(config.urdf_file);
    berm_sim::checkTruckConfig(config, model);
    model.totalMass();
  } catch (const berm_sim::AssetError& e) {
    berm_sim::fuzz::refused(e.what());
  }
  return 0;
}
