// The organized segmenter: planes and cylinders from an organized cloud, in
// the manner of CAPE (Proença & Gao, "Fast cylinder and plane extraction from
// depth cameras for visual odometry", IROS 2018) and of the thesis's
// "pixel-based" segmenter (Tables 5.3-5.4):
//   1. each cell of cell_px x cell_px pixels gets its first and second moments
//      and a plane fit (NaN pixels skipped); a cell is planar when its RMS is
//      within a few sigmas of the depth noise at its range;
//   2. planar cells grow into smooth regions over neighbours whose normals
//      differ little and whose centroids join without a depth step;
//   3. a smooth region is one plane when its merged moments fit one within the
//      noise; else a cylinder when its normals share a perpendicular axis and
//      its points lie on a circle about it; else it is split by plane growing;
//   4. planes are merged (adjacent or not: one physical plane is one WP plane)
//      when the union of their moments is still one plane within the noise;
//   5. every pixel of a primitive's cells and their neighbours is assigned to
//      the nearest primitive within the depth-dependent tolerance, and the
//      final fits come from the moments accumulated there.
// No step refits a plane over its pixels more than once.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <deque>
#include <optional>

#include "wpca/perception/perception.hpp"

namespace wpca::perception {

namespace {

// First and second moments of a point set, accumulated in scalars that stay
// in registers (accumulating into Eigen members in memory stalls the loop).
struct Accumulator {
  double n = 0, x = 0, y = 0, z = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
  void add(double px, double py, double pz) {
    n += 1, x += px, y += py, z += pz;
    xx += px * px, xy += px * py, xz += px * pz, yy += py * py, yz += py * pz, zz += pz * pz;
  }
};

// Moments about a fixed origin (the cloud's viewpoint): sums stay small.
struct Moments {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  double count = 0;
  double noise_var_sum = 0;  // sum over the points of sigma(range)²: the variance a plane of them should show
  void add(const Accumulator& a) {
    sum += Eigen::Vector3d(a.x, a.y, a.z);
    Eigen::Matrix3d m;
    m << a.xx, a.xy, a.xz, a.xy, a.yy, a.yz, a.xz, a.yz, a.zz;
    outer += m;
    count += a.n;
  }
  void add(const Moments& m) {
    sum += m.sum, outer += m.outer, count += m.count, noise_var_sum += m.noise_var_sum;
  }
  [[nodiscard]] Eigen::Vector3d mean() const { return sum / count; }
  [[nodiscard]] double expected_sigma() const { return std::sqrt(noise_var_sum / count); }
};

struct Fit {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double offset = 0, rms = 0;
};

Fit fit(const Moments& m) {
  Fit f;
  f.mean = m.mean();
  const Eigen::Matrix3d cov = m.outer / m.count - f.mean * f.mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(cov);  // closed form for 3x3: thousands of cells per frame
  f.normal = eig.eigenvectors().col(0);
  f.offset = f.normal.dot(f.mean);
  f.rms = std::sqrt(std::max(0.0, eig.eigenvalues()(0)));
  return f;
}

struct Cell {
  Moments moments;      // about the viewpoint
  Fit plane;            // normal towards the viewpoint
  double range = 0;     // of the centroid from the viewpoint
  double sigma = 0;     // depth noise there
  bool fitted = false, planar = false;
  int smooth = 0;       // growth stamp (grow_smooth)
  int owner = -1;       // final primitive (planes first, then cylinders)
};

// A candidate primitive: its cells and merged moments.
struct Region {
  std::vector<int> cells;
  Moments moments;
  Fit plane;
  bool alive = true;
};

struct CylinderModel {
  Eigen::Vector3d axis, e1, e2;  // unit, e1 x e2 = axis
  Eigen::Vector2d centre;        // in (e1, e2), about the viewpoint
  double radius = 0;
};

class OrganizedSegmenter {
 public:
  OrganizedSegmenter(const Cloud& cloud, const OrganizedConfig& config)
      : cloud_(cloud), config_(config), cs_(std::max(2, config.cell_px)), cw_(cloud.width / cs_), ch_(cloud.height / cs_) {}

