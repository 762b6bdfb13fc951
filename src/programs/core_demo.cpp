// berm_sim core demo: a polydisperse rock pile settles in a box, then a 20 t
// steel block (a mass ratio above 1000:1 to the rocks) is dropped onto it.
// Prints progress and a JSON summary. The default scenario of the study
// replaces this demo once the truck and berm layers exist.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "berm_sim/core/pile_scene.h"
#include "omp_wait_policy.h"

using namespace berm_sim;

int main(int argc, char** argv) {
  berm_sim::passiveOmpWait(argv);  // may re-exec: first
  int threads = 2;
  std::size_t count = 3000;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--count" && i + 1 < argc) count = std::strtoul(argv[++i], nullptr, 10);
    else {
      std::fprintf(stderr, "usage: berm_sim_core_demo [--threads K] [--count N]\n");
      return 2;
    }
  }
  World::Settings ws;
  ws.h = 1e-3;
  ws.iterations = 60;
  ws.tolerance = 1e-4;
  ws.threads = threads;
  World w(ws);
  PileSpec spec;
  spec.count = count;
  spec.d_min = 0.06;
  spec.d_max = 0.3;
  spec.exponent = 3.0;
  spec.box_side = 3.0;
  buildPile(w, spec);
  std::printf("berm_sim core demo: %zu rocks (60-300 mm), h = %g s, %d threads\n", w.particles().size(), ws.h, threads);

  const auto t0 = std::chrono::steady_clock::now();
  auto report = [&](const char* phase) {
    const auto& st = w.stats();
    std::printf("  %-8s t = %5.2f s  contacts %6u  PGS iterations %3d  residual %.1e m/s  KE %.3e J\n", phase,
                w.time(), st.solve.sphere_contacts + st.solve.body_contacts, st.solve.iterations, st.solve.residual,
                st.kinetic_energy);
    std::fflush(stdout);
  };
  try {
    while (w.time() < 1.5) {
      w.step();
      if (w.stepCount() % 250 == 0) report("settle");
    }
    const double top = pileHeight(w);
    // Steel block, 2 m x 2 m x 0.625 m, 20 t, released 0.3 m above the pile.
    const auto steel = w.materials().addMaterial("steel");
    ContactMaterial rock_steel;
    rock_steel.elasticity = 1e8;
    rock_steel.restitution = 0.3;
    rock_steel.friction = 0.5;
    w.materials().setPair(w.materials().id("rock"), steel, rock_steel);
    Body block;
    block.name = "block";
    block.mass = 20000.0;
    const Vec3 half(1.0, 1.0, 0.3125);
    block.inertia = boxInertia(block.mass, half);
    block.pose.pos = Vec3(1.5, 1.5, top + half.z() + 0.3);
    const auto id = w.addBody(block);
    Shape box;
    box.type = ShapeType::Box;
    box.half_extents = half;
    box.material = steel;
    w.addShape(id, box);
    const double z_release = block.pose.pos.z();
    while (w.time() < 3.0) {
      w.step();
      if (w.stepCount() % 250 == 0) report("block");
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const Body& b = w.body(id);
    std::printf(
        "{\"particles\": %zu, \"sim_time_s\": %.3f, \"wall_s\": %.2f, \"pile_height_m\": %.3f, "
        "\"block_drop_m\": %.3f, \"block_speed_m_s\": %.2e, \"block_tilt_deg\": %.2f, \"max_overlap_m\": %.2e, "
        "\"kinetic_energy_j\": %.3e}\n",
        w.particles().size(), w.time(), wall, top, z_release - b.pose.pos.z(), b.v.norm(),
        std::acos(std::min(1.0, (b.pose.rot * Vec3::UnitZ()).z())) * 180.0 / M_PI, maxOverlap(w), w.kineticEnergy());
  } catch (const NumericalBlowUp& e) {
    std::fprintf(stderr, "berm_sim core demo: %s\n", e.what());
    return 1;
  }
  return 0;
}
