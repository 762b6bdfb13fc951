#include "berm_sim/core/body.h"

#include "berm_sim/core/trimesh.h"

#include <Eigen/Eigenvalues>
#include <sstream>

namespace berm_sim {

Mat3 Body::invInertiaWorld() const {
  if (!dynamic()) return Mat3::Zero();
  const Mat3 r = pose.rot.toRotationMatrix();
  if (shaft) {
    const Vec3 a = (r * shaft_axis).normalized();
    const double j = shaft_axis.normalized().dot(inertia * shaft_axis.normalized());
    return a * a.transpose() / j;
  }
  return r * inertia.inverse() * r.transpose();
}

Mat3 sphereInertia(double mass, double radius) {
  return Mat3::Identity() * (0.4 * mass * radius * radius);
}

Mat3 boxInertia(double mass, const Vec3& h) {
  const Vec3 s = 2.0 * h;
  return Vec3(mass / 12.0 * (s.y() * s.y() + s.z() * s.z()),
              mass / 12.0 * (s.x() * s.x() + s.z() * s.z()),
              mass / 12.0 * (s.x() * s.x() + s.y() * s.y()))
      .asDiagonal();
}

Mat3 cylinderInertia(double mass, double radius, double half_height) {
  const double len = 2.0 * half_height;
  const double ixy = mass / 12.0 * (3.0 * radius * radius + len * len);
  return Vec3(ixy, ixy, 0.5 * mass * radius * radius).asDiagonal();
}

std::string checkInertia(const Mat3& inertia) {
  if (!inertia.allFinite()) return "inertia has non-finite entries";
  if ((inertia - inertia.transpose()).norm() > 1e-9 * inertia.norm()) return "inertia is not symmetric";
  Eigen::SelfAdjointEigenSolver<Mat3> es(inertia);
  const Vec3 p = es.eigenvalues();
  if (p.minCoeff() <= 0.0) {
    std::ostringstream os;
    os << "inertia is not positive definite (principal moments " << p.transpose() << ")";
    return os.str();
  }
  const double tol = 1e-9 * p.maxCoeff();
  if (p[0] + p[1] < p[2] - tol || p[0] + p[2] < p[1] - tol || p[1] + p[2] < p[0] - tol) {
    std::ostringstream os;
    os << "principal moments " << p.transpose() << " violate the triangle inequality";
    return os.str();
  }
  return {};
}

Aabb shapeBounds(const Shape& s, const Pose& pose) {
  Aabb box;
  const Mat3 r = pose.rot.toRotationMatrix();
  switch (s.type) {
    case ShapeType::Sphere:
      box.lo = pose.pos.array() - s.radius;
      box.hi = pose.pos.array() + s.radius;
      break;
    case ShapeType::Box: {
      const Vec3 e = r.cwiseAbs() * s.half_extents;
      box.lo = pose.pos - e;
      box.hi = pose.pos + e;
      break;
    }
    case ShapeType::Cylinder: {
      const Vec3 a = r.col(2);
      Vec3 e;
      for (int k = 0; k < 3; ++k) {
        e[k] = s.radius * std::sqrt(std::max(0.0, 1.0 - a[k] * a[k])) + s.half_height * std::abs(a[k]);
      }
      box.lo = pose.pos - e;
      box.hi = pose.pos + e;
      break;
    }
    case ShapeType::Mesh: {
      const Aabb& lb = s.mesh->localBounds();
      for (int c = 0; c < 8; ++c) {
        const Vec3 corner((c & 1) ? lb.hi.x() : lb.lo.x(), (c & 2) ? lb.hi.y() : lb.lo.y(),
                          (c & 4) ? lb.hi.z() : lb.lo.z());
        box.grow(pose.apply(corner));
      }
      break;
    }
    case ShapeType::Plane:
      box.lo = Vec3::Constant(-1e300);
      box.hi = Vec3::Constant(1e300);
      break;
  }
  return box;
}

}  // namespace berm_sim