  OrganizedResult run() {
    if (cw_ <= 0 || ch_ <= 0 || cloud_.points.size() != static_cast<std::size_t>(cloud_.width) * static_cast<std::size_t>(cloud_.height))
      return {};
    fit_cells();
    std::vector<int> all(static_cast<std::size_t>(cw_ * ch_));
    for (int c = 0; c < cw_ * ch_; ++c) all[static_cast<std::size_t>(c)] = c;
    std::vector<Region> planes;
    for (Region& region : grow_smooth(all)) classify(region, planes, 0);
    merge_planes(planes);
    absorb_facets(planes);
    return assign_pixels(planes);
  }

 private:
  void fit_cells() {
    cells_.assign(static_cast<std::size_t>(cw_ * ch_), Cell{});
    const auto min_valid = static_cast<double>(config_.min_cell_valid * cs_ * cs_);
    const float vx = cloud_.viewpoint.x(), vy = cloud_.viewpoint.y(), vz = cloud_.viewpoint.z();
    for (int cy = 0; cy < ch_; ++cy)
      for (int cx = 0; cx < cw_; ++cx) {
        Cell& cell = cells_[static_cast<std::size_t>(cy * cw_ + cx)];
        Accumulator acc;
        for (int v = cy * cs_; v < (cy + 1) * cs_; ++v) {
          const Eigen::Vector3f* row = cloud_.points.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(cloud_.width);
          for (int u = cx * cs_; u < (cx + 1) * cs_; ++u) {
            const Eigen::Vector3f& p = row[u];
            if (std::isfinite(p.z())) acc.add(p.x() - vx, p.y() - vy, p.z() - vz);  // NaN pixels are skipped, not fatal
          }
        }
        if (acc.n == 0) continue;
        cell.moments.add(acc);
        cell.range = cell.moments.mean().norm();
        if (acc.n < min_valid) continue;
        cell.plane = fit(cell.moments);
        if (cell.plane.normal.dot(-cell.plane.mean) < 0) {  // towards the viewpoint (the origin of these moments)
          cell.plane.normal = -cell.plane.normal;
          cell.plane.offset = -cell.plane.offset;
        }
        cell.fitted = true;
      }
    // This frame's noise: b from the median cell (most cells are flat).
    std::vector<double> b;
    for (const Cell& c : cells_)
      if (c.fitted && c.range > 0.3) b.push_back(std::max(0.0, c.plane.rms - config_.noise_sigma0_m) / (c.range * c.range));
    noise_b_ = config_.noise_quadratic_max;
    if (!b.empty()) {
      std::nth_element(b.begin(), b.begin() + static_cast<long>(b.size() / 2), b.end());
      noise_b_ = std::clamp(b[b.size() / 2], config_.noise_quadratic_min, config_.noise_quadratic_max);
    }
    for (Cell& cell : cells_) {
      if (cell.moments.count == 0) continue;
      cell.sigma = sigma_m(cell.range);
      cell.moments.noise_var_sum = cell.sigma * cell.sigma * cell.moments.count;
      cell.planar = cell.fitted && cell.plane.rms <= config_.cell_sigmas * cell.sigma;
    }
  }

  [[nodiscard]] double sigma_m(double range_m) const { return config_.noise_sigma0_m + noise_b_ * range_m * range_m; }

