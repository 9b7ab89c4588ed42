#include "wpca/robot/sim/kinect.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <thread>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "ray_cast.hpp"
#include "wpca/robot/sim/random.hpp"

namespace wpca::robot::sim {

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// The correctly rounded square root (as std::sqrt) without the errno branch
// for negative arguments, which costs a compare and jump per call.
inline double exact_sqrt(double x) {
#if defined(__SSE2__)
  return _mm_cvtsd_f64(_mm_sqrt_sd(_mm_setzero_pd(), _mm_set_sd(x)));
#else
  return std::sqrt(x);
#endif
}

// acos for the noise's incidence angle, table-driven and accurate to about
// 1e-16 absolute (a few ulp): a table entry and a short Taylor series on the
// remainder. The table is filled once from libm.
class FastMath {
 public:
  FastMath() {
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

  // acos(c) for c in [0, 1] from x = sqrt((1 - c) / 2) in [0, 0.7072], as 2 asin(x).
  [[nodiscard]] double acos_of_half_root(double x) const {
    const int k = std::min(static_cast<int>(x * (kAsin / kAsinRange)), kAsin - 1);
    const double h = x - (k + 0.5) * (kAsinRange / kAsin);
    const auto& b = asin_[static_cast<std::size_t>(k)];
    static_assert(kAsinDegree == 7);
    // Estrin's scheme: a short chain of dependent operations.
    const double h2 = h * h;
    const double p = (b[0] + h * b[1]) + h2 * (b[2] + h * b[3]) + (h2 * h2) * ((b[4] + h * b[5]) + h2 * (b[6] + h * b[7]));
    return 2.0 * p;
  }

 private:
  static constexpr int kAsin = 128, kAsinDegree = 7;
  static constexpr double kAsinRange = 0.75;
  std::array<std::array<double, kAsinDegree + 1>, kAsin> asin_{};
};

const FastMath& fast_math() {
  static const FastMath m;
  return m;
}

// The standard normal quantile Phi^-1(p) for p in (0, 1) to ~1e-15: Acklam's
// rational approximation (relative error < 1.2e-9) and one Halley step on
// erfc. Used only to fill NormalQuantiles.
double normal_quantile(double p) {
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                                 1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02, 6.680131188771972e+01,
                                 -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                 -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00, 3.754408661907416e+00};
  const double low = 0.02425;
  double x;
  if (p < low || p > 1 - low) {
    const double q = std::sqrt(-2 * std::log(p < low ? p : 1 - p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) / ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
    if (p > 1 - low) x = -x;
  } else {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  }
  const double e = 0.5 * std::erfc(-x / M_SQRT2) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

// The noise's standard normal draws (KinectNoise): a 16-bit field f of a
// pixel's draw stands for the quantile Phi^-1((f + 0.5) / 65536), scaled so
// that the 65536 values (mean exactly 0: the table is antisymmetric) have
// variance 1 (the unscaled ones have 1 - 3e-4: no tails beyond 4.3 sigma).
class NormalQuantiles {
 public:
  NormalQuantiles() {
    std::array<double, kSize / 2> half{};
    double sum_squares = 0;
    for (std::size_t k = 0; k < kSize / 2; ++k) {
      half[k] = normal_quantile((static_cast<double>(k) + 0.5) / static_cast<double>(kSize));
      sum_squares += 2 * half[k] * half[k];
    }
    const double scale = 1.0 / std::sqrt(sum_squares / static_cast<double>(kSize));
    for (std::size_t k = 0; k < kSize / 2; ++k) {
      table_[k] = static_cast<float>(half[k] * scale);
      table_[kSize - 1 - k] = -table_[k];
    }
  }
  // The normal value of the low 16 bits.
  [[nodiscard]] double operator()(std::uint64_t bits) const { return table_[bits & (kSize - 1)]; }

 private:
  static constexpr std::size_t kSize = 65536;
  std::array<float, kSize> table_{};
};

const NormalQuantiles& normal_quantiles() {
  static const NormalQuantiles q;
  return q;
}

// A pixel's noise: ONE splitmix64 draw, mix(frame_key ^ pixel), as four
// 16-bit fields: bits 0-15 and 16-31 the lateral jitter in x and y, 32-47 the
// axial noise (standard normal, NormalQuantiles), 48-63 the dropout (the
// uniform (f + 0.5) / 65536 below the rate: f < dropout_fields(rate)).
std::uint64_t pixel_draw(std::uint64_t frame_key, std::uint64_t pixel) { return mix(frame_key ^ pixel); }
constexpr int kLateralX = 0, kLateralY = 16, kAxial = 32, kDropout = 48;
std::uint64_t dropout_fields(double rate) {
  return static_cast<std::uint64_t>(std::clamp(std::ceil(rate * 65536.0 - 0.5), 0.0, 65536.0));
}

// The Kinect v2 reports whole millimetres: round(depth * 1000) / 1000.
float whole_mm(double depth) {
  const double mm = depth * 1000.0;
  // For 1 <= mm < 2^52, mm + 0.5 is exact and truncation is std::round.
  const double rounded = mm >= 1.0 && mm < 0x1.0p52 ? static_cast<double>(static_cast<std::int64_t>(mm + 0.5)) : std::round(mm);
  return static_cast<float>(rounded / 1000.0);
}

// whole_mm by table for depths within [0, 8.192) m: the same floats, without the division.
class WholeMm {
 public:
  WholeMm() {
    for (std::size_t k = 0; k < kSize; ++k) metres_[k] = static_cast<float>(static_cast<double>(k) / 1000.0);
  }
  [[nodiscard]] float operator()(double depth) const {
    const double mm = depth * 1000.0;
    if (!(mm >= 1.0 && mm < static_cast<double>(kSize) - 1.0)) return whole_mm(depth);
    return metres_[static_cast<std::size_t>(mm + 0.5)];
  }

 private:
  static constexpr std::size_t kSize = 8192;
  std::array<float, kSize> metres_{};
};

const WholeMm& whole_mm_table() {
  static const WholeMm t;
  return t;
}

// detail::texture_factor (the reference's) with std::fmod(x, y) for the
// bricks' mortar as x - trunc(x / y) y: the same but within ~1e-14 of a
// mortar line's edge (glibc's fmod is exact and slow).
float texture_factor_fast(Texture t, double u, double v) {
  if (t != Texture::Bricks) return detail::texture_factor(t, u, v);
  const auto mod = [](double x, double y) { return x - std::trunc(x / y) * y; };
  const long row = detail::floor_long(v / 0.1);
  const double shifted = u + (row & 1 ? 0.125 : 0.0);
  const bool mortar = mod(v, 0.1) < 0.012 || mod(shifted + 100.0, 0.25) < 0.012;
  return mortar ? 0.6f : 1.0f;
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
  const double cos_max_incidence = std::cos(noise_.max_incidence_deg * M_PI / 180.0);
  const std::uint64_t dropout_below = dropout_fields(noise_.dropout);
  const NormalQuantiles& normal = normal_quantiles();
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
        // The pixel's one draw (pixel_draw): lateral jitter, axial noise, dropout.
        const std::uint64_t draw = pixel_draw(frame_key, i);
        Vector3d ray_c(rays_[i].x(), rays_[i].y(), 1.0);
        if (noise_.enabled) ray_c += Vector3d(normal(draw >> kLateralX) * lateral_x, normal(draw >> kLateralY) * lateral_y, 0.0);
        const Vector3d dir = r * ray_c;  // z component in the camera frame stays 1: t is depth
        const auto hit = world_.intersect(origin, dir, t_max);
        if (!hit) continue;
        const double z = hit->t;
        const double cos_incidence = std::abs(hit->normal.dot(dir.normalized()));
        // Shading: ambient plus a light at the camera, so walls of one colour still differ by angle.
        const float shade = static_cast<float>(0.35 + 0.65 * cos_incidence);
        for (int c = 0; c < 3; ++c)
          frame.rgb[3 * i + static_cast<std::size_t>(c)] =
              static_cast<std::uint8_t>(std::clamp(hit->colour[c] * shade * 255.0f + 0.5f, 0.0f, 255.0f));
        if (z < camera_.min_range_m || z > camera_.max_range_m) continue;  // out of range: no depth
        // Grazing (incidence > max_incidence, as cos(incidence) < cos(max_incidence)) and dropped returns: no depth.
        if (noise_.enabled && (cos_incidence < cos_max_incidence || (draw >> kDropout) < dropout_below)) continue;
        double depth = z;
        if (noise_.enabled) {
          const double incidence = std::acos(std::clamp(cos_incidence, 0.0, 1.0));
          const double theta = std::min(incidence, M_PI / 2 - 1e-3);
          const double sigma_mm = 1.5 - 0.5 * z + 0.3 * z * z + 0.1 * std::pow(z, 1.5) * theta * theta / ((M_PI / 2 - theta) * (M_PI / 2 - theta));
          depth += normal(draw >> kAxial) * sigma_mm / 1000.0;
        }
        // The Kinect v2 reports whole millimetres.
        frame.depth_m[i] = static_cast<float>(std::round(depth * 1000.0) / 1000.0);
        if (labels) (*labels)[i] = hit->primitive;
      }
    });
    return frame;
  }

  // Tiled (issue 23): per frame the primitives that can be in view; per
  // 16x16-pixel tile the candidates that reach into the frustum of its
  // jittered rays, nearest first, and whether a polygon covers the whole tile
  // (convex or not: then a ray needs only the plane test); per pixel the
  // nearest candidate. Each stage runs as short loops over the tile's pixels
  // with values in arrays, so that the pixels' long dependent chains (mix,
  // sqrt, division) overlap; the square roots and divisions of cos(incidence)
  // and of the noise's sigma two at a time (SSE2: the same IEEE operations in
  // the same order, so the same bits). The frame is the reference's bytes
  // except where a value lies within ~1e-13 of a rounding step (table-driven
  // acos, z sqrt(z) for pow(z, 1.5), the mortar's fmod, |n.d| / |d| for
  // n.(d / |d|)).
  // Tiled: the primitives in front of the camera and within range, in camera coordinates.
  const FastMath& fm = fast_math();
  const WholeMm& mm = whole_mm_table();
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

  // Whether polygon c is met by every ray within [x0, x1] x [y0, y1] (the
  // tile's rays with slack): the four corner rays meet its plane in front, at
  // q0..q3 (in-plane coordinates), and the quadrilateral q0..q3 (which holds
  // every hit on the plane of the rays between them) lies inside the polygon.
  // Convex: the corners inside suffice. Otherwise, in addition, no edge of the
  // polygon may touch the quadrilateral's edges (then the quadrilateral is
  // wholly inside or wholly outside, and a corner tells). Conservative: where
  // it says no, each ray gets the full inside test.
  auto covers = [&](const Candidate& c, double x0, double x1, double y0, double y1) {
    std::array<Vector2d, 4> q;
    const std::array<Vector2d, 4> corners = {Vector2d(x0, y0), Vector2d(x1, y0), Vector2d(x1, y1), Vector2d(x0, y1)};
    for (std::size_t k = 0; k < 4; ++k) {
      const Vector3d d = r * Vector3d(corners[k].x(), corners[k].y(), 1.0);
      double t;
      if (!detail::plane_hit(*c.polygon, c.normal_dot_o, d, INFINITY, t)) return false;
      q[k] = detail::plane_coordinates(*c.polygon, origin, d, t);
      if (!detail::inside_2d(c.polygon->local, q[k])) return false;
    }
    if (c.convex) return true;
    const auto orient = [](const Vector2d& a, const Vector2d& b, const Vector2d& p) {
      return (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
    };
    Eigen::AlignedBox2d box;
    for (const Vector2d& p : q) box.extend(p);
    const std::vector<Vector2d>& poly = c.polygon->local;
    for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
      const Vector2d& a = poly[j];
      const Vector2d& b = poly[i];
      if (std::max(a.x(), b.x()) < box.min().x() || std::min(a.x(), b.x()) > box.max().x() || std::max(a.y(), b.y()) < box.min().y() ||
          std::min(a.y(), b.y()) > box.max().y())
        continue;
      for (std::size_t k = 0; k < 4; ++k) {
        const Vector2d& p0 = q[k];
        const Vector2d& p1 = q[(k + 1) % 4];
        if (orient(a, b, p0) * orient(a, b, p1) <= 0 && orient(p0, p1, a) * orient(p0, p1, b) <= 0) return false;  // they touch
      }
    }
    return true;
  };
  // The candidates that reach into the tile [x0, x1] x [y0, y1], nearest first.
  auto collect = [&](double x0, double x1, double y0, double y1, std::vector<Vector3d>& clipped, std::vector<Vector3d>& spare,
                     std::vector<TileCandidate>& tile) {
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
      tc.covers = covers(c, x0, x1, y0, y1);
      tile.push_back(tc);
    }
    std::sort(tile.begin(), tile.end(), [](const TileCandidate& a, const TileCandidate& b) { return a.near < b.near; });
  };

  const std::size_t width = static_cast<std::size_t>(camera_.width), height = static_cast<std::size_t>(camera_.height);
  const std::size_t tiles_x = (width + kTile - 1) / kTile, tile_rows = (height + kTile - 1) / kTile;
  const double min_range = camera_.min_range_m, max_range = camera_.max_range_m;
  const bool noisy = noise_.enabled;
  std::uint8_t* const rgb_out = frame.rgb.data();
  float* const depth_out = frame.depth_m.data();
  int* const label_out = labels ? labels->data() : nullptr;
  run(tile_rows, [&](std::size_t first_row, std::size_t last_row) {
    std::vector<Vector3d> clipped, spare;
    std::vector<TileCandidate> tile;
    // Every stage below is a short loop over the tile's pixels (or hits) with
    // the values in arrays, so that the CPU overlaps the pixels' long chains
    // of dependent arithmetic (mix, sqrt, division) instead of waiting
    // for each pixel's in turn.
    constexpr std::size_t kPixels = kTile * kTile;
    std::array<std::size_t, kPixels> index;            // tile pixel -> image pixel
    std::array<double, kPixels> xs, ys, w0, w1, dz;    // jittered ray (x/z, y/z); scratch
    std::array<std::uint64_t, kPixels> draws{};        // the pixels' noise draws
    std::array<std::size_t, kPixels> hit_i;            // hits: image pixel
    std::array<std::uint64_t, kPixels> hit_draw;
    std::array<const Candidate*, kPixels> hit_c;
    std::array<double, kPixels> hit_t, hit_dx, hit_dy, hit_dz, hit_cos;
    std::array<float, kPixels> hit_r, hit_g, hit_b;     // the hits' surface colour
    std::array<std::size_t, kPixels> depth_k;          // hits with depth: their hit number
    for (std::size_t ty = first_row; ty < last_row; ++ty)
      for (std::size_t tx = 0; tx < tiles_x; ++tx) {
        const std::size_t u0 = tx * kTile, v0 = ty * kTile;
        const std::size_t u1 = std::min(u0 + kTile, width), v1 = std::min(v0 + kTile, height);
        std::size_t m = 0;
        for (std::size_t v = v0; v < v1; ++v)
          for (std::size_t u = u0; u < u1; ++u) index[m++] = v * width + u;
        // The tile's rays, jittered as PerPixelRay does (the pixel's draw), and their bounds.
        if (noisy) {
          for (std::size_t j = 0; j < m; ++j) draws[j] = pixel_draw(frame_key, index[j]);
          for (std::size_t j = 0; j < m; ++j) {
            xs[j] = static_cast<double>(rays_[index[j]].x()) + normal(draws[j] >> kLateralX) * lateral_x;
            ys[j] = static_cast<double>(rays_[index[j]].y()) + normal(draws[j] >> kLateralY) * lateral_y;
          }
        } else {
          for (std::size_t j = 0; j < m; ++j) {
            xs[j] = rays_[index[j]].x();
            ys[j] = rays_[index[j]].y();
          }
        }
        double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
        for (std::size_t j = 0; j < m; ++j) {
          x0 = std::min(x0, xs[j]);
          x1 = std::max(x1, xs[j]);
          y0 = std::min(y0, ys[j]);
          y1 = std::max(y1, ys[j]);
        }
        x0 -= kSlack;
        x1 += kSlack;
        y0 -= kSlack;
        y1 += kSlack;
        collect(x0, x1, y0, y1, clipped, spare, tile);

        // The nearest hit per pixel; of equal t the lowest rank, as World::intersect.
        std::size_t hits = 0;
        for (std::size_t j = 0; j < m; ++j) {
          const double x = xs[j], y = ys[j];
          const Vector3d dir = r * Vector3d(x, y, 1.0);  // z component in the camera frame stays 1: t is depth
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
              if (x < tc.x0 || x > tc.x1 || y < tc.y0 || y > tc.y1) continue;
              Vector2d q;
              hit = c.polygon ? detail::polygon_hit(*c.polygon, c.normal_dot_o, origin, dir, t_max, t, q)
                              : detail::cylinder_hit(*c.cylinder, origin, dir, t_max, t);
            }
            if (!hit || t > best_t || (t == best_t && (!best || c.rank > best->rank))) continue;
            best_t = t;
            best = &c;
          }
          hit_i[hits] = index[j];
          hit_draw[hits] = draws[j];
          hit_c[hits] = best;
          hit_t[hits] = best_t;
          hit_dx[hits] = dir.x();
          hit_dy[hits] = dir.y();
          hit_dz[hits] = dir.z();
          hits += best != nullptr;
        }

        // Colour: surface colour (texture) shaded by the angle of incidence.
        for (std::size_t h = 0; h < hits; ++h) {
          const Vector3d dir(hit_dx[h], hit_dy[h], hit_dz[h]);
          const Candidate& c = *hit_c[h];
          const double t = hit_t[h];
          double facing_dot;
          Eigen::Vector3f colour;
          if (c.polygon) {
            const Polygon& p = *c.polygon;
            facing_dot = p.normal.dot(dir);  // |facing normal . dir| is |normal . dir|
            colour = p.material.colour;
            if (p.material.texture != Texture::Plain) {
              const Vector2d q = detail::plane_coordinates(p, origin, dir, t);
              colour = colour * texture_factor_fast(p.material.texture, q.x(), q.y());
            }
          } else {
            const Cylinder& cy = *c.cylinder;
            const Vector3d x = origin + t * dir;
            const Vector3d normal = Vector3d(x.x() - cy.center.x(), x.y() - cy.center.y(), 0).normalized();
            facing_dot = normal.dot(dir);
            colour = cy.material.colour;
            if (cy.material.texture != Texture::Plain)
              colour = colour * detail::texture_factor(cy.material.texture, std::atan2(normal.y(), normal.x()) * cy.radius_m, x.z());
          }
          hit_cos[h] = std::abs(facing_dot);
          hit_r[h] = colour[0];
          hit_g[h] = colour[1];
          hit_b[h] = colour[2];
        }
        // cos(incidence) = |facing normal . dir| / |dir|, two at a time.
        std::size_t h0 = 0;
#if defined(__SSE2__)
        for (; h0 + 2 <= hits; h0 += 2) {
          const __m128d dx = _mm_loadu_pd(&hit_dx[h0]), dy = _mm_loadu_pd(&hit_dy[h0]), dz2 = _mm_loadu_pd(&hit_dz[h0]);
          const __m128d squared_norm = _mm_add_pd(_mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy)), _mm_mul_pd(dz2, dz2));
          _mm_storeu_pd(&hit_cos[h0], _mm_div_pd(_mm_loadu_pd(&hit_cos[h0]), _mm_sqrt_pd(squared_norm)));
        }
