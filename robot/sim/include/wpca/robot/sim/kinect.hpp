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
  //
  // The draws: per pixel ONE splitmix64 output (random.hpp's mix of the
  // frame's key and the pixel index), as four 16-bit fields f: the lateral
  // jitter in x and in y and the axial noise are each the standard normal
  // quantile Phi^-1((f + 0.5) / 65536) from a table (scaled to variance 1; no
  // values beyond 4.3 sigma), and the pixel drops out when (f + 0.5) / 65536 <
  // dropout (the rate in steps of 1/65536). Returns at an incidence beyond
  // max_incidence_deg (cos(theta) < cos(max)) are NaN. Both renderers use
  // the same draws; Kinect.NoiseHasTheDocumentedStatistics checks the
  // frames against this model.
  double lateral_px = 0.5;
  double dropout = 0.005;              // fraction of pixels with no return at random
  double max_incidence_deg = 80.0;     // grazing returns beyond this are NaN
};

// How a frame is ray cast. Both give the same nearest hit per pixel (the
// same t, primitive and tie rule); Tiled is the default.
enum class KinectRenderer {
  // Per frame, primitives are clipped to 16x16-pixel tiles of the (jittered)
  // rays; each pixel tests its tile's candidates nearest first and stops at
  // the first that cannot be nearer. The noise's incidence angle uses a
  // table-driven acos accurate to ~1e-16 (not libm's bits; the frame can
  // differ from PerPixelRay only where a value lies within ~1e-13 of a
  // rounding step).
  Tiled,
  // The reference: World::intersect (the BVH) per pixel, libm's acos and pow
  // in the noise (the same draws as Tiled).
  PerPixelRay,
};

struct KinectOptions {
  // Render threads; 0: clamp(hardware_concurrency(), 1, 4). The frame does
  // not depend on the number.
  unsigned threads = 0;
  KinectRenderer renderer = KinectRenderer::Tiled;
};

class KinectSimulator {
 public:
  explicit KinectSimulator(const World& world, CameraIntrinsics camera = CameraIntrinsics::kinect_v2(),
                           Eigen::Isometry3d robot_T_camera = kinect_mount(), KinectNoise noise = {});

  // One frame seen from `world_T_robot`. Same pose and seed: the same bytes
  // (on options().threads threads; the result does not depend on their number).
  // `labels` (optional): the world primitive seen at each pixel with depth, or -1.
  [[nodiscard]] DepthFrame render(const Eigen::Isometry3d& world_T_robot, std::uint64_t seed, double timestamp_s = 0.0,
                                  std::vector<int>* labels = nullptr) const;

  [[nodiscard]] const CameraIntrinsics& camera() const { return camera_; }
  [[nodiscard]] const KinectOptions& options() const { return options_; }
  void set_options(const KinectOptions& options) { options_ = options; }

 private:
  const World& world_;
  CameraIntrinsics camera_;
  Eigen::Isometry3d robot_T_camera_;
  KinectNoise noise_;
  KinectOptions options_;
  std::vector<Eigen::Vector2f> rays_;  // undistorted (x/z, y/z) per pixel
};

}  // namespace wpca::robot::sim
