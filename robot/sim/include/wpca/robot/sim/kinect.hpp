#pragma once
// The simulated Kinect v2 (thesis §3.4): 512x424 depth ray-cast at the
// calibrated intrinsics and distortion, the 0.5-4.5 m range, NaN where there
// is no return, a depth-noise model, and registered RGB from the surfaces.

#include <cstdint>

#include "wpca/robot/frame.hpp"
#include "wpca/robot/sim/world.hpp"

namespace wpca::robot::sim {

struct KinectNoise {
  bool enabled = true;
  // Axial noise of Fankhauser et al., "Kinect v2 for Mobile Robot Navigation:
  // Evaluation and Modeling" (ICAR 2015; thesis ref. [27]):
  //   sigma_z(z, theta) = 1.5 - 0.5 z + 0.3 z^2 + 0.1 z^1.5 theta^2 / (pi/2 - theta)^2   [mm, z in m]
  // with theta the angle of incidence. Lateral noise: Gaussian jitter of the
  // ray by `lateral_px` pixels (they report sub-pixel lateral noise).
  double lateral_px = 0.5;
  double dropout = 0.005;              // fraction of pixels with no return at random
  double max_incidence_deg = 80.0;     // grazing returns beyond this are NaN
};

class KinectSimulator {
 public:
  explicit KinectSimulator(const World& world, CameraIntrinsics camera = CameraIntrinsics::kinect_v2(),
                           Eigen::Isometry3d robot_T_camera = kinect_mount(), KinectNoise noise = {});

  // One frame seen from `world_T_robot`. Same pose and seed: the same bytes
  // (on up to 4 threads; the result does not depend on their number).
  // `labels` (optional): the world primitive seen at each pixel with depth, or -1.
  [[nodiscard]] DepthFrame render(const Eigen::Isometry3d& world_T_robot, std::uint64_t seed, double timestamp_s = 0.0,
                                  std::vector<int>* labels = nullptr) const;

  [[nodiscard]] const CameraIntrinsics& camera() const { return camera_; }

 private:
  const World& world_;
  CameraIntrinsics camera_;
  Eigen::Isometry3d robot_T_camera_;
  KinectNoise noise_;
  std::vector<Eigen::Vector2f> rays_;  // undistorted (x/z, y/z) per pixel
};

}  // namespace wpca::robot::sim
