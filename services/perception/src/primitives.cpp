// Lines, points, the floor and the world frame from planes (thesis
// Algorithm 3 lines 12-21, Algorithms 5-7, Eq. 3.2).
#include <Eigen/SVD>
#include <fmt/format.h>

#include "wpca/perception/perception.hpp"
#include "wpca/wplang/printer.hpp"

namespace wpca::perception {

std::vector<Plane> merge_duplicates(const Cloud& cloud, std::vector<Plane> planes, double angle_deg, double offset_m) {
  // Algorithm 3 line 12: planes with similar normals and distances are one plane.
  const double cos_limit = std::cos(angle_deg * M_PI / 180.0);
  bool merged = true;
  while (merged) {
    merged = false;
    for (std::size_t i = 0; i < planes.size() && !merged; ++i)
      for (std::size_t j = i + 1; j < planes.size() && !merged; ++j) {
        if (planes[i].normal.dot(planes[j].normal) < cos_limit) continue;
        if (std::abs(planes[i].offset_m - planes[j].offset_m) > offset_m) continue;
        std::vector<int> pixels = planes[i].pixels;
        pixels.insert(pixels.end(), planes[j].pixels.begin(), planes[j].pixels.end());
        planes[i] = fit_plane(cloud, pixels);
        planes.erase(planes.begin() + static_cast<long>(j));
        merged = true;
      }
  }
  std::stable_sort(planes.begin(), planes.end(), [](const Plane& a, const Plane& b) { return a.support > b.support; });
  return planes;
}

int find_floor(const std::vector<Plane>& planes, const PerceptionConfig& config, const Eigen::Vector3d& viewpoint_robot) {
  const Eigen::Vector3d up = -config.gravity.normalized();
  const double cos_limit = std::cos(config.floor_angle_deg * M_PI / 180.0);
  int best = -1;
  double best_drop = -INFINITY;
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const Plane& p = planes[i];
    if (p.normal.dot(up) < cos_limit) continue;  // normal against gravity (belief 9)
    if (config.floor_height_known) {
      if (std::abs(p.offset_m) > config.floor_height_tolerance_m) continue;  // the robot stands on it: z = 0
      if (best < 0 || p.support > planes[static_cast<std::size_t>(best)].support) best = static_cast<int>(i);
    } else {
      // No mount, no floor height: the floor is below everything else that
      // faces up (a desk top is larger in a TUM frame, but higher).
      const double drop = p.distance(viewpoint_robot);  // the camera's height over the plane (normals face it)
      if (p.area_m2 < config.min_floor_area_m2 || drop < config.min_floor_drop_m) continue;
      if (drop > best_drop) best_drop = drop, best = static_cast<int>(i);
    }
  }
  return best;
}