  // Cells of one smooth surface: seeds flattest first (relative to their
  // noise), grown over 4-neighbours whose normals differ by less than the
  // smooth angle and whose centroids meet without a step along the mean
  // normal. Only `cells` take part (each planar cell once).
  std::vector<Region> grow_smooth(const std::vector<int>& cells) {
    const int open = ++stamp_;  // cells of this growth not yet in a region
    std::vector<int> order;
    for (int c : cells)
      if (cells_[static_cast<std::size_t>(c)].planar) {
        cells_[static_cast<std::size_t>(c)].smooth = open;
        order.push_back(c);
      }
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return flatness(a) < flatness(b); });
    const int taken = ++stamp_;
    const double cos_smooth = std::cos(config_.smooth_angle_deg * M_PI / 180.0);
    std::vector<Region> regions;
    for (int seed : order) {
      if (cells_[static_cast<std::size_t>(seed)].smooth != open) continue;
      Region region;
      std::deque<int> queue{seed};
      cells_[static_cast<std::size_t>(seed)].smooth = taken;
      while (!queue.empty()) {
        const int a = queue.front();
        queue.pop_front();
        region.cells.push_back(a);
        region.moments.add(cells_[static_cast<std::size_t>(a)].moments);
        const Cell& ca = cells_[static_cast<std::size_t>(a)];
        const int x = a % cw_, y = a / cw_;
        const std::array<std::array<int, 2>, 4> neighbours{{{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}}};
        for (const auto& [nx, ny] : neighbours) {
          if (nx < 0 || ny < 0 || nx >= cw_ || ny >= ch_) continue;
          const int b = ny * cw_ + nx;
          Cell& cb = cells_[static_cast<std::size_t>(b)];
          if (cb.smooth != open) continue;
          const double cos_ab = ca.plane.normal.dot(cb.plane.normal);
          if (cos_ab < cos_smooth) continue;
          // A chord of a smooth surface is perpendicular to the mean normal of its ends; a step is not.
          const Eigen::Vector3d mean_normal = (ca.plane.normal + cb.plane.normal).normalized();
          const double step = std::abs(mean_normal.dot(cb.plane.mean - ca.plane.mean));
          if (step > 4.0 * std::max(ca.sigma, cb.sigma)) continue;
          cb.smooth = taken;
          queue.push_back(b);
        }
      }
      regions.push_back(std::move(region));
    }
    return regions;
  }

  [[nodiscard]] double flatness(int c) const {
    const Cell& k = cells_[static_cast<std::size_t>(c)];
    return k.plane.rms / k.sigma;
  }

  [[nodiscard]] bool is_one_plane(const Moments& m, const Fit& f) const {
    return f.rms <= std::max(config_.region_sigmas * m.expected_sigma(), config_.region_rms_floor_m);
  }

  // A smooth region is one plane, or one cylinder; else its largest planar
  // part (a tunnel's floor, one of two walls meeting at an obtuse angle) is
  // a plane and the rest is regrown and classified again; a region without
  // a dominant part is split into its planar parts.
  void classify(Region& region, std::vector<Region>& planes, int depth) {
    if (region.moments.count < static_cast<double>(config_.min_support) / 4) return;  // too small to be anything
    region.plane = fit(region.moments);
    if (is_one_plane(region.moments, region.plane)) {
      planes.push_back(std::move(region));
      return;
    }
    if (config_.cylinders && region.cells.size() >= 6) {
      if (auto model = fit_cylinder(region)) {
        cylinders_.push_back({std::move(region), *model});
        return;
      }
    }
    std::vector<Region> parts = planar_parts(region);
    std::stable_sort(parts.begin(), parts.end(), [](const Region& a, const Region& b) { return a.moments.count > b.moments.count; });
    if (depth < 3 && !parts.empty() && parts.front().moments.count >= 0.25 * region.moments.count) {
      std::vector<char> in_part(cells_.size(), 0);
      for (int c : parts.front().cells) in_part[static_cast<std::size_t>(c)] = 1;
      std::vector<int> rest;
      for (int c : region.cells)
        if (!in_part[static_cast<std::size_t>(c)]) rest.push_back(c);
      planes.push_back(std::move(parts.front()));
      for (Region& sub : grow_smooth(rest)) classify(sub, planes, depth + 1);
      return;
    }
    for (Region& part : parts) planes.push_back(std::move(part));
  }

