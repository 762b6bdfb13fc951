#include "berm_sim/study/package_files.h"

#include <dlfcn.h>

#include <filesystem>
#include <system_error>

#include "berm_sim/assets/package_path.h"

#ifndef BERM_SIM_SOURCE_DIR
#define BERM_SIM_SOURCE_DIR ""
#endif

namespace fs = std::filesystem;

namespace berm_sim {

namespace {

// <prefix>/share/berm_sim when the code running is an installed copy: this
// library in <prefix>/lib (a shared library), or the program it is linked
// into in <prefix>/lib/berm_sim or <prefix>/bin; "" otherwise (the build
// tree, catkin's devel space: no package.xml there).
std::string installedPackageDir() {
  std::error_code ec;
  fs::path file;
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&packageFile), &info) != 0 && info.dli_fname != nullptr &&
      fs::path(info.dli_fname).is_absolute()) {
    file = info.dli_fname;
  } else {
    file = fs::read_symlink("/proc/self/exe", ec);
    if (ec) return {};
  }
  file = fs::weakly_canonical(file, ec);
  if (ec) return {};
  for (fs::path dir = file.parent_path(); !dir.empty(); dir = dir.parent_path()) {
    const fs::path share = dir.parent_path() / "share" / "berm_sim";
    if (packageNameOf(share.string()) == "berm_sim") return share.string();
    if (dir.filename() != "berm_sim" || dir == dir.parent_path()) break;  // lib/berm_sim/: one level up
  }
  return {};
}

}  // namespace

std::string packageFile(const std::string& relative, const std::string& what) {
  if (packageFallbackRoot("berm_sim").empty()) {
    const std::string installed = installedPackageDir();
    if (!installed.empty()) {
      setPackageFallbackRoot("berm_sim", installed);
    } else if (std::string(BERM_SIM_SOURCE_DIR).size() > 0) {
      setPackageFallbackRoot("berm_sim", BERM_SIM_SOURCE_DIR);
    }
  }
  return resolveUri("package://berm_sim/" + relative, "", what);
}

}  // namespace berm_sim