namespace {

// Points near a corner, found without scanning every inlier: pixels grouped
// into image tiles, each with the 3D box of its points. A tile whose box lies
// farther than the radius from the corner holds no point within it, so the
// counts are exactly those of a full scan (this is only faster: a corner test
// looked at both planes' every inlier, half of perception's time on wide
// views with a dozen planes, bench/README.md).
constexpr int kTilePx = 16;

struct TiledPixels {
  struct Tile {
    int begin = 0, end = 0;  // range in `pixels`
    Eigen::AlignedBox3d box;
  };
  std::vector<int> pixels;  // valid pixels, grouped by tile
  std::vector<Tile> tiles;  // non-empty ones
};

TiledPixels tile_pixels(const Cloud& cloud, const std::vector<int>& pixels) {
  TiledPixels out;
  if (cloud.width <= 0 || cloud.height <= 0) return out;
  const int tiles_x = (cloud.width + kTilePx - 1) / kTilePx;
  const int tiles_y = (cloud.height + kTilePx - 1) / kTilePx;
  std::vector<int> count(static_cast<std::size_t>(tiles_x * tiles_y) + 1, 0);
  auto key = [&](int px) { return (px / cloud.width / kTilePx) * tiles_x + (px % cloud.width) / kTilePx; };
  auto valid = [&](int px) { return px >= 0 && static_cast<std::size_t>(px) < cloud.points.size() && std::isfinite(cloud.points[static_cast<std::size_t>(px)].z()); };
  for (int px : pixels)
    if (valid(px)) ++count[static_cast<std::size_t>(key(px)) + 1];
  for (std::size_t t = 1; t < count.size(); ++t) count[t] += count[t - 1];  // count[t]: where tile t begins
  out.pixels.resize(static_cast<std::size_t>(count.back()));
  std::vector<int> next(count.begin(), count.end() - 1);
  for (int px : pixels)
    if (valid(px)) out.pixels[static_cast<std::size_t>(next[static_cast<std::size_t>(key(px))]++)] = px;
  for (std::size_t t = 0; t + 1 < count.size(); ++t) {
    if (count[t] == count[t + 1]) continue;
    TiledPixels::Tile tile{count[t], count[t + 1], {}};
    for (int k = tile.begin; k < tile.end; ++k) tile.box.extend(cloud.points[static_cast<std::size_t>(out.pixels[static_cast<std::size_t>(k)])].cast<double>());
    out.tiles.push_back(tile);
  }
  return out;
}

// Calls visit(x) for every point of `tiled` within sqrt(r2) of `corner`.
template <class Visit>
void for_points_near(const Cloud& cloud, const TiledPixels& tiled, const Eigen::Vector3d& corner, double r2, Visit&& visit) {
  for (const auto& tile : tiled.tiles) {
    if (tile.box.squaredExteriorDistance(corner) > r2) continue;
    for (int k = tile.begin; k < tile.end; ++k) {
      const Eigen::Vector3d x = cloud.points[static_cast<std::size_t>(tiled.pixels[static_cast<std::size_t>(k)])].cast<double>();
      if ((x - corner).squaredNorm() <= r2) visit(x);
    }
  }
}

EdgeEvidence edge_evidence(const Cloud& cloud, const Plane& i, const TiledPixels& j, const Eigen::Vector3d& corner, double radius_m,
                           const PerceptionConfig& config) {
  EdgeEvidence e;
  const double margin = std::max(config.corner_margin_m, 3.0 * i.rms_m);  // beyond plane i's noise
  for_points_near(cloud, j, corner, radius_m * radius_m, [&](const Eigen::Vector3d& x) {
    const double d = i.distance(x);
    if (d > margin) ++e.positive;
    else if (d < -margin) ++e.negative;
  });
  const std::size_t n = e.positive + e.negative;
  if (n < config.corner_min_evidence) return e;
  if (static_cast<double>(e.positive) >= config.corner_majority * static_cast<double>(n)) e.kind = geom::CornerKind::Concave;
  else if (static_cast<double>(e.negative) >= config.corner_majority * static_cast<double>(n)) e.kind = geom::CornerKind::Convex;
  return e;
}

// classify_corner over planes whose pixels are already tiled (tiles[i] for planes[i]).
geom::CornerKind corner_kind(const Cloud& cloud, const std::vector<Plane>& planes, const std::vector<TiledPixels>& tiles, int a, int b, int c,
                             const Eigen::Vector3d& corner, double radius_m, const PerceptionConfig& config) {
  using geom::CornerKind;
  const int ids[3] = {a, b, c};
  for (int id : ids)
    if (id < 0 || static_cast<std::size_t>(id) >= planes.size() || static_cast<std::size_t>(id) >= tiles.size()) return CornerKind::Unknown;
  int concave_edges = 0;
  bool convex = false;
  for (int e = 0; e < 3; ++e) {
    const auto p = static_cast<std::size_t>(ids[e]), q = static_cast<std::size_t>(ids[(e + 1) % 3]);
    // Both directions of the edge: q's points against p, p's against q. The
    // floor around a box's foot is seen on both sides of a face, so one
    // direction may be undecided; a convex verdict either way wins.
    const CornerKind k1 = edge_evidence(cloud, planes[p], tiles[q], corner, radius_m, config).kind;
    const CornerKind k2 = edge_evidence(cloud, planes[q], tiles[p], corner, radius_m, config).kind;
    if (k1 == CornerKind::Convex || k2 == CornerKind::Convex) convex = true;
    else if (k1 == CornerKind::Concave || k2 == CornerKind::Concave) ++concave_edges;
  }
  if (convex) return CornerKind::Convex;
  return concave_edges == 3 ? CornerKind::Concave : CornerKind::Unknown;
}

std::vector<TiledPixels> tile_planes(const Cloud& cloud, const std::vector<Plane>& planes) {
  std::vector<TiledPixels> tiles;
  tiles.reserve(planes.size());
  for (const auto& p : planes) tiles.push_back(tile_pixels(cloud, p.pixels));
  return tiles;
}

}  // namespace

