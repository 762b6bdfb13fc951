// Render benchmark (issue #7, test 5): frames per second of the OSMesa
// renderer at 1280 x 720 (4x MSAA) with N particles (default 100,000) on a
// berm-like heap, terrain and grid. Prints one JSON object on stdout.
//
//   bench_render [--count N] [--frames F] [--size WxH] [--samples S]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>

#include "berm_sim/assets/json_line.h"
#include "berm_sim/render/renderer.h"
#include "omp_wait_policy.h"

int main(int argc, char** argv) {
  berm_sim::passiveOmpWait(argv);  // may re-exec: first
  using namespace berm_sim;
  int count = 100000, frames = 10, w = 1280, h = 720, samples = 4;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "bench_render: %s needs a value\n", a.c_str());
      return 2;
    }
    if (a == "--count") count = std::atoi(argv[++i]);
    else if (a == "--frames") frames = std::atoi(argv[++i]);
    else if (a == "--samples") samples = std::atoi(argv[++i]);
    else if (a == "--size") {
      if (std::sscanf(argv[++i], "%dx%d", &w, &h) != 2) {
        std::fprintf(stderr, "bench_render: --size WxH\n");
        return 2;
      }
    } else {
      std::fprintf(stderr, "usage: bench_render [--count N] [--frames F] [--size WxH] [--samples S]\n");
      return 2;
    }
  }
  if (count < 1 || frames < 1) {
    std::fprintf(stderr, "bench_render: --count and --frames must be positive\n");
    return 2;
  }
  // A triangular heap 4 m high, 10 m wide at the base, as long as needed.
  RenderScene scene;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double length = std::max(5.0, count / 4000.0);
  for (int i = 0; i < count; ++i) {
    const double x = (u(rng) - 0.5) * 10.0, y = u(rng) * length;
    const double top = 4.0 * (1.0 - std::abs(x) / 5.0);
    scene.spheres.push_back({Vec3(x, y, u(rng) * top), 0.03 + 0.1 * u(rng), colourRamp(u(rng))});
  }
  Camera cam;
  cam.eye = Vec3(-25, -10, 12);
  cam.target = Vec3(0, 0.5 * length, 1.5);
  Renderer r(w, h, samples);
  r.render(scene, cam);  // warm-up: shader compilation, uploads
  const auto t0 = std::chrono::steady_clock::now();
  for (int f = 0; f < frames; ++f) r.render(scene, cam);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const berm_sim::Json j{{"bench", "render"}, {"particles", count},
                         {"width", w},         {"height", h},
                         {"samples", samples}, {"frames", frames},
                         {"seconds", berm_sim::jsonFixed(s, 3)}, {"fps", berm_sim::jsonFixed(frames / s, 2)},
                         {"target_fps", 5}};
  std::printf("%s\n", berm_sim::jsonLine(j).c_str());
  return 0;
}
