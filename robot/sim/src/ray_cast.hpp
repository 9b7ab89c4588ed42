#pragma once
// Ray-primitive tests shared by World::intersect (the BVH, the reference) and
// the Kinect's tiled renderer, so that both do the very same arithmetic and
// find the same t, normal and colour for a primitive. Internal to robot/sim.

#include <cmath>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/robot/sim/world.hpp"

namespace wpca::robot::sim::detail {

inline bool inside_2d(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& q) {
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[j];
    if ((a.y() > q.y()) != (b.y() > q.y()) && q.x() < (b.x() - a.x()) * (q.y() - a.y()) / (b.y() - a.y()) + a.x()) inside = !inside;
  }
  return inside;
}

// static_cast<long>(std::floor(x)) without the libm call, for |x| < 2^62
// (texture cells of in-world coordinates, within 10 km).
inline long floor_long(double x) {
  const auto k = static_cast<long>(x);  // towards zero
  return static_cast<double>(k) > x ? k - 1 : k;
}

// Texture value in [0.55, 1] from in-plane coordinates (metres).
inline float texture_factor(Texture t, double u, double v) {
  switch (t) {
    case Texture::Plain: return 1.0f;
    case Texture::Checker: return ((floor_long(u / 0.2) + floor_long(v / 0.2)) & 1) ? 1.0f : 0.55f;
    case Texture::Stripes: return (floor_long(u / 0.15) & 1) ? 1.0f : 0.7f;
    case Texture::Bricks: {
      const long row = floor_long(v / 0.1);
      const double shifted = u + (row & 1 ? 0.125 : 0.0);
      const bool mortar = std::fmod(v, 0.1) < 0.012 || std::fmod(shifted + 100.0, 0.25) < 0.012;
      return mortar ? 0.6f : 1.0f;
    }
  }
  return 1.0f;
}

// The ray o + t d meets polygon p at t in (1e-6, limit): t and the in-plane
// coordinates q. `normal_dot_o` is p.normal.dot(o) (constant per origin).
// The ray meets p's plane at t in (1e-6, limit).
inline bool plane_hit(const Polygon& p, double normal_dot_o, const Eigen::Vector3d& d, double limit, double& t) {
  const double denom = p.normal.dot(d);
  if (std::abs(denom) < 1e-12) return false;
  t = (p.offset_m - normal_dot_o) / denom;
  return !(t <= 1e-6 || t >= limit);
}

// In-plane coordinates of o + t d on p.
inline Eigen::Vector2d plane_coordinates(const Polygon& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t) {
  const Eigen::Vector3d x = o + t * d;
  return Eigen::Vector2d((x - p.vertices[0]).dot(p.u_axis), (x - p.vertices[0]).dot(p.v_axis));
}

inline bool polygon_hit(const Polygon& p, double normal_dot_o, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double limit, double& t,
                        Eigen::Vector2d& q) {
  if (!plane_hit(p, normal_dot_o, d, limit, t)) return false;
  q = plane_coordinates(p, o, d, t);
  return inside_2d(p.local, q);
}

inline Hit polygon_shade(const Polygon& p, const Eigen::Vector3d& d, double t, const Eigen::Vector2d& q, int id) {
  const double denom = p.normal.dot(d);
  const Eigen::Vector3d facing = denom < 0 ? p.normal : Eigen::Vector3d(-p.normal);
  return Hit{t, facing, p.material.colour * texture_factor(p.material.texture, q.x(), q.y()), id};
}

// The ray meets the side of vertical cylinder c at t in (1e-6, limit).
inline bool cylinder_hit(const Cylinder& c, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double limit, double& t) {
  const Eigen::Vector2d oc(o.x() - c.center.x(), o.y() - c.center.y());
  const Eigen::Vector2d dd(d.x(), d.y());
  const double a = dd.squaredNorm(), b = 2 * oc.dot(dd), cc = oc.squaredNorm() - c.radius_m * c.radius_m;
  const double disc = b * b - 4 * a * cc;
  if (a < 1e-15 || disc < 0) return false;
  t = (-b - std::sqrt(disc)) / (2 * a);
  if (t <= 1e-6 || t >= limit) return false;
  const Eigen::Vector3d x = o + t * d;
  return !(x.z() < 0 || x.z() > c.height_m);
}

inline Hit cylinder_shade(const Cylinder& c, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t, int id) {
  const Eigen::Vector3d x = o + t * d;
  const Eigen::Vector3d normal = Eigen::Vector3d(x.x() - c.center.x(), x.y() - c.center.y(), 0).normalized();
  const double angle = std::atan2(normal.y(), normal.x());
  return Hit{t, normal, c.material.colour * texture_factor(c.material.texture, angle * c.radius_m, x.z()), id};
}

}  // namespace wpca::robot::sim::detail