EdgeEvidence classify_edge(const Cloud& cloud, const Plane& i, const Plane& j, const Eigen::Vector3d& corner, double radius_m,
                           const PerceptionConfig& config) {
  return edge_evidence(cloud, i, tile_pixels(cloud, j.pixels), corner, radius_m, config);
}

geom::CornerKind classify_corner(const Cloud& cloud, const std::vector<Plane>& planes, int a, int b, int c, const Eigen::Vector3d& corner,
                                 double radius_m, const PerceptionConfig& config) {
  for (int id : {a, b, c})
    if (id < 0 || static_cast<std::size_t>(id) >= planes.size()) return geom::CornerKind::Unknown;
  // Only the three planes' pixels are tiled; the others stay empty.
  std::vector<TiledPixels> tiles(planes.size());
  for (int id : {a, b, c}) tiles[static_cast<std::size_t>(id)] = tile_pixels(cloud, planes[static_cast<std::size_t>(id)].pixels);
  return corner_kind(cloud, planes, tiles, a, b, c, corner, radius_m, config);
}

namespace {
// Line::t_min/t_max: the stretch of the line where both planes' inliers are.
constexpr double kLineNear_m = 0.03;
constexpr std::size_t kLineMinPoints = 20;     // both planes together
constexpr std::size_t kLineMinPerPlane = 5;

// 2nd-98th percentile of t: a few stray points near the line do not stretch it.
std::pair<double, double> t_range(std::vector<double>& ts) {
  const auto lo = static_cast<long>(ts.size() / 50), hi = static_cast<long>(ts.size() - 1 - ts.size() / 50);
  std::nth_element(ts.begin(), ts.begin() + lo, ts.end());
  const double t_lo = ts[static_cast<std::size_t>(lo)];
  std::nth_element(ts.begin(), ts.begin() + hi, ts.end());
  return {t_lo, ts[static_cast<std::size_t>(hi)]};
}

void bound_line(Line& line, const Cloud& cloud, const Plane& a, const Plane& b) {
  line.t_min = line.t_max = 0.0;
  line.bounded = false;
  std::vector<double> ts[2];
  for (int k = 0; k < 2; ++k)
    for (int px : (k == 0 ? a : b).pixels) {
      const Eigen::Vector3d d = cloud.points[static_cast<std::size_t>(px)].cast<double>() - line.point;
      const double t = d.dot(line.direction);
      if ((d - t * line.direction).squaredNorm() < kLineNear_m * kLineNear_m) ts[k].push_back(t);
    }
  if (ts[0].size() + ts[1].size() < kLineMinPoints || ts[0].size() < kLineMinPerPlane || ts[1].size() < kLineMinPerPlane) return;
  // Where both planes reach the line: a monitor standing on a desk meets it
  // along the monitor's width, not the desk's.
  const auto [a_lo, a_hi] = t_range(ts[0]);
  const auto [b_lo, b_hi] = t_range(ts[1]);
  const double lo = std::max(a_lo, b_lo), hi = std::min(a_hi, b_hi);
  if (hi <= lo) return;  // they approach the line at different places: no common edge
  line.t_min = lo;
  line.t_max = hi;
  line.bounded = true;
}
}  // namespace

