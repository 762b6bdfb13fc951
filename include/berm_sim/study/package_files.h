// Default data files of the package (config/...), found through
// ROS_PACKAGE_PATH or, for programs and tests run from the build tree, the
// source folder the package was built from.
#pragma once

#include <string>

namespace berm_sim {

/// Absolute path of `relative` (e.g. "config/materials.yaml") inside the
/// berm_sim package; `what` names it in the error when it cannot be found
/// (AssetError).
std::string packageFile(const std::string& relative, const std::string& what);

}  // namespace berm_sim