#endif
        for (; h0 < hits; ++h0)
          hit_cos[h0] /= exact_sqrt(Vector3d(hit_dx[h0], hit_dy[h0], hit_dz[h0]).squaredNorm());  // dir.norm()
        for (std::size_t h = 0; h < hits; ++h) {
          const float shade = static_cast<float>(0.35 + 0.65 * hit_cos[h]);
          std::uint8_t* out = rgb_out + 3 * hit_i[h];
          const float colour[3] = {hit_r[h], hit_g[h], hit_b[h]};
          for (int k = 0; k < 3; ++k) {
            // std::clamp(value, 0, 255) for the finite value, as min/max (no branches).
            const float value = colour[k] * shade * 255.0f + 0.5f;
            out[k] = static_cast<std::uint8_t>(std::min(std::max(value, 0.0f), 255.0f));
          }
        }

        // Depth: in range, then the noise (§3.4; KinectNoise), in whole millimetres.
        std::size_t depths = 0;
        if (!noisy) {
          for (std::size_t h = 0; h < hits; ++h) {
            depth_k[depths] = h;
            depths += !(hit_t[h] < min_range || hit_t[h] > max_range);
          }
          for (std::size_t k = 0; k < depths; ++k) {
            const std::size_t h = depth_k[k];
            depth_out[hit_i[h]] = mm(hit_t[h]);
            if (label_out) label_out[hit_i[h]] = hit_c[h]->id;
          }
          continue;
        }
        // The returns with depth (as PerPixelRay): in range, not grazing, not dropped; their depth and cos(incidence) in a row.
        for (std::size_t h = 0; h < hits; ++h) {
          depth_k[depths] = h;
          dz[depths] = hit_t[h];
          w0[depths] = hit_cos[h];
          const bool in_range = !(hit_t[h] < min_range || hit_t[h] > max_range);
          const bool returns = !(hit_cos[h] < cos_max_incidence) && !((hit_draw[h] >> kDropout) < dropout_below);
          depths += in_range && returns;
        }
        // The incidence, acos(c) = 2 asin(sqrt((1 - c) / 2)): the square roots two at a time, then the table.
        std::size_t k = 0;
