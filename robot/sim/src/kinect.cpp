#include "wpca/robot/sim/kinect.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <thread>

#include "ray_cast.hpp"
#include "wpca/robot/sim/random.hpp"

namespace wpca::robot::sim {

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// Table-driven transcendental functions for the noise, accurate to about
// 1e-16 absolute (a few ulp): a table entry and a short Taylor series on the
// remainder. The tables are filled once from libm.
class FastMath {
 public:
  FastMath() {
    for (int k = 0; k < kTrig; ++k) {
      cos_[k] = std::cos(2.0 * M_PI * k / kTrig);
      sin_[k] = std::sin(2.0 * M_PI * k / kTrig);
    }
    for (int k = 0; k < kLog; ++k) {
      const double c = 1.0 + (k + 0.5) / kLog;
      inv_c_[k] = 1.0 / c;
      log_c_[k] = std::log(c);
    }
    // Taylor coefficients of asin about x0: g = asin' = (1 - x^2)^-1/2 obeys
    // (1 - x^2) g' = x g, so g's coefficients a_n follow
    // a_{n+1} = ((2n + 1) x0 a_n + n a_{n-1}) / ((1 - x0^2)(n + 1)).
    for (int k = 0; k < kAsin; ++k) {
      const double x0 = (k + 0.5) * (kAsinRange / kAsin);
      std::array<double, kAsinDegree> a{};
      a[0] = 1.0 / std::sqrt(1.0 - x0 * x0);
      for (int n = 0; n + 1 < kAsinDegree; ++n)
        a[n + 1] = ((2 * n + 1) * x0 * a[n] + n * (n > 0 ? a[n - 1] : 0.0)) / ((1.0 - x0 * x0) * (n + 1));
      asin_[k][0] = std::asin(x0);
      for (int n = 0; n < kAsinDegree; ++n) asin_[k][n + 1] = a[n] / (n + 1);
    }
  }

  // cos(2 pi u) and sin(2 pi u) for u in [0, 1].
  void cos_sin_2pi(double u, double& c, double& s) const {
    const double scaled = u * kTrig;
    const int k = static_cast<int>(scaled + 0.5);
    const double d = (scaled - k) * (2.0 * M_PI / kTrig);  // |d| <= pi / 256
    const double d2 = d * d;
    const double sd = d * (1.0 - d2 * (1.0 / 6) * (1.0 - d2 * (1.0 / 20) * (1.0 - d2 * (1.0 / 42))));
    const double cd = 1.0 - d2 * 0.5 * (1.0 - d2 * (1.0 / 12) * (1.0 - d2 * (1.0 / 30)));
    const double ca = cos_[k & (kTrig - 1)], sa = sin_[k & (kTrig - 1)];
    c = ca * cd - sa * sd;
    s = sa * cd + ca * sd;
  }
  [[nodiscard]] double cos_2pi(double u) const {
    double c, s;
    cos_sin_2pi(u, c, s);
    return c;
  }

  // Natural log of a positive normal double.
  [[nodiscard]] double log(double x) const {
    const auto bits = std::bit_cast<std::uint64_t>(x);
    const int e = static_cast<int>((bits >> 52) & 0x7ff) - 1023;
    const std::uint64_t mantissa = bits & ((std::uint64_t{1} << 52) - 1);
    const auto k = static_cast<std::size_t>(mantissa >> (52 - kLogBits));
    const double m = std::bit_cast<double>(mantissa | 0x3ff0000000000000ull);  // [1, 2)
    const double r = m * inv_c_[k] - 1.0;                                        // |r| < 1/256
    const double log1p =
        r * (1.0 + r * (-1.0 / 2 + r * (1.0 / 3 + r * (-1.0 / 4 + r * (1.0 / 5 + r * (-1.0 / 6 + r * (1.0 / 7)))))));
    return e * M_LN2 + log_c_[k] + log1p;
  }

  // acos(c) for c in [0, 1], as 2 asin(sqrt((1 - c) / 2)).
  [[nodiscard]] double acos(double c) const {
    const double x = std::sqrt((1.0 - c) * 0.5);  // [0, 0.7072]
    const int k = std::min(static_cast<int>(x * (kAsin / kAsinRange)), kAsin - 1);
    const double h = x - (k + 0.5) * (kAsinRange / kAsin);
    const auto& b = asin_[static_cast<std::size_t>(k)];
    double p = b[kAsinDegree];
    for (int n = kAsinDegree - 1; n >= 0; --n) p = b[static_cast<std::size_t>(n)] + h * p;
    return 2.0 * p;
  }