void add_lines_and_points(WpSet& set, const Cloud& cloud, const PerceptionConfig& config) {
  const auto& planes = set.planes;
  const std::vector<TiledPixels> tiles = tile_planes(cloud, planes);
  for (std::size_t i = 0; i < planes.size(); ++i)
    for (std::size_t j = i + 1; j < planes.size(); ++j) {
      const Eigen::Vector3d& a = planes[i].normal;
      const Eigen::Vector3d& b = planes[j].normal;
      if (std::abs(a.dot(b)) > config.parallel_dot) continue;  // parallel planes do not meet
      const Eigen::Vector3d dir = a.cross(b).normalized();
      // The point of the line nearest the two planes' centroids.
      Eigen::Matrix3d m;
      m << a.transpose(), b.transpose(), dir.transpose();
      const Eigen::Vector3d rhs(planes[i].offset_m, planes[j].offset_m, dir.dot((planes[i].centroid + planes[j].centroid) / 2));
      Line line;
      line.point = m.colPivHouseholderQr().solve(rhs);
      line.direction = dir;
      line.plane_a = static_cast<int>(i);
      line.plane_b = static_cast<int>(j);
      line.uncertainty = std::hypot(planes[i].rms_m, planes[j].rms_m);
      bound_line(line, cloud, planes[i], planes[j]);
      set.lines.push_back(line);
      for (std::size_t k = j + 1; k < planes.size(); ++k) {
        const Eigen::Vector3d& c = planes[k].normal;
        if (std::abs(a.dot(c)) > config.parallel_dot || std::abs(b.dot(c)) > config.parallel_dot) continue;
        Eigen::Matrix3d abc;
        abc << a.transpose(), b.transpose(), c.transpose();
        if (std::abs(abc.determinant()) < 0.2) continue;  // nearly a pencil of planes: no stable point
        const Eigen::Vector3d x = abc.colPivHouseholderQr().solve(Eigen::Vector3d(planes[i].offset_m, planes[j].offset_m, planes[k].offset_m));
        set.points.push_back({x, static_cast<int>(i), static_cast<int>(j), static_cast<int>(k),
                              std::sqrt(planes[i].rms_m * planes[i].rms_m + planes[j].rms_m * planes[j].rms_m + planes[k].rms_m * planes[k].rms_m),
                              corner_kind(cloud, planes, tiles, static_cast<int>(i), static_cast<int>(j), static_cast<int>(k), x,
                                          config.corner_radius_m, config)});
      }
    }
}

bool is_room_wall(const Cloud& cloud, const Plane& plane, const Plane& floor, const PerceptionConfig& config) {
  // A room's wall rises out of the camera's view (its inliers reach the top
  // rows of the image) or above min_wall_height_m; the side of a table or a
  // desk (0.75 m) ends below both, with the wall behind it seen above. Without
  // this, the nook between a table's end and the wall is a concave corner too.
  if (plane.pixels.empty() || cloud.width <= 0) return false;
  // Robust to the few pixels where another surface crosses the plane (a wall
  // behind a table's end meets its plane along a vertical line): a wall has
  // many pixels in the top rows, or a 98th-percentile height above the limit.
  const int top_rows = std::max(1, static_cast<int>(config.wall_top_rows * cloud.height));
  std::size_t in_top_rows = 0;
  std::vector<double> heights;
  heights.reserve(plane.pixels.size());
  for (const int px : plane.pixels) {
    in_top_rows += px / cloud.width < top_rows ? 1 : 0;
    heights.push_back(floor.distance(cloud.points[static_cast<std::size_t>(px)].cast<double>()));
  }
  if (in_top_rows >= std::max<std::size_t>(20, plane.pixels.size() / 200)) return true;
  const auto high = heights.begin() + static_cast<long>(heights.size() * 98 / 100);
  std::nth_element(heights.begin(), high, heights.end());
  return *high >= config.min_wall_height_m;
}

