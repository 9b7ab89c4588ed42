// The pixel-based segmenter (thesis Tables 5.3-5.4, "pixel-based"): plane
// fits on image cells that skip NaN pixels, region growing over neighbouring
// cells, a refit, and pixel-level inlier assignment around each region.
#include <Eigen/Eigenvalues>
#include <deque>

#include "wpca/perception/perception.hpp"

namespace wpca::perception {

std::vector<Plane> merge_duplicates(const Cloud& cloud, std::vector<Plane> planes, double angle_deg, double offset_m);

namespace {

// First and second moments of a point set, accumulated in scalars that stay
// in registers (accumulating into Eigen members in memory stalls the loop).
struct Accumulator {
  double n = 0, x = 0, y = 0, z = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
  void add(double px, double py, double pz) {
    n += 1, x += px, y += py, z += pz;
    xx += px * px, xy += px * py, xz += px * pz, yy += py * py, yz += py * pz, zz += pz * pz;
  }
  [[nodiscard]] Eigen::Vector3d sum() const { return {x, y, z}; }
  [[nodiscard]] Eigen::Matrix3d outer() const {
    Eigen::Matrix3d m;
    m << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    return m;
  }
};

struct Moments {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  double count = 0;
  void add(const Eigen::Vector3d& p) {
    sum += p;
    outer += p * p.transpose();
    count += 1;
  }
  void add(const Accumulator& a) {
    sum += a.sum();
    outer += a.outer();
    count += a.n;
  }
  void add(const Moments& m) {
    sum += m.sum;
    outer += m.outer;
    count += m.count;
  }
  // Normal, offset and RMS of the best plane.
  void fit(Eigen::Vector3d& normal, double& offset, double& rms) const {
    const Eigen::Vector3d mean = sum / count;
    const Eigen::Matrix3d cov = outer / count - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(cov);  // closed form for 3x3: thousands of cells per frame
    normal = eig.eigenvectors().col(0);
    offset = normal.dot(mean);
    rms = std::sqrt(std::max(0.0, eig.eigenvalues()(0)));
  }
};

struct Cell {
  bool planar = false;
  Moments moments;
  Eigen::Vector3d normal, centroid;
  double offset = 0, depth = 0;
  int region = -1;
};

}  // namespace

std::vector<Plane> organized_planes(const Cloud& cloud, const OrganizedConfig& config) {
  const int cs = std::max(2, config.cell_px);
  const int cw = cloud.width / cs, ch = cloud.height / cs;
  std::vector<Cell> cells(static_cast<std::size_t>(cw * ch));
  const Eigen::Vector3d view = cloud.viewpoint.cast<double>();
  for (int cy = 0; cy < ch; ++cy)
    for (int cx = 0; cx < cw; ++cx) {
      Cell& cell = cells[static_cast<std::size_t>(cy * cw + cx)];
      Accumulator acc;
      for (int v = cy * cs; v < (cy + 1) * cs; ++v)
        for (int u = cx * cs; u < (cx + 1) * cs; ++u) {
          const auto& p = cloud.points[static_cast<std::size_t>(v * cloud.width + u)];
          if (std::isfinite(p.z())) acc.add(p.x(), p.y(), p.z());  // NaN pixels are skipped, not fatal
        }
      cell.moments.add(acc);
      if (cell.moments.count > 0) {
        cell.centroid = cell.moments.sum / cell.moments.count;
        cell.depth = (cell.centroid - view).norm();
      }
      if (cell.moments.count < config.min_cell_points) continue;
      double rms;
      cell.moments.fit(cell.normal, cell.offset, rms);
      // Kinect noise grows with depth (about z^2): so does the tolerance.
      cell.planar = rms < config.max_cell_rms_m * (0.3 + 0.25 * cell.depth * cell.depth);
    }
  const double cos_merge = std::cos(config.merge_angle_deg * M_PI / 180.0);
  std::vector<Moments> regions;
  std::vector<std::vector<int>> region_cells;
  // Seeds in order of flatness-independent raster order: deterministic.
  for (int seed = 0; seed < cw * ch; ++seed) {
    if (!cells[static_cast<std::size_t>(seed)].planar || cells[static_cast<std::size_t>(seed)].region >= 0) continue;
    const int id = static_cast<int>(regions.size());
    Moments m = cells[static_cast<std::size_t>(seed)].moments;
    Eigen::Vector3d n = cells[static_cast<std::size_t>(seed)].normal;
    double d = cells[static_cast<std::size_t>(seed)].offset, rms = 0;
    std::vector<int> members{seed};
    std::deque<int> queue{seed};
    cells[static_cast<std::size_t>(seed)].region = id;
    while (!queue.empty()) {
      const int c = queue.front();
      queue.pop_front();
      const int x = c % cw, y = c / cw;
      const int neighbours[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
      for (const auto& nb : neighbours) {
        if (nb[0] < 0 || nb[1] < 0 || nb[0] >= cw || nb[1] >= ch) continue;
        const int k = nb[1] * cw + nb[0];
        Cell& cell = cells[static_cast<std::size_t>(k)];
        if (!cell.planar || cell.region >= 0) continue;
        if (std::abs(cell.normal.dot(n)) < cos_merge) continue;
        const double slack = config.merge_distance_m * (0.5 + 0.25 * cell.depth * cell.depth);
        if (std::abs(n.dot(cell.centroid) - d) > slack) continue;
        cell.region = id;
        m.add(cell.moments);
        members.push_back(k);
        queue.push_back(k);
        if (members.size() % 8 == 0) m.fit(n, d, rms);  // follow the region as it grows
      }
    }
    regions.push_back(m);
    region_cells.push_back(std::move(members));
  }

  // Regions too small to be planes release their cells, so that the pixel
  // assignment below can give them to a large plane they lie on.
  const double min_region = static_cast<double>(config.min_support) * 0.5;
  for (auto& cell : cells)
    if (cell.region >= 0 && regions[static_cast<std::size_t>(cell.region)].count < min_region) cell.region = -1;

  // Pixel-level assignment: every valid pixel in a region's cells or within
  // two cells of them that lies on the region's plane (the cells' borders,
  // noisy far cells and the non-planar cells along occlusions).
  constexpr int kReach = 2;
  std::vector<int> owner(cloud.points.size(), -1);
  std::vector<Plane> planes;
  for (std::size_t r = 0; r < regions.size(); ++r) {
    if (regions[r].count < min_region) continue;
    Eigen::Vector3d n;
    double d, rms;
    regions[r].fit(n, d, rms);
    std::vector<char> visit(static_cast<std::size_t>(cw * ch), 0);
    for (int c : region_cells[r]) {
      const int x = c % cw, y = c / cw;
      for (int dy = -kReach; dy <= kReach; ++dy)
        for (int dx = -kReach; dx <= kReach; ++dx)
          if (x + dx >= 0 && y + dy >= 0 && x + dx < cw && y + dy < ch) visit[static_cast<std::size_t>((y + dy) * cw + x + dx)] = 1;
    }
    std::vector<int> pixels;
    // Moments about the region's centroid (well conditioned), accumulated while assigning.
    const Eigen::Vector3f origin = (regions[r].sum / regions[r].count).cast<float>();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    for (int c = 0; c < cw * ch; ++c) {
      if (!visit[static_cast<std::size_t>(c)]) continue;
      const int x = c % cw, y = c / cw;
      const Cell& cell = cells[static_cast<std::size_t>(c)];
      if (cell.region >= 0 && cell.region != static_cast<int>(r)) continue;
      // The tolerance follows the Kinect's noise, which grows with depth (about z²).
      const double z = cell.moments.count > 0 ? cell.depth : (regions[r].sum / regions[r].count - view).norm();
      const float tolerance = static_cast<float>(0.01 + 0.004 * z * z);
      const Eigen::Vector3f nf = n.cast<float>();
      const auto df = static_cast<float>(d);
      Accumulator acc;
      for (int v = y * cs; v < (y + 1) * cs; ++v)
        for (int u = x * cs; u < (x + 1) * cs; ++u) {
          const auto i = static_cast<std::size_t>(v * cloud.width + u);
          const auto& p = cloud.points[i];
          if (!std::isfinite(p.z()) || owner[i] >= 0) continue;
          if (std::abs(nf.dot(p) - df) < tolerance) {
            acc.add(p.x() - origin.x(), p.y() - origin.y(), p.z() - origin.z());
            pixels.push_back(static_cast<int>(i));
            owner[i] = static_cast<int>(planes.size());
          }
        }
      sum += acc.sum();
      outer += acc.outer();
    }
    Plane plane;
    if (pixels.size() >= config.min_support) {
      const double count = static_cast<double>(pixels.size());
      const Eigen::Vector3d mean_local = sum / count;
      plane = fit_plane(cloud, pixels, origin.cast<double>() + mean_local, outer - count * mean_local * mean_local.transpose());
    }
    // Curved surfaces (pillars) grow cell by cell; their overall fit gives them away.
    const double depth = (plane.centroid - view).norm();
    if (pixels.size() < config.min_support || plane.rms_m > 0.004 + 0.0015 * depth * depth) {
      for (int i : pixels) owner[static_cast<std::size_t>(i)] = -1;
      continue;
    }
    planes.push_back(std::move(plane));
  }
  return merge_duplicates(cloud, std::move(planes), config.merge_angle_deg / 2, config.merge_distance_m);
}

}  // namespace wpca::perception
