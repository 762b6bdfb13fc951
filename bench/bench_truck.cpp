// Benchmark scene: the loaded CAT 797F alone on flat terrain, rolling in
// neutral (model.md section 4). Prints one line of JSON: step rate and where
// the step time goes (the hybrid solver's direct factorisation and sweeps of
// the joint rows dominate a multibody scene with a handful of contacts).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "berm_sim/assets/json_line.h"
#include "berm_sim/study/truck_scene.h"
#include "omp_wait_policy.h"

using namespace berm_sim;

namespace {

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "bench_truck: %s\n"
               "usage: bench_truck [--sim-time T] [--speed-kmh V] [--h H] [--threads K] [--settle T0]\n"
               "                   [--state loaded|empty] [--config FILE]\n"
               "  the truck settles at rest for T0 s (not timed, default 0.5), is set rolling at V km/h\n"
               "  (default 30) and runs T s (default 5) with step H (default 1e-3 s)\n",
               why);
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  berm_sim::passiveOmpWait(argv);  // may re-exec: first
  double sim_time = 5.0, speed_kmh = 30.0, settle = 0.5;
  TruckSceneOptions so;
  so.world = truckWorldSettings();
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
    if (a == "--sim-time") sim_time = num();
    else if (a == "--speed-kmh") speed_kmh = num();
    else if (a == "--h") so.world.h = num();
    else if (a == "--threads") so.world.threads = static_cast<int>(num());
    else if (a == "--settle") settle = num();
    else if (a == "--state") so.truck.load_state = next();
    else if (a == "--config") so.config_file = next();
    else if (a == "--help" || a == "-h") usage("help");
    else usage(("unknown option " + a).c_str());
  }
  if (!(so.world.h > 0) || so.world.threads < 1 || !(sim_time > 0) || !(settle >= 0)) {
    usage("h, threads and sim-time must be positive, settle not negative");
  }

  TruckScene sc;
  try {
    sc = makeTruckScene(so);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_truck: %s\n", e.what());
    return 1;
  }
  World& w = *sc.world;
  const Truck& truck = sc.truck;
  const double h = so.world.h;
  const long settle_steps = std::lround(settle / h);
  const long steps = std::lround(sim_time / h);
  double wall = 0.0, total = 0.0, collide = 0.0, solve = 0.0, iterate = 0.0;
  double iterations = 0.0, contacts = 0.0;
  std::uint32_t joint_rows = 0;
  try {
    for (long s = 0; s < settle_steps; ++s) w.step();
    truck.setSpeed(w, speed_kmh / 3.6);
    for (long s = 0; s < steps; ++s) {
      const auto t0 = std::chrono::steady_clock::now();
      w.step();
      wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const StepStats& st = w.stats();
      total += st.wall_total_s;
      collide += st.wall_collide_s;
      solve += st.wall_solve_s;
      iterate += st.wall_iterate_s;
      iterations += st.solve.iterations;
      contacts += st.solve.body_contacts + st.solve.sphere_contacts;
      joint_rows = st.solve.joint_rows;
    }
  } catch (const NumericalBlowUp& e) {
    std::fprintf(stderr, "bench_truck: %s\n", e.what());
    return 1;
  }
  const berm_sim::Json j{{"scene", "truck"},
                         {"state", so.truck.load_state},
                         {"bodies", truck.bodies().size()},
                         {"joints", w.joints().size()},
                         {"joint_rows", joint_rows},
                         {"contacts", berm_sim::jsonFixed(contacts / steps, 1)},
                         {"iterations", berm_sim::jsonFixed(iterations / steps, 2)},
                         {"threads", so.world.threads},
                         {"h_s", berm_sim::jsonSig(h)},
                         {"speed_kmh", berm_sim::jsonSig(speed_kmh)},
                         {"sim_time_s", berm_sim::jsonSig(sim_time)},
                         {"steps", steps},
                         {"steps_per_s", berm_sim::jsonFixed(steps / wall, 1)},
                         {"wall_s_per_step", berm_sim::jsonSig(wall / steps, 4)},
                         {"wall_s_per_sim_s", berm_sim::jsonSig(wall / sim_time, 4)},
                         {"direct_solver_share", berm_sim::jsonFixed(total > 0 ? iterate / total : 0.0, 3)},
                         {"solve_share", berm_sim::jsonFixed(total > 0 ? solve / total : 0.0, 3)},
                         {"collide_share", berm_sim::jsonFixed(total > 0 ? collide / total : 0.0, 3)},
                         {"final_speed_kmh", berm_sim::jsonFixed(3.6 * truck.forwardSpeed(w), 2)},
                         {"wall_total_s", berm_sim::jsonFixed(wall, 3)}};
  std::printf("%s\n", berm_sim::jsonLine(j).c_str());
  return 0;
}
