#include "berm_sim/render/camera.h"

#include <cmath>

namespace berm_sim {

Mat4 Camera::view() const {
  const Vec3 f = (target - eye).normalized();
  const Vec3 s = f.cross(up).normalized();
  const Vec3 u = s.cross(f);
  Mat4 m = Mat4::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = f.dot(eye);
  return m;
}

Mat4 Camera::projection() const {
  const double t = 1.0 / std::tan(0.5 * fov_y_deg * M_PI / 180.0);
  const double a = static_cast<double>(width) / height;
  Mat4 p = Mat4::Zero();
  p(0, 0) = t / a;
  p(1, 1) = t;
  p(2, 2) = (far_m + near_m) / (near_m - far_m);
  p(2, 3) = 2.0 * far_m * near_m / (near_m - far_m);
  p(3, 2) = -1.0;
  return p;
}

bool Camera::project(const Vec3& p, double& x_px, double& y_px) const {
  const Eigen::Vector4d c = projection() * view() * Eigen::Vector4d(p.x(), p.y(), p.z(), 1.0);
  if (c.w() <= 0.0) return false;
  x_px = (c.x() / c.w() + 1.0) * 0.5 * width;
  y_px = (1.0 - c.y() / c.w()) * 0.5 * height;
  return true;
}

double Camera::focalPx() const { return height / (2.0 * std::tan(0.5 * fov_y_deg * M_PI / 180.0)); }

}  // namespace berm_sim
