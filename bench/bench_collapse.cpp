// Benchmark scene: a granular column collapse on a rough floor (bench/README.md,
// "Column collapse against LIGGGHTS"). scripts/bench collapse drives it twice:
//
//   1. --wall-radius R0: the particles of --input fall into a vertical prism of
//      --wall-sides (24) planes inscribing the circle of radius R0 about the
//      z axis, on the floor z = 0, until they are at rest; the settled column
//      is written to --output (not timed as a benchmark).
//   2. no --wall-radius: the settled column is released on the floor alone
//      (the prism is gone at t = 0) and runs until it is at rest; the final
//      positions are written to --output, and the JSON line has the wall time.
//
// "At rest": checked every --check-every seconds of simulated time from
// --min-time on, the translational kinetic energy per particle is below
// --ke-per-particle [J]; --sim-time is the cap. Translational only, because
// LIGGGHTS' rolling friction (EPSD2) does not resist spin about the contact
// normal: there particles keep spinning in place (a constant rotational
// energy) after the deposit has stopped. Floor and prism are
// the pile bench's material (model.md Table 6: E 1e10 Pa, e 0.3, mu 0.5,
// rolling resistance 0.2), the floor is as rough as a particle contact.
// Prints one line of JSON on stdout.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "berm_sim/core/pile_scene.h"
#include "berm_sim/core/spook.h"
#include "omp_wait_policy.h"

using namespace berm_sim;

namespace {

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "bench_collapse: %s\n"
               "usage: bench_collapse --input FILE --output FILE [--wall-radius R0 [--wall-sides N]]\n"
               "                      [--sim-time T] [--min-time T] [--check-every DT] [--ke-per-particle E]\n"
               "                      [--threads K] [--h H] [--iterations I] [--tolerance TOL]\n"
               "                      [--density RHO] [--scene NAME]\n"
               "  the contact model, for studies (defaults: World::Settings, model.md Table 6):\n"
               "                      [--impact-velocity V] [--contact-damping-steps N] [--margin-per-radius F]\n"
               "                      [--warm-start 0|1] [--active-set V] [--restitution E] [--friction MU]\n"
               "                      [--rolling MU_R] [--impact-iterations N]\n",
               why);
  std::exit(2);
}

double peakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

}  // namespace