namespace {

// What a wall candidate is, measured once per plane: is_room_wall, and its
// width along the floor and how much it bows across that width.
struct WallShape {
  bool room_wall = false;
  double width_m = 0.0;
  double sagitta_m = 0.0;
};

WallShape wall_shape(const Cloud& cloud, const Plane& plane, const Plane& floor, const PerceptionConfig& config) {
  WallShape w;
  w.room_wall = is_room_wall(cloud, plane, floor, config);
  if (plane.pixels.size() < 10) return w;
  // u: along the wall and the floor; residuals r(u) = a u² + b u + c. A flat
  // wall has a ≈ 0; a facet of a cylinder of radius R has a ≈ ±1/(2R).
  const Eigen::Vector3d u = plane.normal.cross(floor.normal).normalized();
  const std::size_t step = std::max<std::size_t>(1, plane.pixels.size() / 4000);  // a few thousand pixels decide it
  std::vector<double> us;
  std::vector<double> rs;
  for (std::size_t k = 0; k < plane.pixels.size(); k += step) {
    const Eigen::Vector3d x = cloud.points[static_cast<std::size_t>(plane.pixels[k])].cast<double>();
    us.push_back(u.dot(x - plane.centroid));
    rs.push_back(plane.distance(x));
  }
  std::vector<double> sorted = us;
  const auto lo = static_cast<long>(sorted.size() / 50), hi = static_cast<long>(sorted.size() - 1 - sorted.size() / 50);
  std::nth_element(sorted.begin(), sorted.begin() + lo, sorted.end());
  const double u_lo = sorted[static_cast<std::size_t>(lo)];
  std::nth_element(sorted.begin(), sorted.begin() + hi, sorted.end());
  const double u_hi = sorted[static_cast<std::size_t>(hi)];
  w.width_m = u_hi - u_lo;
  Eigen::MatrixXd m(static_cast<long>(us.size()), 3);
  Eigen::VectorXd r(static_cast<long>(us.size()));
  for (std::size_t k = 0; k < us.size(); ++k) {
    m.row(static_cast<long>(k)) << us[k] * us[k], us[k], 1.0;
    r(static_cast<long>(k)) = rs[k];
  }
  const Eigen::Vector3d q = m.colPivHouseholderQr().solve(r);
  w.sagitta_m = std::abs(q(0)) * (w.width_m / 2) * (w.width_m / 2);
  return w;
}

// How far and how much of `wall` lies behind `other` (beyond `tolerance`):
// at a room's corner each wall ends at the other; past it, `other` crosses
// `wall` (a pillar's facet in front of a wall, a wall seen through an opening).
struct Overshoot {
  double share = 0.0;
  double depth_m = 0.0;  // the 98th percentile of how far behind
};
Overshoot overshoot(const Cloud& cloud, const Plane& wall, const Plane& other, double tolerance) {
  Overshoot o;
  std::vector<double> behind;
  for (int px : wall.pixels) {
    const double d = other.distance(cloud.points[static_cast<std::size_t>(px)].cast<double>());
    if (d < -tolerance) behind.push_back(-d);
  }
  if (wall.pixels.empty() || behind.empty()) return o;
  o.share = static_cast<double>(behind.size()) / static_cast<double>(wall.pixels.size());
  const auto at = behind.begin() + static_cast<long>(behind.size() * 98 / 100);
  std::nth_element(behind.begin(), at, behind.end());
  o.depth_m = *at;
  return o;
}

}  // namespace