#if defined(__SSE2__)
        for (; k + 2 <= depths; k += 2) {
          const __m128d c = _mm_min_pd(_mm_max_pd(_mm_loadu_pd(&w0[k]), _mm_setzero_pd()), _mm_set1_pd(1.0));  // std::clamp(c, 0, 1)
          _mm_storeu_pd(&w0[k], _mm_sqrt_pd(_mm_mul_pd(_mm_sub_pd(_mm_set1_pd(1.0), c), _mm_set1_pd(0.5))));
        }
#endif
        for (; k < depths; ++k) w0[k] = exact_sqrt((1.0 - std::clamp(w0[k], 0.0, 1.0)) * 0.5);
        for (k = 0; k < depths; ++k) w0[k] = fm.acos_of_half_root(w0[k]);
        // sigma_z(z, theta) (KinectNoise), two at a time (the same operations in the same order as the scalar tail).
        k = 0;
#if defined(__SSE2__)
        for (; k + 2 <= depths; k += 2) {
          const __m128d z = _mm_loadu_pd(&dz[k]);
          const __m128d theta = _mm_min_pd(_mm_loadu_pd(&w0[k]), _mm_set1_pd(M_PI / 2 - 1e-3));  // std::min(theta, pi/2 - 1e-3)
          const __m128d rest = _mm_sub_pd(_mm_set1_pd(M_PI / 2), theta);
          const __m128d base = _mm_add_pd(_mm_sub_pd(_mm_set1_pd(1.5), _mm_mul_pd(_mm_set1_pd(0.5), z)), _mm_mul_pd(_mm_mul_pd(_mm_set1_pd(0.3), z), z));
          const __m128d z15 = _mm_mul_pd(z, _mm_sqrt_pd(z));
          const __m128d tilt = _mm_div_pd(_mm_mul_pd(_mm_mul_pd(_mm_mul_pd(_mm_set1_pd(0.1), z15), theta), theta), _mm_mul_pd(rest, rest));
          _mm_storeu_pd(&w1[k], _mm_add_pd(base, tilt));
        }
#endif
        for (; k < depths; ++k) {
          const double z = dz[k];
          const double theta = std::min(w0[k], M_PI / 2 - 1e-3);
          w1[k] = 1.5 - 0.5 * z + 0.3 * z * z + 0.1 * (z * exact_sqrt(z)) * theta * theta / ((M_PI / 2 - theta) * (M_PI / 2 - theta));
        }
        for (k = 0; k < depths; ++k) {
          const std::size_t h = depth_k[k];
          depth_out[hit_i[h]] = mm(dz[k] + normal(hit_draw[h] >> kAxial) * w1[k] / 1000.0);
          if (label_out) label_out[hit_i[h]] = hit_c[h]->id;
        }
      }
  });
  return frame;
}

}  // namespace wpca::robot::sim
