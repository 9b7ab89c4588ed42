#include <Eigen/Eigenvalues>

#include "wpca/perception/perception.hpp"

namespace wpca::perception {

std::size_t Cloud::valid_count() const {
  std::size_t n = 0;
  for (const auto& p : points) n += std::isfinite(p.z()) ? 1 : 0;
  return n;
}

Cloud back_project(const robot::DepthFrame& frame, bool to_robot_frame) {
  Cloud cloud;
  cloud.width = frame.camera.width;
  cloud.height = frame.camera.height;
  const std::size_t n = frame.pixels();
  cloud.points.assign(n, Eigen::Vector3f::Constant(NAN));
  const Eigen::Matrix3f r = frame.robot_T_camera.linear().cast<float>();
  const Eigen::Vector3f t = frame.robot_T_camera.translation().cast<float>();
  cloud.viewpoint = to_robot_frame ? t : Eigen::Vector3f::Zero();
  if (frame.points_camera.size() == n) {
    // Sources that give points (an organized PCD): used as given, whatever the intrinsics say.
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3f& p = frame.points_camera[i];
      if (!p.allFinite()) continue;  // any finite point: an unorganized PCD need not lie in front of a camera
      cloud.points[i] = to_robot_frame ? Eigen::Vector3f(r * p + t) : p;
    }
    return cloud;
  }
  if (frame.depth_m.size() != n) return cloud;
  // Eq. 3.1 on undistorted normalised coordinates: x = xn z, y = yn z.
  static thread_local robot::CameraIntrinsics cached_camera{};
  static thread_local std::vector<Eigen::Vector2f> rays;
  const auto& c = frame.camera;
  const auto& k = cached_camera;
  if (rays.size() != n || k.fx != c.fx || k.fy != c.fy || k.cx != c.cx || k.cy != c.cy || k.k1 != c.k1 || k.k2 != c.k2 ||
      k.p1 != c.p1 || k.p2 != c.p2 || k.k3 != c.k3 || k.width != c.width || k.height != c.height) {
    rays = c.pixel_rays();
    cached_camera = c;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const float z = frame.depth_m[i];
    if (!std::isfinite(z) || z <= 0.0f) continue;  // NaN cleaning: no depth, no point
    const Eigen::Vector3f p(rays[i].x() * z, rays[i].y() * z, z);
    cloud.points[i] = to_robot_frame ? Eigen::Vector3f(r * p + t) : p;
  }
  return cloud;
}

Plane fit_plane(const Cloud& cloud, const std::vector<int>& pixels) {
  if (pixels.size() < 3) return fit_plane(cloud, pixels, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Zero());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : pixels) mean += cloud.points[static_cast<std::size_t>(i)].cast<double>();
  mean /= static_cast<double>(pixels.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i : pixels) {
    const Eigen::Vector3d d = cloud.points[static_cast<std::size_t>(i)].cast<double>() - mean;
    cov += d * d.transpose();
  }
  return fit_plane(cloud, pixels, mean, cov);
}

Plane fit_plane(const Cloud& cloud, std::vector<int> pixels, const Eigen::Vector3d& mean, const Eigen::Matrix3d& cov) {
  Plane plane;
  plane.support = pixels.size();
  if (pixels.size() < 3) {
    plane.normal = Eigen::Vector3d::UnitZ();
    plane.pixels = std::move(pixels);
    return plane;
  }
  // Algorithm 3: the normal is the direction of least variance (SVD of the centred points).
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(cov);
  Eigen::Vector3d n = eig.eigenvectors().col(0).normalized();
  if (n.dot(cloud.viewpoint.cast<double>() - mean) < 0) n = -n;  // face the sensor
  plane.normal = n;
  plane.centroid = mean;
  plane.offset_m = n.dot(mean);
  plane.rms_m = std::sqrt(std::max(0.0, eig.eigenvalues()(0)) / static_cast<double>(pixels.size()));
  // Extent in the plane (5th-95th percentile box): an area estimate.
  const Eigen::Vector3d u = eig.eigenvectors().col(2), v = eig.eigenvectors().col(1);
  std::vector<double> us, vs;
  // A sample of the inliers is enough for the extent.
  const std::size_t stride = std::max<std::size_t>(1, pixels.size() / 4000);
  us.reserve(pixels.size() / stride + 1);
  vs.reserve(pixels.size() / stride + 1);
  for (std::size_t k = 0; k < pixels.size(); k += stride) {
    const int i = pixels[k];
    const Eigen::Vector3d d = cloud.points[static_cast<std::size_t>(i)].cast<double>() - mean;
    us.push_back(d.dot(u));
    vs.push_back(d.dot(v));
  }
  auto span = [](std::vector<double>& x) {
    const std::size_t lo = x.size() / 20, hi = x.size() - 1 - x.size() / 20;
    std::nth_element(x.begin(), x.begin() + static_cast<long>(lo), x.end());
    const double a = x[lo];
    std::nth_element(x.begin(), x.begin() + static_cast<long>(hi), x.end());
    return (x[hi] - a) / 0.9;
  };
  plane.extent_m = Eigen::Vector2d(span(us), span(vs));
  plane.extent_axis = u;
  plane.area_m2 = plane.extent_m.x() * plane.extent_m.y();
  plane.pixels = std::move(pixels);
  return plane;
}

}  // namespace wpca::perception