std::optional<WorldFrame> find_world_frame(const WpSet& set, const Cloud& cloud, const PerceptionConfig& config,
                                           std::vector<RejectedCorner>* rejected) {
  if (set.floor < 0) return std::nullopt;
  const auto& planes = set.planes;
  const Plane& floor = planes[static_cast<std::size_t>(set.floor)];
  const double sin_tolerance = std::sin(config.orthogonal_tolerance_deg * M_PI / 180.0);
  std::optional<WorldFrame> best;
  const double r2 = config.corner_radius_m * config.corner_radius_m;
  const std::vector<TiledPixels> tiles = tile_planes(cloud, planes);
  TiledPixels every_pixel;  // the whole cloud, tiled once, for the corner locale (Algorithm 6)
  bool every_pixel_tiled = false;
  std::vector<std::optional<WallShape>> shapes(planes.size());
  auto shape = [&](std::size_t i) -> const WallShape& {
    if (!shapes[i]) shapes[i] = wall_shape(cloud, planes[i], floor, config);
    return *shapes[i];
  };
  for (std::size_t a = 0; a < planes.size(); ++a)
    for (std::size_t b = a + 1; b < planes.size(); ++b) {
      if (static_cast<int>(a) == set.floor || static_cast<int>(b) == set.floor) continue;
      const Eigen::Vector3d& na = planes[a].normal;
      const Eigen::Vector3d& nb = planes[b].normal;
      // Algorithm 5 lines 2-3, tightened to a corner: walls upright and orthogonal.
      if (std::abs(na.dot(floor.normal)) > sin_tolerance || std::abs(nb.dot(floor.normal)) > sin_tolerance) continue;
      if (std::abs(na.dot(nb)) > sin_tolerance) continue;
      Eigen::Matrix3d abc;
      abc << na.transpose(), nb.transpose(), floor.normal.transpose();
      const Eigen::Vector3d corner = abc.colPivHouseholderQr().solve(Eigen::Vector3d(planes[a].offset_m, planes[b].offset_m, floor.offset_m));
      auto reject = [&](std::string reason) {
        if (rejected) rejected->push_back({static_cast<int>(a), static_cast<int>(b), corner, std::move(reason)});
      };
      // Two bounded room walls (issue 19): not furniture, not a facet of a
      // pillar or the side of a shelf.
      bool walls = true;
      for (std::size_t i : {a, b}) {
        const WallShape& w = shape(i);
        if (!w.room_wall) {
          reject(fmt::format("plane {} is not a room wall (it ends below {:.1f} m and below the top of the view)", i, config.min_wall_height_m));
        } else if (w.width_m < config.min_wall_width_m) {
          reject(fmt::format("plane {} is {:.2f} m wide along the floor, narrower than a room wall ({:.2f} m): a facet or a box face", i, w.width_m,
                             config.min_wall_width_m));
        } else if (w.sagitta_m > config.max_wall_sagitta_m) {
          reject(fmt::format("plane {} bows {:.3f} m across its {:.2f} m (more than {:.3f} m): a facet of a curved surface", i, w.sagitta_m, w.width_m,
                             config.max_wall_sagitta_m));
        } else {
          continue;
        }
        walls = false;
        break;
      }
      if (!walls) continue;
      // The planes meet within their extents: neither wall runs on past the
      // other (a T-junction), and each plane's own inliers reach the corner.
      bool meet = true;
      for (auto [i, j] : {std::pair{a, b}, std::pair{b, a}}) {
        const Overshoot o = overshoot(cloud, planes[i], planes[j], std::max(config.corner_overshoot_m, 3.0 * planes[j].rms_m));
        if (o.share > config.corner_overshoot_share) {
          reject(fmt::format("plane {} continues {:.2f} m past plane {} ({:.0f}% of its inliers): a T-junction, not a corner", i, o.depth_m, j,
                             100.0 * o.share));
          meet = false;
          break;
        }
      }
      if (!meet) continue;
      const std::size_t three_ids[3] = {a, b, static_cast<std::size_t>(set.floor)};
      for (int e = 0; e < 3 && meet; ++e) {
        const std::size_t k = three_ids[e];
        const Plane& q1 = planes[three_ids[(e + 1) % 3]];
        const Plane& q2 = planes[three_ids[(e + 2) % 3]];
        std::size_t own = 0;
        double gap1 = INFINITY, gap2 = INFINITY;  // how near the plane's own inliers come to the other two planes
        for_points_near(cloud, tiles[k], corner, r2, [&](const Eigen::Vector3d& x) {
          ++own;
          gap1 = std::min(gap1, std::abs(q1.distance(x)));
          gap2 = std::min(gap2, std::abs(q2.distance(x)));
        });
        const char* name = e == 2 ? "floor" : "wall";
        if (own < config.corner_min_inliers) {
          reject(fmt::format("the {} (plane {}) has {} inliers within {:.2f} m of the corner (fewer than {}): the planes do not meet there", name, k,
                             own, config.corner_radius_m, config.corner_min_inliers));
          meet = false;
        } else if (const double gap = std::max(gap1, gap2); gap > config.corner_reach_m) {
          reject(fmt::format("the {} (plane {}) stops {:.2f} m short of plane {} near the corner (more than {:.2f} m): the planes do not meet there",
                             name, k, gap, gap1 > gap2 ? three_ids[(e + 1) % 3] : three_ids[(e + 2) % 3], config.corner_reach_m));
          meet = false;
        }
      }
      if (!meet) continue;
      // Algorithm 6: the corner locale. Score = the share of the points inside
      // the sphere that lie on one of the three planes (by the plane equations,
      // so a subsampled segmentation scores the same), each plane present.
      const Plane* three[3] = {&planes[a], &planes[b], &floor};
      std::size_t inside = 0, on_planes = 0, counts[3] = {0, 0, 0};
      if (!every_pixel_tiled) {
        std::vector<int> all(cloud.points.size());
        for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
        every_pixel = tile_pixels(cloud, all);
        every_pixel_tiled = true;
      }
      for_points_near(cloud, every_pixel, corner, r2, [&](const Eigen::Vector3d& x) {
        ++inside;
        for (int k = 0; k < 3; ++k)
          if (std::abs(three[k]->distance(x)) < std::max(0.02, 3.0 * three[k]->rms_m)) {
            ++counts[k];
            ++on_planes;
            break;
          }
      });
      if (inside == 0) continue;
      const std::size_t least = std::min({counts[0], counts[1], counts[2]});
      if (least * 20 < inside) {  // each plane must reach the corner
        reject(fmt::format("one of the three planes holds {} of the {} points around the corner (fewer than 5%)", least, inside));
        continue;
      }
      const double score = static_cast<double>(on_planes) / static_cast<double>(inside);
      if (score < config.corner_min_score) {
        reject(fmt::format("corner locale score {:.2f} below {:.2f} (Algorithm 6)", score, config.corner_min_score));
        continue;
      }
      if (best && score <= best->score) {
        reject(fmt::format("a corner with a higher score ({:.2f} > {:.2f}) is in view", best->score, score));
        continue;
      }
      // A world frame is the inside of a room's corner: a box's or a pillar's
      // outer corner (convex) or one without evidence is not one.
      if (const auto kind = corner_kind(cloud, planes, tiles, static_cast<int>(a), static_cast<int>(b), set.floor, corner, config.corner_radius_m, config);
          kind != geom::CornerKind::Concave) {
        reject(fmt::format("the corner is {}, not concave (the inside of a room's corner)", corner_kind_name(kind)));
        continue;
      }
      // Algorithm 7: z along the floor normal; x, y from the walls so that
      // x × y = z (right-handed); then R_ortho = R (RᵀR)^-1/2 (Eq. 3.2).
      Eigen::Vector3d x = na, y = nb;
      if (x.cross(y).dot(floor.normal) < 0) std::swap(x, y);
      Eigen::Matrix3d r;
      r.col(0) = x;
      r.col(1) = y;
      r.col(2) = floor.normal;
      Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
      WorldFrame frame;
      frame.robot_T_world.linear() = svd.matrixU() * svd.matrixV().transpose();  // = R (RᵀR)^-1/2
      frame.robot_T_world.translation() = corner;
      frame.planes = {static_cast<int>(a), static_cast<int>(b), set.floor};
      frame.score = score;
      frame.uncertainty = {planes[a].rms_m, planes[b].rms_m, floor.rms_m};
      if (best && rejected)
        rejected->push_back({best->planes[0], best->planes[1], best->robot_T_world.translation(),
                             fmt::format("a corner with a higher score ({:.2f} > {:.2f}) is in view", score, best->score)});
      best = frame;
    }
  return best;
}

