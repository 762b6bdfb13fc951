// libFuzzer target: the --file YAML of `berm_sim run` and `berm_sim sweep`
// (programs/cli.h parseOptions, then each command's option setter and
// checks, up to the point where the command would start working). Each input
// is given to both commands. Usage errors (cli::UsageError: built with
// BERM_SIM_USAGE_ERRORS_THROW, they throw instead of exiting) and
// AssetErrors (a YAML file that is not a map, a repeated key, ...) are the
// expected refusals; anything else escaping is a finding.
#include <cstdint>
#include <string>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/package_path.h"
#include "cli.h"
#include "commands.h"
#include "fuzz_file.h"

namespace {

void check(bool (*command)(int, char**), const char* name, const std::string& path) {
  std::string a0 = "berm_sim", a1 = name, a2 = "--file", a3 = path;
  char* argv[] = {a0.data(), a1.data(), a2.data(), a3.data(), nullptr};
  try {
    command(4, argv);
  } catch (const berm_sim::cli::UsageError& e) {
    berm_sim::fuzz::refused(e.message);
  } catch (const berm_sim::AssetError& e) {
    berm_sim::fuzz::refused(e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  berm_sim::setPackageFallbackRoot("berm_sim", BERM_SIM_SOURCE_DIR);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const berm_sim::fuzz::FuzzFile file(".yaml");
  const std::string& path = file.write(data, size);
  check(berm_sim::checkRunOptions, "run", path);
  check(berm_sim::checkSweepOptions, "sweep", path);
  return 0;
}