 private:
  static constexpr int kTrig = 256;
  static constexpr int kLogBits = 7, kLog = 1 << kLogBits;
  static constexpr int kAsin = 128, kAsinDegree = 7;
  static constexpr double kAsinRange = 0.75;
  std::array<double, kTrig> cos_{}, sin_{};
  std::array<double, kLog> inv_c_{}, log_c_{};
  std::array<std::array<double, kAsinDegree + 1>, kAsin> asin_{};
};

const FastMath& fast_math() {
  static const FastMath m;
  return m;
}

// The Kinect v2 reports whole millimetres: round(depth * 1000) / 1000.
float whole_mm(double depth) {
  const double mm = depth * 1000.0;
  // For 1 <= mm < 2^52, mm + 0.5 is exact and truncation is std::round.
  const double rounded = mm >= 1.0 && mm < 0x1.0p52 ? static_cast<double>(static_cast<std::int64_t>(mm + 0.5)) : std::round(mm);
  return static_cast<float>(rounded / 1000.0);
}

constexpr int kTile = 16;
constexpr double kNear = 1e-7;       // hits need t > 1e-6, and t is the camera depth
constexpr double kSlack = 1e-6;      // normalised image coordinates (~4e-4 px): rounding margin
constexpr double kDepthSlack = 1e-9;  // metres, and relative

// A primitive that can be in view this frame.
struct Candidate {
  int id = 0;
  int rank = 0;  // World::ray_rank: the tie rule
  const Polygon* polygon = nullptr;
  const Cylinder* cylinder = nullptr;
  double normal_dot_o = 0;
  bool convex = false;
  std::size_t first = 0, count = 0;  // polygon: its vertices in camera coordinates
  // Its image in normalised coordinates (a bound); cylinder: its box's
  // image and nearest depth, or everywhere when it reaches behind the camera.
  bool everywhere = false;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0, z_min = 0;
};

// A candidate of one tile: where it can be in the tile, and how near.
struct TileCandidate {
  const Candidate* c;
  double near;  // no hit of it has t < near
  double x0, x1, y0, y1;
  bool covers = false;  // a convex polygon around every ray of the tile: no inside test
};

bool convex(const std::vector<Vector2d>& poly) {
  int sign = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vector2d e0 = poly[(i + 1) % poly.size()] - poly[i], e1 = poly[(i + 2) % poly.size()] - poly[(i + 1) % poly.size()];
    const double cross = e0.x() * e1.y() - e0.y() * e1.x();
    const int s = cross > 0 ? 1 : cross < 0 ? -1 : 0;
    if (s != 0 && sign != 0 && s != sign) return false;
    if (s != 0) sign = s;
  }
  return true;
}

// Sutherland-Hodgman against a*x + b*y + c*z + d >= 0.
void clip(const std::vector<Vector3d>& in, std::vector<Vector3d>& out, double a, double b, double c, double d) {
  out.clear();
  if (in.empty()) return;
  const Vector3d* prev = &in.back();
  double dp = a * prev->x() + b * prev->y() + c * prev->z() + d;
  for (const Vector3d& cur : in) {
    const double dc = a * cur.x() + b * cur.y() + c * cur.z() + d;
    if ((dp >= 0) != (dc >= 0)) out.push_back(*prev + (cur - *prev) * (dp / (dp - dc)));
    if (dc >= 0) out.push_back(cur);
    prev = &cur;
    dp = dc;
  }
}

}  // namespace

KinectSimulator::KinectSimulator(const World& world, CameraIntrinsics camera, Eigen::Isometry3d robot_T_camera, KinectNoise noise)
    : world_(world), camera_(camera), robot_T_camera_(robot_T_camera), noise_(noise), rays_(camera.pixel_rays()) {}

