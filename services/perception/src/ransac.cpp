// PCL's RANSAC, sequentially (thesis Algorithm 3). The only PCL translation unit.
#include <pcl/ModelCoefficients.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include "wpca/perception/perception.hpp"

namespace wpca::perception {

std::vector<Plane> merge_duplicates(const Cloud& cloud, std::vector<Plane> planes, double angle_deg, double offset_m);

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
  return merge_duplicates(cloud, std::move(planes), config.merge_angle_deg, config.merge_offset_m);
}

}  // namespace wpca::perception