int main(int argc, char** argv) {
  berm_sim::passiveOmpWait(argv);  // may re-exec: first
  std::string input, output, scene = "collapse";
  double wall_radius = 0.0, sim_time = 10.0, min_time = 0.2, check_every = 0.05, ke_tol = 1e-4, density = 2600.0;
  int wall_sides = 24;
  World::Settings ws;
  ws.h = 1e-3;
  ws.iterations = 50;
  ws.tolerance = 1e-4;
  ws.threads = 2;
  ContactMaterial mat = PileSpec::tableSixMaterial();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> const char* {
      if (i + 1 >= argc) usage(("missing value after " + a).c_str());
      return argv[++i];
    };
    auto num = [&]() {
      const char* s = next();
      char* end = nullptr;
      const double v = std::strtod(s, &end);
      if (end == s || *end) usage(("not a number for " + a + ": " + s).c_str());
      return v;
    };
    if (a == "--input") input = next();
    else if (a == "--output") output = next();
    else if (a == "--wall-radius") wall_radius = num();
    else if (a == "--wall-sides") wall_sides = static_cast<int>(num());
    else if (a == "--sim-time") sim_time = num();
    else if (a == "--min-time") min_time = num();
    else if (a == "--check-every") check_every = num();
    else if (a == "--ke-per-particle") ke_tol = num();
    else if (a == "--threads") ws.threads = static_cast<int>(num());
    else if (a == "--h") ws.h = num();
    else if (a == "--iterations") ws.iterations = static_cast<int>(num());
    else if (a == "--tolerance") ws.tolerance = num();
    else if (a == "--density") density = num();
    else if (a == "--scene") scene = next();
    else if (a == "--impact-velocity") ws.impact_velocity = num();
    else if (a == "--impact-iterations") ws.impact_iterations = static_cast<int>(num());
    else if (a == "--contact-damping-steps") ws.contact_damping_steps = static_cast<int>(num());
    else if (a == "--margin-per-radius") ws.margin_per_radius = num();
    else if (a == "--warm-start") ws.warm_start = num() != 0.0;
    else if (a == "--active-set") ws.active_threshold = num();
    else if (a == "--restitution") mat.restitution = num();
    else if (a == "--friction") mat.friction = num();
    else if (a == "--rolling") mat.rolling = num();
    else if (a == "--help" || a == "-h") usage("help");
    else usage(("unknown option " + a).c_str());
  }
  if (input.empty() || output.empty()) usage("--input and --output are required");
  if (!(ws.h > 0) || ws.threads < 1 || ws.iterations < 1 || !(sim_time > 0) || !(check_every > 0) || wall_sides < 3)
    usage("h, threads, iterations, sim-time, check-every must be positive, wall-sides >= 3");

  std::vector<Vec3> centres;
  std::vector<double> diameters;
  try {
    readParticleFile(input, centres, diameters);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_collapse: %s\n", e.what());
    return 1;
  }
  if (centres.empty()) usage("no particles in --input");

  World w(ws);
  auto& mats = w.materials();
  const auto rock = mats.addMaterial("rock");
  const auto floor_mat = mats.addMaterial("collapse_floor");
  mats.setPair(rock, rock, mat);
  mats.setPair(rock, floor_mat, mat);
  {
    Shape s;
    s.type = ShapeType::Plane;
    s.plane.normal = Vec3::UnitZ();
    s.plane.offset = 0.0;
    s.material = floor_mat;
    w.addShape(0, s);
  }
  if (wall_radius > 0.0) {
    // Inward normals n = -(cos t, sin t, 0): the half-space n.x >= -R0 is inside.
    for (int k = 0; k < wall_sides; ++k) {
      const double t = 2.0 * M_PI * (k + 0.5) / wall_sides;
      Shape s;
      s.type = ShapeType::Plane;
      s.plane.normal = Vec3(-std::cos(t), -std::sin(t), 0.0);
      s.plane.offset = -wall_radius;
      s.material = floor_mat;
      w.addShape(0, s);
    }
  }
  auto& p = w.particles();
  p.reserve(centres.size());
  for (std::size_t i = 0; i < centres.size(); ++i) p.add(centres[i], 0.5 * diameters[i], density, rock);
  const double n = static_cast<double>(p.size());

  const int check_steps = std::max(1, static_cast<int>(std::lround(check_every / ws.h)));
  const int max_steps = static_cast<int>(std::lround(sim_time / ws.h));
  double iterations_sum = 0.0, contacts_sum = 0.0, residual = 0.0, vmax = 0.0;
  int steps = 0;
  bool at_rest = false;
  double ke = 0.0;
  auto kineticTrans = [&]() {
    double e = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) e += 0.5 * p.mass(i) * p.v[i].squaredNorm();
    return e;
  };
  const auto t_start = std::chrono::steady_clock::now();
  try {
    while (steps < max_steps) {
      w.step();
      ++steps;
      const auto& st = w.stats();
      iterations_sum += st.solve.iterations;
      contacts_sum += st.solve.sphere_contacts + st.solve.body_contacts;
      residual = std::max(residual, st.solve.residual);
      if (steps % check_steps == 0) {
        ke = kineticTrans();
        for (const Vec3& v : p.v) vmax = std::max(vmax, v.norm());
        std::fprintf(stderr, "\rbench_collapse %s: t = %.2f s, contacts %u, iterations %d, translational KE/particle %.3g J   ",
                     scene.c_str(), w.time(), st.solve.sphere_contacts, st.solve.iterations, ke / n);
        if (w.time() >= min_time - 0.5 * ws.h && ke / n < ke_tol) {
          at_rest = true;
          break;
        }
      }
    }
  } catch (const NumericalBlowUp& e) {
    std::fprintf(stderr, "\nbench_collapse: %s\n", e.what());
    return 1;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  std::fprintf(stderr, "\n");
  ke = w.kineticEnergy();
  const double ke_trans = kineticTrans();

  FILE* f = std::fopen(output.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "bench_collapse: cannot write %s\n", output.c_str());
    return 1;
  }
  for (std::size_t i = 0; i < p.size(); ++i)
    std::fprintf(f, "%.9g %.9g %.9g %.9g\n", p.x[i].x(), p.x[i].y(), p.x[i].z(), 2.0 * p.radius[i]);
  std::fclose(f);

  std::printf(
      "{\"scene\": \"%s\", \"particles\": %zu, \"threads\": %d, \"h_s\": %g, \"wall_radius_m\": %g, "
      "\"sim_time_s\": %.6g, \"steps\": %d, \"at_rest\": %s, \"wall_s\": %.4g, \"wall_s_per_sim_s\": %.4g, "
      "\"pgs_iterations\": %.2f, \"contacts\": %.0f, \"residual\": %.3g, \"final_kinetic_energy_j\": %.6g, \"final_kinetic_energy_trans_j\": %.6g, "
      "\"max_speed_m_s\": %.3g, \"max_overlap_m\": %.3g, \"pile_height_m\": %.4f, \"peak_rss_mb\": %.1f, "
      "\"state_hash\": \"%016llx\"}\n",
      scene.c_str(), p.size(), ws.threads, ws.h, wall_radius, w.time(), steps, at_rest ? "true" : "false", wall,
      w.time() > 0 ? wall / w.time() : 0.0, steps ? iterations_sum / steps : 0.0, steps ? contacts_sum / steps : 0.0,
      residual, ke, ke_trans, vmax, maxOverlap(w), pileHeight(w), peakRssMb(), static_cast<unsigned long long>(w.stateHash()));
  return 0;
}
