#pragma once
// Recordings: a folder of 16-bit depth PNGs in millimetres, RGB PNGs and a
// frames.json with intrinsics, mount, timestamps and true poses. TUM RGB-D
// folders (depth.txt, depth/*.png in value/5000 m, groundtruth.txt) are read
// through the same call, so perception runs the same on public data sets.

#include <string>
#include <vector>

#include "wpca/robot/frame.hpp"
#include "wpca/wplang/expected.hpp"

namespace wpca::robot {

// Writes `frames` into `folder` (created if missing). Depth is stored in
// whole millimetres, as the Kinect v2 reports it.
[[nodiscard]] Expected<std::size_t> write_recording(const std::string& folder, const std::vector<DepthFrame>& frames);

// Reads a WPCA recording or a TUM RGB-D folder.
[[nodiscard]] Expected<std::vector<DepthFrame>> read_recording(const std::string& folder);

// TUM RGB-D defaults for back-projecting depth (fx = fy = 525, cx = 319.5, cy = 239.5).
[[nodiscard]] CameraIntrinsics tum_intrinsics();

// TUM trajectory text: "t x y z qx qy qz qw" per line.
[[nodiscard]] std::string tum_pose_line(double t, const Eigen::Isometry3d& pose);

}  // namespace wpca::robot
