#include "wpca/robot/sim/kinect.hpp"

#include <algorithm>
#include <cmath>
#include <thread>

#include "wpca/robot/sim/random.hpp"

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
  const std::uint64_t frame_key = mix(seed);
  const double lateral_x = noise_.lateral_px / camera_.fx, lateral_y = noise_.lateral_px / camera_.fy;
  const double max_incidence = noise_.max_incidence_deg * M_PI / 180.0;

  // Pixels are independent (counter-based noise), so rows are split across
  // threads and the frame is the same bytes for any thread count.
  auto render_pixels = [&](std::size_t first, std::size_t last) {
  for (std::size_t i = first; i < last; ++i) {
    const std::uint64_t r1 = mix(frame_key ^ (2 * i)), r2 = mix(frame_key ^ (2 * i + 1));
    // Lateral jitter: Gaussian from Box–Muller on (r1, r2); axial noise and
    // dropout from a third and fourth draw, only when the ray returns.
    const double radius = std::sqrt(-2.0 * std::log(unit(r1))), angle = 2.0 * M_PI * unit(r2);
    const double jx = radius * std::cos(angle), jy = radius * std::sin(angle);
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
  };
  const std::size_t threads = std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1, 4);
  std::vector<std::thread> workers;
  for (std::size_t t = 1; t < threads; ++t) workers.emplace_back(render_pixels, n * t / threads, n * (t + 1) / threads);
  render_pixels(0, n / threads);
  for (auto& w : workers) w.join();
  return frame;
}

}  // namespace wpca::robot::sim
