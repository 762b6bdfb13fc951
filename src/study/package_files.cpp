#include "berm_sim/study/package_files.h"

#include "berm_sim/assets/package_path.h"

#ifndef BERM_SIM_SOURCE_DIR
#define BERM_SIM_SOURCE_DIR ""
#endif

namespace berm_sim {

std::string packageFile(const std::string& relative, const std::string& what) {
  if (packageFallbackRoot("berm_sim").empty() && std::string(BERM_SIM_SOURCE_DIR).size() > 0) {
    setPackageFallbackRoot("berm_sim", BERM_SIM_SOURCE_DIR);
  }
  return resolveUri("package://berm_sim/" + relative, "", what);
}

}  // namespace berm_sim
