// A pinhole camera: eye, target, up, vertical field of view, image size.
//
// Pixel coordinates: x to the right, y down from the top-left corner of the
// image, pixel centres at half-integers. A point p projects to
//   ndc = P V p (perspective divide), x_px = (ndc.x + 1) W / 2,
//   y_px = (1 - ndc.y) H / 2,
// with V the look-at view matrix and P the OpenGL perspective matrix of
// fov_y, W / H, near and far.
#pragma once

#include <Eigen/Core>

#include "berm_sim/core/math.h"

namespace berm_sim {

using Mat4 = Eigen::Matrix4d;

struct Camera {
  Vec3 eye = Vec3(-20, -20, 10);
  Vec3 target = Vec3::Zero();
  Vec3 up = Vec3::UnitZ();
  double fov_y_deg = 40.0;
  int width = 1280, height = 720;
  double near_m = 0.1, far_m = 500.0;

  Mat4 view() const;
  Mat4 projection() const;
  /// Pixel coordinates of `p`; false when it is behind the camera.
  bool project(const Vec3& p, double& x_px, double& y_px) const;
  /// Focal length in pixels: H / (2 tan(fov_y / 2)).
  double focalPx() const;
};

}  // namespace berm_sim