namespace {
std::string wp_string(std::initializer_list<lang::GroupKind> kinds, const std::string& order = "") {
  lang::WpExpr wp;
  for (auto k : kinds) {
    lang::WpGroup g;
    g.kind = k;
    if (k == lang::GroupKind::Cyclic) g.digits = order;
    wp.groups.push_back(g);
  }
  return lang::print(wp, lang::Spelling::Unicode);
}
std::string vec(const Eigen::Vector3d& v) { return fmt::format("({:.3f}, {:.3f}, {:.3f})", v.x(), v.y(), v.z()); }
}  // namespace

std::string describe(const WpSet& set) {
  using lang::GroupKind;
  std::string out;
  if (set.status != Status::Ok) out += fmt::format("status: {}{}\n", status_name(set.status), set.message.empty() ? "" : " — " + set.message);
  for (std::size_t i = 0; i < set.planes.size(); ++i) {
    const Plane& p = set.planes[i];
    out += fmt::format("plane {:2}  {}  normal {}  offset {:.3f} m  rms {:.4f} m  support {}  area {:.2f} m²{}\n", i,
                       wp_string({GroupKind::Identity, GroupKind::Translation2}), vec(p.normal), p.offset_m, p.rms_m, p.support, p.area_m2,
                       static_cast<int>(i) == set.floor ? "  (floor)" : "");
  }
  for (const auto& l : set.lines)
    out += fmt::format("line  {:2}x{:<2} {}  point {}  dir {}  ±{:.4f} m{}\n", l.plane_a, l.plane_b,
                       wp_string({GroupKind::Identity, GroupKind::Translation}), vec(l.point), vec(l.direction), l.uncertainty,
                       l.bounded ? fmt::format("  from {} to {} ({:.2f} m)", vec(l.start()), vec(l.end()), l.t_max - l.t_min) : "  unbounded");
  for (const auto& p : set.points)
    out += fmt::format("point {}x{}x{}  {}  at {}  ±{:.4f} m  {}\n", p.plane_a, p.plane_b, p.plane_c, wp_string({GroupKind::Identity}),
                       vec(p.position), p.uncertainty, corner_kind_name(p.corner));
  for (std::size_t i = 0; i < set.cylinders.size(); ++i) {
    const Cylinder& c = set.cylinders[i];
    out += fmt::format("cylinder {:2}  {}  radius {:.3f} m  axis {}  through {}  length {:.2f} m  rms {:.4f} m  support {}  area {:.2f} m²  {}\n", i,
                       wp_string({GroupKind::Rotation, GroupKind::Translation}), c.radius_m, vec(c.axis), vec(c.axis_point), c.length_m,
                       c.rms_m, c.support, c.area_m2, c.convex ? "convex" : "concave");
  }
  for (const auto& r : set.rejected_corners)
    out += fmt::format("corner candidate {}x{}x{} at {}: rejected: {}\n", r.plane_a, r.plane_b, set.floor, vec(r.position), r.reason);
  if (set.world_frame) {
    const auto& w = *set.world_frame;
    out += fmt::format("world frame  {}  origin {}  x {}  y {}  z {}  score {:.2f}  planes {},{},{}  uncertainty ({:.4f}, {:.4f}, {:.4f}) m\n",
                       wp_string({GroupKind::Identity, GroupKind::Translation2, GroupKind::Cyclic}, "3"), vec(w.robot_T_world.translation()),
                       vec(w.robot_T_world.linear().col(0)), vec(w.robot_T_world.linear().col(1)), vec(w.robot_T_world.linear().col(2)),
                       w.score, w.planes[0], w.planes[1], w.planes[2], w.uncertainty[0], w.uncertainty[1], w.uncertainty[2]);
  }
  return out;
}

}  // namespace wpca::perception
