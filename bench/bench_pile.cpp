// Benchmark scene: a pile of spheres settling in an open box (bench/README.md).
// Prints one line of JSON; see scripts/bench for the standard scenes.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "berm_sim/core/pile_scene.h"
#include "berm_sim/core/spook.h"
#include "omp_wait_policy.h"

using namespace berm_sim;

namespace {

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "bench_pile: %s\n"
               "usage: bench_pile [--input FILE | --count N --seed S] [--box-side L] [--sim-time T]\n"
               "                  [--measure-from T0] [--threads K] [--h H] [--iterations I]\n"
               "                  [--tolerance TOL] [--d-min D] [--d-max D] [--exponent K] [--scene NAME]\n"
               "                  [--h-settled H]  (time step from --measure-from on)\n"
               "                  [--pair-skin S]  (Verlet skin of the broad phase [m]; 0: rebuild every step)\n",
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
  PileSpec spec;
  spec.count = 20000;
  spec.d_min = 0.06;
  spec.d_max = 0.14;
  spec.exponent = 0.0;  // uniform by count, as the LIGGGHTS comparison
  spec.box_side = 0.0;
  std::string input, scene = "pile";
  double sim_time = 1.5, measure_from = 1.0;
  double h_settled = 0.0;  // time step from measure_from on; 0 = keep h
  World::Settings ws;
  ws.h = 1e-3;
  ws.iterations = 50;
  ws.tolerance = 1e-4;
  ws.threads = 2;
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
    else if (a == "--count") spec.count = static_cast<std::size_t>(num());
    else if (a == "--seed") spec.seed = static_cast<std::uint64_t>(num());
    else if (a == "--box-side") spec.box_side = num();
    else if (a == "--sim-time") sim_time = num();
    else if (a == "--measure-from") measure_from = num();
    else if (a == "--threads") ws.threads = static_cast<int>(num());
    else if (a == "--h") ws.h = num();
    else if (a == "--h-settled") h_settled = num();
    else if (a == "--iterations") ws.iterations = static_cast<int>(num());
    else if (a == "--tolerance") ws.tolerance = num();
    else if (a == "--d-min") spec.d_min = num();
    else if (a == "--d-max") spec.d_max = num();
    else if (a == "--exponent") spec.exponent = num();
    else if (a == "--scene") scene = next();
    else if (a == "--pair-skin") ws.pair_skin = num();
    else if (a == "--help" || a == "-h") usage("help");
    else usage(("unknown option " + a).c_str());
  }
  if (!(ws.h > 0) || ws.threads < 1 || ws.iterations < 1 || !(sim_time > 0)) usage("h, threads, iterations and sim-time must be positive");
  if (measure_from >= sim_time) measure_from = 0.5 * sim_time;

  World w(ws);
  std::vector<Vec3> centres;
  std::vector<double> diameters;
  if (!input.empty()) {
    try {
      readParticleFile(input, centres, diameters);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_pile: %s\n", e.what());
      return 1;
    }
    spec.count = diameters.size();
    if (spec.box_side <= 0.0) {
      double hi = 0.0;
      for (std::size_t i = 0; i < centres.size(); ++i) hi = std::max({hi, centres[i].x() + diameters[i], centres[i].y() + diameters[i]});
      spec.box_side = std::max(3.0 * std::sqrt(spec.count / 20000.0), hi);
    }
  }
  if (spec.box_side <= 0.0) spec.box_side = 3.0 * std::sqrt(spec.count / 20000.0);
  buildPile(w, spec, diameters, centres);

  const int measure_step = static_cast<int>(std::lround(measure_from / ws.h));
  const double h_measure = h_settled > 0.0 ? h_settled : ws.h;
  const int steps = measure_step + static_cast<int>(std::lround((sim_time - measure_from) / h_measure));
  double vmax = 0.0;  // largest particle speed in the measured phase [m/s]
  double collide_measured = 0.0, rebuilds = 0.0;
  double wall_measured = 0.0, solve_measured = 0.0, contact_iterations = 0.0, iterations_sum = 0.0, contacts_sum = 0.0, residual = 0.0;
  int measured = 0;
  double sim_measured = 0.0;
  const auto t_start = std::chrono::steady_clock::now();
  try {
    for (int s = 0; s < steps; ++s) {
      // The settled phase may run at its own (NDEM-limited) step; SPOOK
      // coefficients are rebuilt from h every step.
      if (s == measure_step) w.settings().h = h_measure;
      const auto t0 = std::chrono::steady_clock::now();
      w.step();
      const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (s >= measure_step) {
        const auto& st = w.stats();
        wall_measured += dt;
        solve_measured += st.wall_iterate_s;
        collide_measured += st.wall_collide_s;
        rebuilds += st.pairs_rebuilt ? 1.0 : 0.0;
        sim_measured += w.settings().h;
        contact_iterations += double(st.solve.iterations) * (st.solve.sphere_contacts + st.solve.body_contacts);
        iterations_sum += st.solve.iterations;
        contacts_sum += st.solve.sphere_contacts + st.solve.body_contacts;
        residual = std::max(residual, st.solve.residual);
        for (const Vec3& v : w.particles().v) vmax = std::max(vmax, v.norm());
        ++measured;
      }
      if (s % 50 == 0 && std::getenv("BENCH_TRACE")) {
        std::fprintf(stderr, "\n collide %.3g s solve %.3g s (iterations %.3g s) total %.3g s impacts %u substages %d impact_it %d\n", w.stats().wall_collide_s, w.stats().wall_solve_s, w.stats().wall_iterate_s, w.stats().wall_total_s, w.stats().impacts, w.stats().impact_substages, w.stats().impact.iterations);
      }
      if (s % 100 == 0) {
        std::fprintf(stderr, "\rbench_pile %s: t = %.2f / %.2f s, contacts %u, iterations %d, KE %.3g J   ", scene.c_str(),
                     w.time(), sim_time, w.stats().solve.sphere_contacts, w.stats().solve.iterations, w.stats().kinetic_energy);
      }
    }
  } catch (const NumericalBlowUp& e) {
    std::fprintf(stderr, "\nbench_pile: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "\n");
  const double wall_total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  std::printf(
      "{\"scene\": \"%s\", \"particles\": %zu, \"contacts\": %.0f, \"pgs_iterations\": %.1f, \"threads\": %d, "
      "\"h_s\": %g, \"h_settled_s\": %g, \"wall_s_per_step\": %.6g, \"solve_wall_s_per_step\": %.6g, \"collide_wall_s_per_step\": %.6g, \"pair_rebuild_fraction\": %.4g, \"contact_iterations_per_s\": %.4g, \"wall_s_per_sim_s\": %.4g, "
      "\"peak_rss_mb\": %.1f, \"final_kinetic_energy_j\": %.6g, \"pile_height_m\": %.4f, \"residual\": %.3g, "
      "\"tolerance\": %g, \"max_overlap_m\": %.3g, \"max_speed_m_s\": %.3g, \"h_limit_s\": %.3g, \"wall_total_s\": %.2f, \"sim_time_s\": %g, \"measure_from_s\": %g, \"state_hash\": \"%016llx\"}\n",
      scene.c_str(), w.particles().size(), measured ? contacts_sum / measured : 0.0,
      measured ? iterations_sum / measured : 0.0, ws.threads, ws.h, h_measure, measured ? wall_measured / measured : 0.0,
      measured ? solve_measured / measured : 0.0, measured ? collide_measured / measured : 0.0,
      measured ? rebuilds / measured : 0.0, solve_measured > 0 ? contact_iterations / solve_measured : 0.0, sim_measured > 0 ? wall_measured / sim_measured : 0.0,
      peakRssMb(), w.kineticEnergy(), pileHeight(w), residual, ws.tolerance, maxOverlap(w), vmax,
      ndemMaxTimeStep(*std::min_element(w.particles().radius.begin(), w.particles().radius.end()) * 2.0, vmax), wall_total, sim_time,
      measure_from, static_cast<unsigned long long>(w.stateHash()));
  return 0;
}
