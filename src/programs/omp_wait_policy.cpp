// OpenMP threads that wait sleep instead of spin (omp_wait_policy.h).
#include "omp_wait_policy.h"

#include <unistd.h>

#include <cstdlib>
#include <cstring>

namespace berm_sim {

void passiveOmpWait(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr || std::getenv("GOMP_SPINCOUNT") != nullptr) return;
  // Under valgrind (its preload library) the new image would run outside
  // the tool: keep libgomp's default there.
  const char* preload = std::getenv("LD_PRELOAD");
  if (preload != nullptr && std::strstr(preload, "vgpreload") != nullptr) return;
  if (setenv("OMP_WAIT_POLICY", "passive", 0) != 0) return;
  execv("/proc/self/exe", argv);
  // exec failed (no /proc): go on with libgomp's default; the environment
  // now says passive, which this process's libgomp has not read.
  unsetenv("OMP_WAIT_POLICY");
}

}  // namespace berm_sim
