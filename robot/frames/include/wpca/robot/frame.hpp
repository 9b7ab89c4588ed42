#pragma once
// A depth + registered RGB frame and the camera it came from (thesis §3.4).

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace wpca::robot {

// Pinhole intrinsics with OpenCV's (k1, k2, p1, p2, k3) distortion.
struct CameraIntrinsics {
  int width = 512;
  int height = 424;
  double fx = 362.3099, fy = 362.5217, cx = 260.1303, cy = 205.9577;  // §3.4, Kinect v2 IR camera
  double k1 = 0.0973, k2 = -0.2822, p1 = 0.0003, p2 = 0.0009, k3 = 0.1059;
  double min_range_m = 0.5, max_range_m = 4.5;  // §3.4: the stated operating range

  static CameraIntrinsics kinect_v2() { return {}; }
  [[nodiscard]] bool distorted() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }
  // Normalised image coordinates (x/z, y/z) of every pixel, row-major,
  // undistorted (OpenCV's undistortPoints); Eq. 3.1 when there is no distortion.
  [[nodiscard]] std::vector<Eigen::Vector2f> pixel_rays() const;
};

// The Kinect mount of §3.4 / Appendix A belief 6: robot_T_camera is a
// rotation about X by -(27.864 + 90) degrees and a translation of
// (0, 0.2032, 0.82) m. Camera frame: x right, y down, z forward (OpenCV);
// robot frame: x right, y forward, z up.
[[nodiscard]] Eigen::Isometry3d kinect_mount();

struct DepthFrame {
  CameraIntrinsics camera;
  std::vector<float> depth_m;     // z along the optical axis per pixel, NaN where unknown
  std::vector<std::uint8_t> rgb;  // 3 bytes per pixel, registered to depth; may be empty
  double timestamp_s = 0.0;
  Eigen::Isometry3d robot_T_camera = Eigen::Isometry3d::Identity();
  bool has_true_pose = false;
  Eigen::Isometry3d world_T_robot = Eigen::Isometry3d::Identity();  // ground truth (simulator, mocap)
  // The camera's own accelerometer (TUM's accelerometer.txt), as a specific
  // force in the camera frame in m/s²: it points up when the camera is still.
  std::optional<Eigen::Vector3d> accelerometer_camera_mps2;
  // Sources that give points, not depth (an organized PCD): one camera-frame
  // point per pixel, NaN where unknown; back-projection then uses these, and
  // depth_m holds their z.
  std::vector<Eigen::Vector3f> points_camera;

  [[nodiscard]] std::size_t pixels() const { return static_cast<std::size_t>(camera.width) * static_cast<std::size_t>(camera.height); }
  [[nodiscard]] float depth(int u, int v) const { return depth_m[static_cast<std::size_t>(v) * static_cast<std::size_t>(camera.width) + static_cast<std::size_t>(u)]; }
  [[nodiscard]] std::size_t valid_pixels() const;
};

}  // namespace wpca::robot
