// Default data files of the package (config/...), found through
// ROS_PACKAGE_PATH or else, for an installed copy (catkin's install space:
// the library in <prefix>/lib), <prefix>/share/berm_sim, and for programs and
// tests run from the build tree (or catkin's devel space), the source folder
// the package was built from.
#pragma once

#include <string>

namespace berm_sim {

/// Absolute path of `relative` (e.g. "config/materials.yaml") inside the
/// berm_sim package; `what` names it in the error when it cannot be found
/// (AssetError).
std::string packageFile(const std::string& relative, const std::string& what);

}  // namespace berm_sim
