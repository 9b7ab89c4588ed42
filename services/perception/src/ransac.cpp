// PCL's RANSAC, sequentially (thesis Algorithm 3). The only PCL translation unit.
#include <pcl/ModelCoefficients.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include "wpca/perception/perception.hpp"

namespace wpca::perception {

std::vector<Plane> merge_duplicates(const Cloud& cloud, std::vector<Plane> planes, double angle_deg, double offset_m);

namespace {

// RANSAC saw one pixel in `step` (or step²): give each plane every valid
// pixel of the full cloud that is within the threshold (the nearest plane
// when several are) and near its sampled inliers in the image, within
// kReachSteps subsample steps, so that a coplanar table top across the room
// is not added to the floor. Each plane is then refit from all its pixels.
constexpr int kReachSteps = 2;

std::vector<Plane> assign_all_pixels(const Cloud& cloud, std::vector<Plane> planes, int step, double threshold_m) {
  if (planes.empty() || cloud.width <= 0 || cloud.height <= 0) return planes;
  // Coarse masks: one cell per step x step pixels, set where a sampled inlier is, dilated by kReachSteps cells.
  const int cw = (cloud.width + step - 1) / step, ch = (cloud.height + step - 1) / step;
  const auto cells = static_cast<std::size_t>(cw) * static_cast<std::size_t>(ch);
  std::vector<std::vector<char>> masks(planes.size());
  for (std::size_t k = 0; k < planes.size(); ++k) {
    std::vector<char> seen(cells, 0), rows(cells, 0);
    for (int px : planes[k].pixels) seen[static_cast<std::size_t>((px / cloud.width / step) * cw + (px % cloud.width) / step)] = 1;
    // Separable box dilation: along u, then along v.
    for (int cy = 0; cy < ch; ++cy)
      for (int cx = 0; cx < cw; ++cx)
        if (seen[static_cast<std::size_t>(cy * cw + cx)])
          for (int x = std::max(0, cx - kReachSteps); x <= std::min(cw - 1, cx + kReachSteps); ++x) rows[static_cast<std::size_t>(cy * cw + x)] = 1;
    auto& mask = masks[k];
    mask.assign(cells, 0);
    for (int cy = 0; cy < ch; ++cy)
      for (int cx = 0; cx < cw; ++cx)
        if (rows[static_cast<std::size_t>(cy * cw + cx)])
          for (int y = std::max(0, cy - kReachSteps); y <= std::min(ch - 1, cy + kReachSteps); ++y) mask[static_cast<std::size_t>(y * cw + cx)] = 1;
  }
  std::vector<std::vector<int>> pixels(planes.size());
  for (int v = 0; v < cloud.height; ++v)
    for (int u = 0; u < cloud.width; ++u) {
      const int px = v * cloud.width + u;
      if (!cloud.valid(static_cast<std::size_t>(px))) continue;
      const auto cell = static_cast<std::size_t>((v / step) * cw + u / step);
      const Eigen::Vector3d x = cloud.points[static_cast<std::size_t>(px)].cast<double>();
      int best = -1;
      double best_d = threshold_m;
      for (std::size_t k = 0; k < planes.size(); ++k) {
        if (!masks[k][cell]) continue;
        const double d = std::abs(planes[k].distance(x));
        if (d < best_d) best_d = d, best = static_cast<int>(k);
      }
      if (best >= 0) pixels[static_cast<std::size_t>(best)].push_back(px);
    }
  std::vector<Plane> out;
  for (std::size_t k = 0; k < planes.size(); ++k) {
    if (pixels[k].size() < 3) continue;
    Plane refit = fit_plane(cloud, pixels[k]);
    // The refit moves the plane a little: pixels it leaves beyond the threshold go.
    std::vector<int> kept;
    kept.reserve(pixels[k].size());
    for (int px : pixels[k])
      if (std::abs(refit.distance(cloud.points[static_cast<std::size_t>(px)].cast<double>())) < threshold_m) kept.push_back(px);
    if (kept.size() < 3) continue;
    out.push_back(kept.size() == pixels[k].size() ? std::move(refit) : fit_plane(cloud, kept));
  }
  std::stable_sort(out.begin(), out.end(), [](const Plane& a, const Plane& b) { return a.support > b.support; });
  return out;
}

}  // namespace

std::vector<Plane> ransac_planes(const Cloud& cloud, const RansacConfig& config) {
  // Subsample (Subsample::Grid: every n-th pixel in u and v, 1/n²; Subsample::Raster: every
  // n-th pixel in row-major order, 1/n, as the thesis did, §3.7.1) and keep the map back to pixels.
  pcl::PointCloud<pcl::PointXYZ>::Ptr points(new pcl::PointCloud<pcl::PointXYZ>);
  std::vector<int> pixel_of;
  const int step = std::max(1, config.subsample);
  auto keep = [&](int i) {
    const auto& p = cloud.points[static_cast<std::size_t>(i)];
    if (!std::isfinite(p.z())) return;
    points->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    pixel_of.push_back(i);
  };
  std::size_t fraction = 1;  // one point kept in `fraction`: min_support scales with it
  if (config.subsample_mode == Subsample::Raster) {
    for (int i = 0; i < cloud.width * cloud.height; i += step) keep(i);
    fraction = static_cast<std::size_t>(step);
  } else {
    for (int v = 0; v < cloud.height; v += step)
      for (int u = 0; u < cloud.width; u += step) keep(v * cloud.width + u);
    fraction = static_cast<std::size_t>(step) * static_cast<std::size_t>(step);
  }
  std::vector<Plane> planes;
  if (points->size() < config.min_support / fraction) return planes;

  pcl::PointIndices::Ptr remaining(new pcl::PointIndices);
  remaining->indices.resize(points->size());
  for (std::size_t i = 0; i < points->size(); ++i) remaining->indices[i] = static_cast<int>(i);

  // random = false: PCL seeds its sampler with a fixed value, so runs repeat.
  pcl::SACSegmentation<pcl::PointXYZ> seg(false);
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(config.distance_threshold_m);
  seg.setMaxIterations(config.max_iterations);
  seg.setOptimizeCoefficients(false);  // refit by SVD below (Algorithm 3 line 5)
  seg.setInputCloud(points);
  const std::size_t min_inliers = std::max<std::size_t>(3, config.min_support / fraction);
  for (int k = 0; k < config.max_planes && remaining->indices.size() >= min_inliers; ++k) {
    seg.setIndices(remaining);
    pcl::PointIndices inliers;
    pcl::ModelCoefficients coefficients;
    seg.segment(inliers, coefficients);
    if (inliers.indices.size() < min_inliers) break;
    std::vector<int> pixels;
    pixels.reserve(inliers.indices.size());
    for (int i : inliers.indices) pixels.push_back(pixel_of[static_cast<std::size_t>(i)]);
    planes.push_back(fit_plane(cloud, pixels));
    std::vector<char> used(points->size(), 0);
    for (int i : inliers.indices) used[static_cast<std::size_t>(i)] = 1;
    std::vector<int> rest;
    for (int i : remaining->indices)
      if (!used[static_cast<std::size_t>(i)]) rest.push_back(i);
    remaining->indices = std::move(rest);
  }
  planes = merge_duplicates(cloud, std::move(planes), config.merge_angle_deg, config.merge_offset_m);
  return assign_all_pixels(cloud, std::move(planes), step, config.distance_threshold_m);
}

}  // namespace wpca::perception