DepthFrame KinectSimulator::render(const Eigen::Isometry3d& world_T_robot, std::uint64_t seed, double timestamp_s,
                                   std::vector<int>* labels) const {
  DepthFrame frame;
  frame.camera = camera_;
  frame.timestamp_s = timestamp_s;
  frame.robot_T_camera = robot_T_camera_;
  frame.world_T_robot = world_T_robot;
  frame.has_true_pose = true;
  const std::size_t n = frame.pixels();
  frame.depth_m.assign(n, NAN);
  frame.rgb.assign(3 * n, 0);
  if (labels) labels->assign(n, -1);

  const Eigen::Isometry3d world_T_camera = world_T_robot * robot_T_camera_;
  const Eigen::Matrix3d r = world_T_camera.linear();
  const Vector3d origin = world_T_camera.translation();
  const std::uint64_t frame_key = mix(seed);
  const double lateral_x = noise_.lateral_px / camera_.fx, lateral_y = noise_.lateral_px / camera_.fy;
  const double max_incidence = noise_.max_incidence_deg * M_PI / 180.0;
  const double t_max = camera_.max_range_m * 1.05;
  const std::size_t threads =
      options_.threads > 0 ? options_.threads : std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1, 4);

  // Pixels are independent (counter-based noise), so rows are split across
  // threads and the frame is the same bytes for any thread count.
  auto run = [threads](std::size_t count, const auto& work) {
    const std::size_t used = std::clamp<std::size_t>(threads, 1, std::max<std::size_t>(count, 1));
    std::vector<std::thread> workers;
    for (std::size_t t = 1; t < used; ++t) workers.emplace_back(work, count * t / used, count * (t + 1) / used);
    work(0, count / used);
    for (auto& w : workers) w.join();
  };

  if (options_.renderer == KinectRenderer::PerPixelRay) {
    run(n, [&](std::size_t first, std::size_t last) {
      for (std::size_t i = first; i < last; ++i) {
        const std::uint64_t r1 = mix(frame_key ^ (2 * i)), r2 = mix(frame_key ^ (2 * i + 1));
        // Lateral jitter: Gaussian from Box–Muller on (r1, r2); axial noise and
        // dropout from a third and fourth draw, only when the ray returns.
        const double radius = std::sqrt(-2.0 * std::log(unit(r1))), angle = 2.0 * M_PI * unit(r2);
        const double jx = radius * std::cos(angle), jy = radius * std::sin(angle);
        Vector3d ray_c(rays_[i].x(), rays_[i].y(), 1.0);
        if (noise_.enabled) ray_c += Vector3d(jx * lateral_x, jy * lateral_y, 0.0);
        const Vector3d dir = r * ray_c;  // z component in the camera frame stays 1: t is depth
        const auto hit = world_.intersect(origin, dir, t_max);
        if (!hit) continue;
        const double z = hit->t;
        const double cos_incidence = std::abs(hit->normal.dot(dir.normalized()));
        const double incidence = std::acos(std::clamp(cos_incidence, 0.0, 1.0));
        // Shading: ambient plus a light at the camera, so walls of one colour still differ by angle.
        const float shade = static_cast<float>(0.35 + 0.65 * cos_incidence);
        for (int c = 0; c < 3; ++c)
          frame.rgb[3 * i + static_cast<std::size_t>(c)] =
              static_cast<std::uint8_t>(std::clamp(hit->colour[c] * shade * 255.0f + 0.5f, 0.0f, 255.0f));
        if (z < camera_.min_range_m || z > camera_.max_range_m) continue;  // out of range: no depth
        const std::uint64_t r3 = mix(frame_key ^ (2 * i) ^ 0x5555555555555555ull), r4 = mix(r3);
        if (noise_.enabled && (incidence > max_incidence || unit(r4) < noise_.dropout)) continue;
        const double jz = std::sqrt(-2.0 * std::log(unit(r3))) * std::cos(2.0 * M_PI * unit(mix(r4)));
        double depth = z;
        if (noise_.enabled) {
          const double theta = std::min(incidence, M_PI / 2 - 1e-3);
          const double sigma_mm = 1.5 - 0.5 * z + 0.3 * z * z + 0.1 * std::pow(z, 1.5) * theta * theta / ((M_PI / 2 - theta) * (M_PI / 2 - theta));
          depth += jz * sigma_mm / 1000.0;
        }
        // The Kinect v2 reports whole millimetres.
        frame.depth_m[i] = static_cast<float>(std::round(depth * 1000.0) / 1000.0);
        if (labels) (*labels)[i] = hit->primitive;
      }
    });
    return frame;
  }

  // Tiled: the primitives in front of the camera and within range, in camera coordinates.
  const FastMath& fm = fast_math();
  const Eigen::Matrix3d camera_R_world = r.transpose();
  const std::vector<int>& rank = world_.ray_rank();
  const int polygon_count = static_cast<int>(world_.polygons().size());
  const double z_far = t_max * (1 + kDepthSlack) + kDepthSlack;
  std::vector<Candidate> candidates;
  std::vector<Vector3d> camera_vertices, poly, scratch;
  for (int id = 0; id < polygon_count; ++id) {
    const Polygon& p = world_.polygons()[static_cast<std::size_t>(id)];
    const std::size_t first = camera_vertices.size();
    bool before = false, within = false;
    for (const Vector3d& v : p.vertices) {
      camera_vertices.push_back(camera_R_world * (v - origin));
      before = before || camera_vertices.back().z() >= kNear;
      within = within || camera_vertices.back().z() <= z_far;
    }
    if (!before || !within) {
      camera_vertices.resize(first);
      continue;
    }
    // Its image: the part within [kNear, z_far], projected.
    poly.assign(camera_vertices.begin() + static_cast<std::ptrdiff_t>(first), camera_vertices.end());
    clip(poly, scratch, 0, 0, 1, -kNear);
    clip(scratch, poly, 0, 0, -1, z_far);
    if (poly.empty()) {
      camera_vertices.resize(first);
      continue;
    }
    Candidate c;
    c.id = id;
    c.rank = rank[static_cast<std::size_t>(id)];
    c.polygon = &p;
    c.normal_dot_o = p.normal.dot(origin);
    c.convex = convex(p.local);
    c.first = first;
    c.count = p.vertices.size();
    c.x0 = c.y0 = INFINITY;
    c.x1 = c.y1 = -INFINITY;
    for (const Vector3d& v : poly) {
      c.x0 = std::min(c.x0, v.x() / v.z());
      c.x1 = std::max(c.x1, v.x() / v.z());
      c.y0 = std::min(c.y0, v.y() / v.z());
      c.y1 = std::max(c.y1, v.y() / v.z());
    }
    c.x0 -= kSlack;
    c.x1 += kSlack;
    c.y0 -= kSlack;
    c.y1 += kSlack;
    candidates.push_back(c);
  }
  for (std::size_t k = 0; k < world_.cylinders().size(); ++k) {
    const Cylinder& cy = world_.cylinders()[k];
    Eigen::AlignedBox3d box(Vector3d(cy.center.x() - cy.radius_m, cy.center.y() - cy.radius_m, 0),
                            Vector3d(cy.center.x() + cy.radius_m, cy.center.y() + cy.radius_m, cy.height_m));
    Candidate c;
    c.id = polygon_count + static_cast<int>(k);
    c.rank = rank[static_cast<std::size_t>(c.id)];
    c.cylinder = &cy;
    c.x0 = c.y0 = INFINITY;
    c.x1 = c.y1 = -INFINITY;
    c.z_min = INFINITY;
    double z_top = -INFINITY;
    for (int corner = 0; corner < 8; ++corner) {
      const Vector3d v = camera_R_world * (box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(corner)) - origin);
      c.z_min = std::min(c.z_min, v.z());
      z_top = std::max(z_top, v.z());
      c.x0 = std::min(c.x0, v.x() / v.z());
      c.x1 = std::max(c.x1, v.x() / v.z());
      c.y0 = std::min(c.y0, v.y() / v.z());
      c.y1 = std::max(c.y1, v.y() / v.z());
    }
    if (z_top < kNear || c.z_min > z_far) continue;
    Eigen::AlignedBox3d around = box;
    around.min().array() -= 1e-3;
    around.max().array() += 1e-3;
    if (c.z_min < kNear || around.contains(origin)) {  // it reaches behind the camera: anywhere in the image
      c.everywhere = true;
      c.z_min = 0;
    }
    candidates.push_back(c);
  }

  const std::size_t width = static_cast<std::size_t>(camera_.width), height = static_cast<std::size_t>(camera_.height);
  const std::size_t tiles_x = (width + kTile - 1) / kTile, tile_rows = (height + kTile - 1) / kTile;
  run(tile_rows, [&](std::size_t first_row, std::size_t last_row) {
    std::vector<Vector3d> clipped, spare;
    std::vector<TileCandidate> tile;
    std::array<Vector2d, kTile * kTile> ray_xy;
    struct Found {
      std::size_t j;  // in the tile
      const Candidate* c;
      double t;
      Vector3d dir;
    };
    struct Depth {
      std::size_t i;
      double z, cos_incidence;
      int id;
    };
    std::vector<Found> found(kTile * kTile);
    std::vector<Depth> depth(kTile * kTile);
    for (std::size_t ty = first_row; ty < last_row; ++ty)
      for (std::size_t tx = 0; tx < tiles_x; ++tx) {
        const std::size_t u0 = tx * kTile, v0 = ty * kTile;
        const std::size_t u1 = std::min(u0 + kTile, width), v1 = std::min(v0 + kTile, height);
        // The tile's rays, jittered as PerPixelRay does, and their bounds.
        double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
        for (std::size_t v = v0; v < v1; ++v)
          for (std::size_t u = u0; u < u1; ++u) {
            const std::size_t i = v * width + u;
            Vector2d xy(rays_[i].x(), rays_[i].y());
            if (noise_.enabled) {
              const std::uint64_t r1 = mix(frame_key ^ (2 * i)), r2 = mix(frame_key ^ (2 * i + 1));
              const double radius = std::sqrt(-2.0 * fm.log(unit(r1)));
              double c, s;
              fm.cos_sin_2pi(unit(r2), c, s);
              xy += Vector2d(radius * c * lateral_x, radius * s * lateral_y);
            }
            ray_xy[(v - v0) * kTile + (u - u0)] = xy;
            x0 = std::min(x0, xy.x());
            x1 = std::max(x1, xy.x());
            y0 = std::min(y0, xy.y());
            y1 = std::max(y1, xy.y());
          }
        x0 -= kSlack;
        x1 += kSlack;
        y0 -= kSlack;
        y1 += kSlack;
        // The candidates that reach into the tile's frustum, nearest first.
        tile.clear();
        for (const Candidate& c : candidates) {
          if (c.cylinder) {
            if (!c.everywhere && (c.x1 < x0 || c.x0 > x1 || c.y1 < y0 || c.y0 > y1)) continue;
            const double near = c.z_min - kDepthSlack * (1 + std::abs(c.z_min));
            if (c.everywhere)
              tile.push_back({&c, near, -INFINITY, INFINITY, -INFINITY, INFINITY});
            else
              tile.push_back({&c, near, c.x0 - kSlack, c.x1 + kSlack, c.y0 - kSlack, c.y1 + kSlack});
            continue;
          }
          if (c.x1 < x0 || c.x0 > x1 || c.y1 < y0 || c.y0 > y1) continue;
          clipped.assign(camera_vertices.begin() + static_cast<std::ptrdiff_t>(c.first),
                      camera_vertices.begin() + static_cast<std::ptrdiff_t>(c.first + c.count));
          clip(clipped, spare, 0, 0, 1, -kNear);
          clip(spare, clipped, 0, 0, -1, z_far);
          clip(clipped, spare, 1, 0, -x0, 0);
          clip(spare, clipped, -1, 0, x1, 0);
          clip(clipped, spare, 0, 1, -y0, 0);
          clip(spare, clipped, 0, -1, y1, 0);
          if (clipped.empty()) continue;
          TileCandidate tc{&c, INFINITY, INFINITY, -INFINITY, INFINITY, -INFINITY};
          for (const Vector3d& p : clipped) {
            tc.near = std::min(tc.near, p.z());
            tc.x0 = std::min(tc.x0, p.x() / p.z());
            tc.x1 = std::max(tc.x1, p.x() / p.z());
            tc.y0 = std::min(tc.y0, p.y() / p.z());
            tc.y1 = std::max(tc.y1, p.y() / p.z());
          }
          tc.near -= kDepthSlack * (1 + tc.near);
          tc.x0 -= kSlack;
          tc.x1 += kSlack;
          tc.y0 -= kSlack;
          tc.y1 += kSlack;
          if (c.convex) {
            // The tile's corner rays all meet the polygon: then so does every ray between them.
            tc.covers = true;
            for (const Vector2d& corner : {Vector2d(x0, y0), Vector2d(x1, y0), Vector2d(x1, y1), Vector2d(x0, y1)}) {
              const Vector3d d = r * Vector3d(corner.x(), corner.y(), 1.0);
              double t;
              tc.covers = tc.covers && detail::plane_hit(*c.polygon, c.normal_dot_o, d, INFINITY, t) &&
                          detail::inside_2d(c.polygon->local, detail::plane_coordinates(*c.polygon, origin, d, t));
            }
          }
          tile.push_back(tc);
        }
        std::sort(tile.begin(), tile.end(), [](const TileCandidate& a, const TileCandidate& b) { return a.near < b.near; });

        // The nearest hit per pixel; of equal t the lowest rank, as World::intersect.
        std::size_t hits = 0;
        for (std::size_t j = 0; j < (v1 - v0) * kTile; ++j) {
          if (j % kTile >= u1 - u0) continue;
          const Vector2d& xy = ray_xy[j];
          const Vector3d dir = r * Vector3d(xy.x(), xy.y(), 1.0);  // z component in the camera frame stays 1: t is depth
          double best_t = t_max;
          const Candidate* best = nullptr;
          for (const TileCandidate& tc : tile) {
            if (tc.near > best_t) break;
            const Candidate& c = *tc.c;
            double t;
            bool hit;
            if (tc.covers) {
              hit = detail::plane_hit(*c.polygon, c.normal_dot_o, dir, t_max, t);
            } else {
              if (xy.x() < tc.x0 || xy.x() > tc.x1 || xy.y() < tc.y0 || xy.y() > tc.y1) continue;
              Vector2d q;
              hit = c.polygon ? detail::polygon_hit(*c.polygon, c.normal_dot_o, origin, dir, t_max, t, q)
                              : detail::cylinder_hit(*c.cylinder, origin, dir, t_max, t);
            }
            if (!hit || t > best_t || (t == best_t && (!best || c.rank > best->rank))) continue;
            best_t = t;
            best = &c;
          }
          if (!best) continue;
          found[hits++] = {j, best, best_t, dir};
        }
        // Colour, then depth.
        std::size_t depths = 0;
        for (std::size_t h = 0; h < hits; ++h) {
          const Found& f = found[h];
          const std::size_t i = (v0 + f.j / kTile) * width + u0 + f.j % kTile;
          const Hit hit = f.c->polygon
                              ? detail::polygon_shade(*f.c->polygon, f.dir, f.t, detail::plane_coordinates(*f.c->polygon, origin, f.dir, f.t), f.c->id)
                              : detail::cylinder_shade(*f.c->cylinder, origin, f.dir, f.t, f.c->id);
          const double cos_incidence = std::abs(hit.normal.dot(f.dir)) / f.dir.norm();
          const float shade = static_cast<float>(0.35 + 0.65 * cos_incidence);
          for (int c = 0; c < 3; ++c)
            frame.rgb[3 * i + static_cast<std::size_t>(c)] =
                static_cast<std::uint8_t>(std::clamp(hit.colour[c] * shade * 255.0f + 0.5f, 0.0f, 255.0f));
          if (f.t < camera_.min_range_m || f.t > camera_.max_range_m) continue;  // out of range: no depth
          depth[depths++] = {i, f.t, cos_incidence, f.c->id};
        }
        for (std::size_t k = 0; k < depths; ++k) {
          const Depth& p = depth[k];
          const double z = p.z;
          double value = z;
          if (noise_.enabled) {
            const std::uint64_t r3 = mix(frame_key ^ (2 * p.i) ^ 0x5555555555555555ull), r4 = mix(r3);
            if (unit(r4) < noise_.dropout) continue;
            const double clamped = std::clamp(p.cos_incidence, 0.0, 1.0);
            double incidence = fm.acos(clamped);
            // The cut-off decides as libm would.
            if (std::abs(incidence - max_incidence) < 1e-9) incidence = std::acos(clamped);
            if (incidence > max_incidence) continue;
            const double jz = std::sqrt(-2.0 * fm.log(unit(r3))) * fm.cos_2pi(unit(mix(r4)));
            const double theta = std::min(incidence, M_PI / 2 - 1e-3);
            const double sigma_mm =
                1.5 - 0.5 * z + 0.3 * z * z + 0.1 * (z * std::sqrt(z)) * theta * theta / ((M_PI / 2 - theta) * (M_PI / 2 - theta));
            value += jz * sigma_mm / 1000.0;
          }
          frame.depth_m[p.i] = whole_mm(value);
          if (labels) (*labels)[p.i] = p.id;
        }
      }
  });
  return frame;
}

}  // namespace wpca::robot::sim
