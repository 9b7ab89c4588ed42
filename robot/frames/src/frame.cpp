#include "wpca/robot/frame.hpp"

#include <opencv2/calib3d.hpp>

namespace wpca::robot {

std::vector<Eigen::Vector2f> CameraIntrinsics::pixel_rays() const {
  std::vector<cv::Point2f> pixels;
  pixels.reserve(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) pixels.emplace_back(static_cast<float>(u), static_cast<float>(v));
  std::vector<cv::Point2f> normalised;
  const cv::Matx33d k(fx, 0, cx, 0, fy, cy, 0, 0, 1);
  const cv::Vec<double, 5> distortion(k1, k2, p1, p2, k3);
  cv::undistortPoints(pixels, normalised, k, distortion);
  std::vector<Eigen::Vector2f> out;
  out.reserve(normalised.size());
  for (const auto& p : normalised) out.emplace_back(p.x, p.y);
  return out;
}

Eigen::Isometry3d kinect_mount() {
  Eigen::Isometry3d robot_T_camera = Eigen::Isometry3d::Identity();
  robot_T_camera.linear() = Eigen::AngleAxisd(-(27.864 + 90.0) * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  robot_T_camera.translation() = Eigen::Vector3d(0.0, 0.2032, 0.82);
  return robot_T_camera;
}

std::size_t DepthFrame::valid_pixels() const {
  std::size_t n = 0;
  for (float d : depth_m) n += std::isfinite(d) ? 1 : 0;
  return n;
}

}  // namespace wpca::robot
