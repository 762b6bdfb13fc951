// Core demo (replaced by the default scenario once the study layer exists).
#include <cstdio>
int main() {
  std::printf("berm_sim core demo: not yet assembled\n");
  return 1;
}
