// Off-screen OpenGL rendering through OSMesa (llvmpipe, no display server):
// particles as ray-cast spheres, triangle meshes (the truck), the terrain
// with a grid, and lines (C1/C2, the mould outline).
//
// Spheres are instanced camera-facing quads, each wide enough to hold the
// sphere's exact perspective silhouette (radius r d / sqrt(d^2 - r^2) on the
// plane through its centre, d the distance); the fragment shader intersects
// the eye ray with the sphere, discards misses and writes the true depth, so
// spheres intersect each other and the meshes correctly.
//
// Shading (spheres and meshes): colour * (kAmbient + (1 - kAmbient) max(0,
// n . l)), n the unit normal and l the unit light direction, both in view
// space (l = normalize(0.3, 0.5, 1): above, right and behind the eye).
// Output: 8-bit RGBA; multisampled (samples) and resolved before reading.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "berm_sim/core/math.h"
#include "berm_sim/core/trimesh.h"
#include "berm_sim/render/camera.h"
#include "berm_sim/render/image.h"

namespace berm_sim {

/// Raised when OSMesa or OpenGL cannot do what is asked (no context, a
/// shader that does not compile, ...).
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

constexpr double kAmbient = 0.3;
/// The view-space light direction (unit).
Vec3 lightDirection();
/// The shaded colour of a surface of `colour` with view-space normal `n`.
Vec3 shade(const Vec3& colour, const Vec3& n);

struct SphereInstance {
  Vec3 centre;
  double radius = 0.0;
  Vec3 colour = Vec3(0.6, 0.6, 0.6);  // linear RGB in [0, 1]
};

struct MeshInstance {
  std::shared_ptr<const TriMesh> mesh;
  Pose pose;  // mesh frame in the world
  Vec3 colour = Vec3(0.9, 0.75, 0.1);
};

struct LineSegment {
  Vec3 a, b;
  Vec3 colour = Vec3(1, 1, 1);
};

struct RenderScene {
  std::vector<SphereInstance> spheres;
  std::vector<MeshInstance> meshes;
  std::vector<LineSegment> lines;
  Vec3 background = Vec3(0.62, 0.75, 0.88);
  bool terrain = true;              // the plane z = 0 ...
  double terrain_half_size = 80.0;  // ... as a square of this half size around terrain_centre
  Vec3 terrain_centre = Vec3::Zero();
  Vec3 terrain_colour = Vec3(0.55, 0.5, 0.44);
  double grid_step = 1.0;           // grid lines on the terrain [m]; 0: none
};

class Renderer {
 public:
  /// An OSMesa context and multisampled frame buffers of width x height
  /// (samples 1: no anti-aliasing). Throws RenderError.
  Renderer(int width, int height, int samples = 4);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  int width() const;
  int height() const;
  /// Renders `scene` seen by `camera` (its width and height are this
  /// renderer's). Meshes are uploaded once per TriMesh and kept.
  Image render(const RenderScene& scene, const Camera& camera);

 private:
  struct Impl;
  std::unique_ptr<Impl> d_;
};

/// The particle colour ramp at t in [0, 1] (clamped): blue -> teal ->
/// green -> yellow -> red.
Vec3 colourRamp(double t);

}  // namespace berm_sim
