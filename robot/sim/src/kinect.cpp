#include "wpca/robot/sim/kinect.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace wpca::robot::sim {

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
  const Eigen::Vector3d origin = world_T_camera.translation();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double lateral_x = noise_.lateral_px / camera_.fx, lateral_y = noise_.lateral_px / camera_.fy;
  const double max_incidence = noise_.max_incidence_deg * M_PI / 180.0;

  for (std::size_t i = 0; i < n; ++i) {
    // Draw every random number for every pixel, so one pixel's outcome never
    // shifts the stream of the next: frames stay comparable across poses.
    const double jx = gauss(rng), jy = gauss(rng), jz = gauss(rng), drop = uniform(rng);
    Eigen::Vector3d ray_c(rays_[i].x(), rays_[i].y(), 1.0);
    if (noise_.enabled) ray_c += Eigen::Vector3d(jx * lateral_x, jy * lateral_y, 0.0);
    const Eigen::Vector3d dir = r * ray_c;  // z component in the camera frame stays 1: t is depth
    const auto hit = world_.intersect(origin, dir, camera_.max_range_m * 1.05);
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
    if (noise_.enabled && (incidence > max_incidence || drop < noise_.dropout)) continue;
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
  return frame;
}

}  // namespace wpca::robot::sim