  // Plane growing inside a smooth region that is neither a plane nor a
  // cylinder (two walls meeting at an obtuse angle, a bent surface): each
  // part keeps cells within the noise of its plane.
  std::vector<Region> planar_parts(const Region& region) {
    std::vector<Region> planes;
    std::vector<int> order = region.cells;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return flatness(a) < flatness(b); });
    const int mark = region_mark_++;
    for (int c : region.cells) cells_[static_cast<std::size_t>(c)].owner = -2 - mark;  // member of this region, free
    const double cos_merge = std::cos(config_.merge_angle_deg * M_PI / 180.0);
    for (int seed : order) {
      if (cells_[static_cast<std::size_t>(seed)].owner != -2 - mark) continue;
      Region part;
      part.moments = cells_[static_cast<std::size_t>(seed)].moments;
      part.plane = cells_[static_cast<std::size_t>(seed)].plane;
      double fitted_count = part.moments.count;
      std::deque<int> queue{seed};
      cells_[static_cast<std::size_t>(seed)].owner = -1;
      part.cells.push_back(seed);
      while (!queue.empty()) {
        const int a = queue.front();
        queue.pop_front();
        const int x = a % cw_, y = a / cw_;
        const std::array<std::array<int, 2>, 4> neighbours{{{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}}};
        for (const auto& [nx, ny] : neighbours) {
          if (nx < 0 || ny < 0 || nx >= cw_ || ny >= ch_) continue;
          const int b = ny * cw_ + nx;
          Cell& cb = cells_[static_cast<std::size_t>(b)];
          if (cb.owner != -2 - mark) continue;
          if (std::abs(cb.plane.normal.dot(part.plane.normal)) < cos_merge) continue;
          if (std::abs(part.plane.normal.dot(cb.plane.mean) - part.plane.offset) > config_.region_sigmas * cb.sigma) continue;
          cb.owner = -1;
          part.cells.push_back(b);
          part.moments.add(cb.moments);
          queue.push_back(b);
          if (part.moments.count > 1.5 * fitted_count) {  // the plane follows the part as it grows
            const Eigen::Vector3d keep = part.plane.normal;
            part.plane = fit(part.moments);
            if (part.plane.normal.dot(keep) < 0) part.plane.normal = -part.plane.normal, part.plane.offset = -part.plane.offset;
            fitted_count = part.moments.count;
          }
        }
      }
      if (part.moments.count < static_cast<double>(config_.min_support) / 4) continue;
      part.plane = fit(part.moments);
      if (is_one_plane(part.moments, part.plane)) planes.push_back(std::move(part));
    }
    for (int c : region.cells)
      if (cells_[static_cast<std::size_t>(c)].owner == -2 - mark) cells_[static_cast<std::size_t>(c)].owner = -1;
    return planes;
  }

  // The axis is the direction every cell normal is perpendicular to (the
  // least eigenvector of their scatter); the circle is fitted (Kåsa's
  // algebraic fit) to the region's points projected along the axis.
  std::optional<CylinderModel> fit_cylinder(const Region& region) const {
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (int c : region.cells) {
      const Cell& k = cells_[static_cast<std::size_t>(c)];
      scatter += k.moments.count * k.plane.normal * k.plane.normal.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(scatter);
    const Eigen::Vector3d lambda = eig.eigenvalues();
    const double total = lambda.sum();
    if (!(total > 0) || lambda(0) / total > config_.max_axis_spread || lambda(1) / total < 0.005) return std::nullopt;
    CylinderModel model;
    model.axis = eig.eigenvectors().col(0).normalized();
    model.e1 = eig.eigenvectors().col(2).normalized();
    model.e2 = model.axis.cross(model.e1);
    // Kåsa on the points (about the region's mean for conditioning): x² + y² + D x + E y + F = 0.
    const Eigen::Vector3d mean = region.moments.mean();
    const Eigen::Vector2d origin(mean.dot(model.e1), mean.dot(model.e2));
    Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    const Eigen::Vector3f view = cloud_.viewpoint;
    for (int c : region.cells) {
      const int x = c % cw_, y = c / cw_;
      for (int v = y * cs_; v < (y + 1) * cs_; ++v)
        for (int u = x * cs_; u < (x + 1) * cs_; ++u) {
          const Eigen::Vector3f& p = cloud_.points[static_cast<std::size_t>(v * cloud_.width + u)];
          if (!std::isfinite(p.z())) continue;
          const Eigen::Vector3d q = (p - view).cast<double>();
          const double px = q.dot(model.e1) - origin.x(), py = q.dot(model.e2) - origin.y();
          const Eigen::Vector3d row(px, py, 1.0);
          a += row * row.transpose();
          b -= (px * px + py * py) * row;
        }
    }
    const Eigen::Vector3d def = a.ldlt().solve(b);
    const Eigen::Vector2d centre(-def(0) / 2, -def(1) / 2);
    const double r2 = centre.squaredNorm() - def(2);
    if (!(r2 > 0) || !def.allFinite()) return std::nullopt;
    model.radius = std::sqrt(r2);
    model.centre = centre + origin;
    if (model.radius < config_.min_radius_m || model.radius > config_.max_radius_m) return std::nullopt;
    // Every cell on the circle within its noise.
    double residual_sq = 0;
    for (int c : region.cells) {
      const Cell& k = cells_[static_cast<std::size_t>(c)];
      const Eigen::Vector2d q(k.plane.mean.dot(model.e1), k.plane.mean.dot(model.e2));
      const double residual = (q - model.centre).norm() - model.radius;
      residual_sq += k.moments.count * residual * residual;
    }
    // Real curved walls are not perfect cylinders (a tunnel's tiles, a slight
    // cone): they may stray by a share of the radius, never more than 2 cm.
    const double rms = std::sqrt(residual_sq / region.moments.count);
    const double shape_slack = std::min(config_.cylinder_radius_share * model.radius, config_.cylinder_rms_max_m);
    if (rms > std::max(config_.region_sigmas * region.moments.expected_sigma(), shape_slack)) return std::nullopt;
    return model;
  }

  // Greedy merging: the pair whose union is the best plane goes first; a
  // pair merges when the union is one plane within the noise and each part's
  // centroid lies on the union's plane within its own noise.
  void merge_planes(std::vector<Region>& planes) const {
    const double cos_merge = std::cos(config_.merge_angle_deg * M_PI / 180.0);
    auto union_score = [&](const Region& a, const Region& b) -> double {
      if (std::abs(a.plane.normal.dot(b.plane.normal)) < cos_merge) return INFINITY;
      // Cheap prefilter: each centroid near the other's plane.
      // Real depth bends surfaces by about a percent of the range towards the
      // image's edges (uncalibrated Kinect v1): parts of one floor disagree so.
      const double ta = std::max({config_.region_sigmas * a.moments.expected_sigma(), config_.region_rms_floor_m, config_.merge_range_share * a.plane.mean.norm()});
      const double tb = std::max({config_.region_sigmas * b.moments.expected_sigma(), config_.region_rms_floor_m, config_.merge_range_share * b.plane.mean.norm()});
      if (std::abs(a.plane.normal.dot(b.plane.mean) - a.plane.offset) > 3 * tb + ta) return INFINITY;
      if (std::abs(b.plane.normal.dot(a.plane.mean) - b.plane.offset) > 3 * ta + tb) return INFINITY;
      Moments u = a.moments;
      u.add(b.moments);
      const Fit f = fit(u);
      const double limit = std::max({config_.region_sigmas * u.expected_sigma(), config_.region_rms_floor_m,
                                     0.5 * config_.merge_range_share * f.mean.norm()});
      if (f.rms > limit) return INFINITY;
      if (std::abs(f.normal.dot(a.plane.mean) - f.offset) > ta || std::abs(f.normal.dot(b.plane.mean) - f.offset) > tb) return INFINITY;
      return f.rms / limit;
    };
    // Region adjacency: cells of the two within kReach cells of each other
    // (edges leave a seam of non-planar cells between the parts of a surface).
    // Neighbours merge first; then parts apart (a floor seen on both sides of
    // a desk is one infinite plane [R×R], as one WP plane).
    constexpr int kReach = 2;
    const std::size_t n = planes.size();
    std::vector<int> label(cells_.size(), -1);
    for (std::size_t r = 0; r < n; ++r)
      for (int c : planes[r].cells) label[static_cast<std::size_t>(c)] = static_cast<int>(r);
    std::vector<char> adjacent(n * n, 0);
    for (int c = 0; c < cw_ * ch_; ++c) {
      const int a = label[static_cast<std::size_t>(c)];
      if (a < 0) continue;
      const int x = c % cw_, y = c / cw_;
      for (int dy = -kReach; dy <= kReach; ++dy)
        for (int dx = -kReach; dx <= kReach; ++dx) {
          if (x + dx < 0 || y + dy < 0 || x + dx >= cw_ || y + dy >= ch_) continue;
          const int b = label[static_cast<std::size_t>((y + dy) * cw_ + x + dx)];
          if (b >= 0 && b != a) adjacent[static_cast<std::size_t>(a) * n + static_cast<std::size_t>(b)] = 1;
        }
    }
    // Pair scores, computed when first needed (neighbours first: most pairs
    // are never looked at) and again only for a merged pair's survivor.
    std::vector<double> score(n * n, NAN);
    auto pair_score = [&](std::size_t i, std::size_t j) {
      double& s = score[i * n + j];
      if (std::isnan(s)) s = union_score(planes[i], planes[j]);
      return s;
    };
    const auto large = static_cast<double>(4 * config_.min_support);
    bool neighbours_only = true;
    while (true) {
      double best = INFINITY;
      std::size_t bi = 0, bj = 0;
      for (std::size_t i = 0; i < n; ++i) {
        if (!planes[i].alive) continue;
        for (std::size_t j = i + 1; j < n; ++j) {
          if (!planes[j].alive) continue;
          // Apart, one of the two must be a large part (small parts apart are clutter).
          if (neighbours_only ? !adjacent[i * n + j] : std::max(planes[i].moments.count, planes[j].moments.count) < large) continue;
          const double sc = pair_score(i, j);
          if (sc < best) best = sc, bi = i, bj = j;
        }
      }
      if (!std::isfinite(best)) {
        if (!neighbours_only) break;
        neighbours_only = false;
        continue;
      }
      Region& a = planes[bi];
      Region& b = planes[bj];
      const Eigen::Vector3d keep = a.plane.normal;
      a.moments.add(b.moments);
      a.cells.insert(a.cells.end(), b.cells.begin(), b.cells.end());
      a.plane = fit(a.moments);
      if (a.plane.normal.dot(keep) < 0) a.plane.normal = -a.plane.normal, a.plane.offset = -a.plane.offset;
      b.alive = false;
      for (std::size_t k = 0; k < n; ++k) {  // the union touches what either touched
        if (adjacent[bj * n + k] || adjacent[k * n + bj]) adjacent[bi * n + k] = adjacent[k * n + bi] = 1;
        if (k != bi) score[std::min(bi, k) * n + std::max(bi, k)] = NAN;
      }
    }
    std::erase_if(planes, [](const Region& r) { return !r.alive; });
  }

  // A plane whose cells all lie on a cylinder (within its fit's slack) with
  // normals across its axis is a facet of it: a curved wall is one cylinder.
  void absorb_facets(std::vector<Region>& planes) {
    for (auto& entry : cylinders_) {
      Region& cylinder = entry.first;  // named, not a structured binding: the lambda below captures them
      const CylinderModel& model = entry.second;
      const double slack = std::max(std::min(config_.cylinder_radius_share * model.radius, config_.cylinder_rms_max_m),
                                    config_.region_sigmas * cylinder.moments.expected_sigma());
      std::erase_if(planes, [&](const Region& plane) {
        if (std::abs(plane.plane.normal.dot(model.axis)) > std::sin(2 * config_.smooth_angle_deg * M_PI / 180.0)) return false;
        for (int c : plane.cells) {
          const Cell& k = cells_[static_cast<std::size_t>(c)];
          const Eigen::Vector2d q(k.plane.mean.dot(model.e1), k.plane.mean.dot(model.e2));
          if (std::abs((q - model.centre).norm() - model.radius) > 3 * slack) return false;
        }
        cylinder.cells.insert(cylinder.cells.end(), plane.cells.begin(), plane.cells.end());
        cylinder.moments.add(plane.moments);
        return true;
      });
    }
  }

  // Pixels to primitives, and the final fits from what was assigned.
  OrganizedResult assign_pixels(const std::vector<Region>& planes) {
    const std::size_t n_planes = planes.size();
    const std::size_t n_all = n_planes + cylinders_.size();
    for (Cell& c : cells_) c.owner = -1;
    for (std::size_t r = 0; r < n_planes; ++r)
      for (int c : planes[r].cells) cells_[static_cast<std::size_t>(c)].owner = static_cast<int>(r);
    for (std::size_t k = 0; k < cylinders_.size(); ++k)
      for (int c : cylinders_[k].first.cells) cells_[static_cast<std::size_t>(c)].owner = static_cast<int>(n_planes + k);

    // Plane and cylinder parameters in float, about the viewpoint.
    struct PlaneF {
      Eigen::Vector3f n;
      float d;
    };
    struct CylF {
      Eigen::Vector3f e1, e2;
      float cx, cy, r;
    };
    std::vector<PlaneF> pf;
    for (const Region& r : planes) pf.push_back({r.plane.normal.cast<float>(), static_cast<float>(r.plane.offset)});
    std::vector<CylF> cf;
    for (const auto& [region, m] : cylinders_)
      cf.push_back({m.e1.cast<float>(), m.e2.cast<float>(), static_cast<float>(m.centre.x()), static_cast<float>(m.centre.y()),
                    static_cast<float>(m.radius)});
    std::vector<std::vector<int>> pixels(n_all);
    std::vector<Accumulator> acc(n_all);  // planes: moments about the viewpoint
    std::vector<double> radial_sq(n_all, 0.0);
    const Eigen::Vector3f view = cloud_.viewpoint;
    for (int cy = 0; cy < ch_; ++cy)
      for (int cx = 0; cx < cw_; ++cx) {
        const Cell& cell = cells_[static_cast<std::size_t>(cy * cw_ + cx)];
        if (cell.moments.count == 0) continue;
        std::array<int, 9> candidates{};
        int nc = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int x = cx + dx, y = cy + dy;
            if (x < 0 || y < 0 || x >= cw_ || y >= ch_) continue;
            const int o = cells_[static_cast<std::size_t>(y * cw_ + x)].owner;
            if (o >= 0 && std::find(candidates.begin(), candidates.begin() + nc, o) == candidates.begin() + nc) candidates[static_cast<std::size_t>(nc++)] = o;
          }
        if (nc == 0) continue;
        const auto tol = static_cast<float>(std::max(config_.pixel_sigmas * cell.sigma, config_.pixel_tolerance_floor_m));
        if (nc == 1 && static_cast<std::size_t>(candidates[0]) < n_planes) {  // inside one plane: the common case, kept tight
          const auto o = static_cast<std::size_t>(candidates[0]);
          const PlaneF& q = pf[o];
          Accumulator a = acc[o];
          std::vector<int>& out = pixels[o];
          for (int v = cy * cs_; v < (cy + 1) * cs_; ++v) {
            const auto row = static_cast<std::size_t>(v) * static_cast<std::size_t>(cloud_.width);
            for (int u = cx * cs_; u < (cx + 1) * cs_; ++u) {
              const Eigen::Vector3f p = cloud_.points[row + static_cast<std::size_t>(u)] - view;
              if (!(std::abs(q.n.dot(p) - q.d) < tol)) continue;  // NaN fails too
              out.push_back(static_cast<int>(row) + u);
              a.add(p.x(), p.y(), p.z());
            }
          }
          acc[o] = a;
          continue;
        }
        for (int v = cy * cs_; v < (cy + 1) * cs_; ++v)
          for (int u = cx * cs_; u < (cx + 1) * cs_; ++u) {
            const auto i = static_cast<std::size_t>(v * cloud_.width + u);
            const Eigen::Vector3f& raw = cloud_.points[i];
            if (!std::isfinite(raw.z())) continue;
            const Eigen::Vector3f p = raw - view;
            int best = -1;
            float best_distance = tol;
            for (int k = 0; k < nc; ++k) {
              const int o = candidates[static_cast<std::size_t>(k)];
              float distance;
              if (static_cast<std::size_t>(o) < n_planes) {
                const PlaneF& q = pf[static_cast<std::size_t>(o)];
                distance = std::abs(q.n.dot(p) - q.d);
              } else {
                const CylF& q = cf[static_cast<std::size_t>(o) - n_planes];
                const float a = q.e1.dot(p) - q.cx, b = q.e2.dot(p) - q.cy;
                distance = std::abs(std::sqrt(a * a + b * b) - q.r);
              }
              if (distance < best_distance) best_distance = distance, best = o;
            }
            if (best < 0) continue;
            pixels[static_cast<std::size_t>(best)].push_back(static_cast<int>(i));
            if (static_cast<std::size_t>(best) < n_planes)
              acc[static_cast<std::size_t>(best)].add(p.x(), p.y(), p.z());
            else
              radial_sq[static_cast<std::size_t>(best)] += static_cast<double>(best_distance) * best_distance;
          }
      }

    OrganizedResult result;
    result.noise_quadratic_per_m = noise_b_;
    result.noise_sigma0_m = config_.noise_sigma0_m;
    const Eigen::Vector3d view_d = view.cast<double>();
    for (std::size_t r = 0; r < n_planes; ++r) {
      if (pixels[r].size() < config_.min_support) continue;
      const Accumulator& a = acc[r];
      const Eigen::Vector3d mean_local = Eigen::Vector3d(a.x, a.y, a.z) / a.n;
      Eigen::Matrix3d outer;
      outer << a.xx, a.xy, a.xz, a.xy, a.yy, a.yz, a.xz, a.yz, a.zz;
      const Eigen::Matrix3d scatter = outer - a.n * mean_local * mean_local.transpose();
      result.planes.push_back(fit_plane(cloud_, std::move(pixels[r]), view_d + mean_local, scatter));
    }
    for (std::size_t k = 0; k < cylinders_.size(); ++k) {
      const std::size_t o = n_planes + k;
      if (pixels[o].size() < config_.min_support) continue;
      result.cylinders.push_back(make_cylinder(cylinders_[k].second, std::move(pixels[o]), radial_sq[o]));
    }
    auto by_support = [](const auto& a, const auto& b) { return a.support > b.support; };
    std::stable_sort(result.planes.begin(), result.planes.end(), by_support);
    std::stable_sort(result.cylinders.begin(), result.cylinders.end(), by_support);
    return result;
  }

  Cylinder make_cylinder(const CylinderModel& m, std::vector<int> pixels, double radial_sq) const {
    Cylinder c;
    c.support = pixels.size();
    c.rms_m = std::sqrt(radial_sq / static_cast<double>(pixels.size()));
    c.radius_m = m.radius;
    c.axis = m.axis;
    // Extent along the axis and around it (2nd-98th percentiles of a sample).
    const Eigen::Vector3d view = cloud_.viewpoint.cast<double>();
    std::vector<double> along, around;
    const std::size_t stride = std::max<std::size_t>(1, pixels.size() / 4000);
    const Eigen::Vector2d view_2d = -m.centre;  // the viewpoint is the origin of the model's coordinates
    const double view_angle = std::atan2(view_2d.y(), view_2d.x());
    for (std::size_t k = 0; k < pixels.size(); k += stride) {
      const Eigen::Vector3d p = cloud_.points[static_cast<std::size_t>(pixels[k])].cast<double>() - view;
      along.push_back(p.dot(m.axis));
      const Eigen::Vector2d q = Eigen::Vector2d(p.dot(m.e1), p.dot(m.e2)) - m.centre;
      around.push_back(std::remainder(std::atan2(q.y(), q.x()) - view_angle, 2 * M_PI));  // about the side facing the camera
    }
    auto spread = [](std::vector<double>& x, double& lo, double& hi) {
      const std::size_t a = x.size() / 50, b = x.size() - 1 - x.size() / 50;
      std::nth_element(x.begin(), x.begin() + static_cast<long>(a), x.end());
      lo = x[a];
      std::nth_element(x.begin(), x.begin() + static_cast<long>(b), x.end());
      hi = x[b];
    };
    double t0, t1, a0, a1;
    spread(along, t0, t1);
    spread(around, a0, a1);
    c.length_m = (t1 - t0) / 0.96;
    c.area_m2 = c.length_m * m.radius * (a1 - a0) / 0.96;
    c.axis_point = view + m.centre.x() * m.e1 + m.centre.y() * m.e2 + 0.5 * (t0 + t1) * m.axis;
    c.convex = view_2d.norm() > m.radius;  // the camera outside the circle: a pillar, not a tunnel
    c.pixels = std::move(pixels);
    return c;
  }

  const Cloud& cloud_;
  const OrganizedConfig& config_;
  const int cs_, cw_, ch_;
  std::vector<Cell> cells_;
  std::vector<std::pair<Region, CylinderModel>> cylinders_;
  int region_mark_ = 0;
  int stamp_ = 0;
  double noise_b_ = 0;
};

}  // namespace

OrganizedResult organized_segment(const Cloud& cloud, const OrganizedConfig& config) { return OrganizedSegmenter(cloud, config).run(); }

std::vector<Plane> organized_planes(const Cloud& cloud, const OrganizedConfig& config) { return organized_segment(cloud, config).planes; }

}  // namespace wpca::perception
