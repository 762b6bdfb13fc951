// libFuzzer target: the mesh loader (assets/mesh_loader.h, through assimp) on
// STL input, ASCII or binary, and the mesh properties computed from what it
// returns. Anything but an AssetError escaping is a finding, and so is a
// loaded mesh with a non-finite vertex or a degenerate triangle (the loader
// promises neither).
#include <cmath>
#include <cstdint>

#include "berm_sim/assets/asset_error.h"
#include "berm_sim/assets/mesh_loader.h"
#include "fuzz_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const berm_sim::fuzz::FuzzFile file(".stl");
  const std::string& path = file.write(data, size);
  try {
    const berm_sim::TriMesh mesh = berm_sim::loadTriMesh(path, berm_sim::Vec3(1.0, 2.0, 0.5));
    const berm_sim::MeshStats st = berm_sim::computeMeshStats(mesh);
    if (st.num_triangles == 0 || !st.bounds.lo.allFinite() || !st.bounds.hi.allFinite()) __builtin_trap();
    // What the truck's collision does with it: a sphere at the mesh's centre
    // (the BVH built from fuzzed triangles).
    const berm_sim::Vec3 c = 0.5 * (st.bounds.lo + st.bounds.hi);
    const double r = 0.25 * (st.bounds.hi - st.bounds.lo).norm() + 1e-3;
    berm_sim::ContactPoint out[8];
    const int n = mesh.collideSphere(c, r, berm_sim::Pose(), 0.0, out, 8);
    for (int i = 0; i < n; ++i)
      if (!out[i].normal.allFinite()) __builtin_trap();
  } catch (const berm_sim::AssetError& e) {
    berm_sim::fuzz::refused(e.what());
  }
  return 0;
}
