#pragma once
// Camera models a user already has (issue 9 §1): ROS camera_info YAML, OpenCV
// FileStorage calibrations (CAPE's calib_params.xml: an IR depth camera, an
// RGB camera and the IR->RGB extrinsics), the depth sensor of a robot .wp
// file, and the command-line spellings (--intrinsics fx,fy,cx,cy ...).
//
// Every error names the file and the field:
//   cam.yaml: camera_matrix.data must be 9 numbers, got 4
// Intrinsics must be finite, width and height positive, fx and fy nonzero.
// Negative fx or fy are allowed: ICL-NUIM's y axis points up (fy = -480),
// and back-projection is x = (u - cx) / fx, y = (v - cy) / fy either way.

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/core/expected.hpp"
#include "wpca/robot/frame.hpp"

namespace wpca::robot {

struct CameraSetup {
  // The camera the depth image is in. width == height == 0: the size is not
  // known (CAPE's calibration has none, --intrinsics without --size): the
  // reader takes it from the depth images.
  CameraIntrinsics depth;
  std::optional<CameraIntrinsics> rgb;           // a separate colour camera
  std::optional<Eigen::Isometry3d> rgb_T_depth;  // depth-camera point -> RGB-camera point (metres)
  std::optional<Eigen::Isometry3d> robot_T_camera;  // the mount of a robot file
  std::string source;               // e.g. "calib_params.xml (OpenCV FileStorage)"
  std::vector<std::string> notes;   // defaults this file left to us ("no range: 0.4-8 m assumed")
};

// A camera of unknown size, without distortion, rated like a Kinect v1
// (0.4-8 m, as TUM RGB-D): the starting point of files and flags that do not say.
[[nodiscard]] CameraIntrinsics plain_camera(double fx, double fy, double cx, double cy);

// Reads .yaml/.yml (ROS camera_info, a sensor_msgs/CameraInfo dump, or an
// OpenCV calibration), .xml (OpenCV FileStorage, e.g. CAPE) or .wp (the first
// depth sensor of a robot: size, fx, fy, cx, cy, distortion, range, mount).
[[nodiscard]] Expected<CameraSetup> load_camera_file(const std::string& path);

// Checks the intrinsics (finite, size > 0 unless allow_unknown_size, fx and fy
// nonzero, range 0 <= min < max); `file` and `field` (a prefix such as
// "camera_matrix") name the place in errors.
[[nodiscard]] Expected<CameraIntrinsics> check_intrinsics(const CameraIntrinsics& camera, const std::string& file, const std::string& field,
                                                          bool allow_unknown_size = false);

// Command-line spellings; errors say what was expected and what was given.
// "fx,fy,cx,cy": plain_camera(fx, fy, cx, cy) (size unknown, no distortion).
[[nodiscard]] Expected<CameraIntrinsics> parse_intrinsics(const std::string& text);
// "640x480": width, height (positive).
[[nodiscard]] Expected<std::pair<int, int>> parse_size(const std::string& text);
// "k1,k2,p1,p2,k3" (or four numbers, k3 = 0).
[[nodiscard]] Expected<std::array<double, 5>> parse_distortion(const std::string& text);
// "0.4,8": min and max metres, 0 <= min < max.
[[nodiscard]] Expected<std::pair<double, double>> parse_range(const std::string& text);
// A pose written as robot files write mounts: "rot_x(-117.864 deg) then translate(0, 0.2032 m, 0.82 m)".
[[nodiscard]] Expected<Eigen::Isometry3d> parse_mount(const std::string& text);

// Depth registration (a raw IR-camera frame, CAPE's): each depth pixel is
// back-projected with the depth camera (undistorted), moved by rgb_T_depth and
// projected into the RGB camera with its distortion; the nearest wins. The
// result has the RGB camera's size and holds z in the RGB camera, NaN where no
// depth pixel landed. Size rgb_camera.width x rgb_camera.height (> 0).
[[nodiscard]] std::vector<float> register_depth(const std::vector<float>& depth_m, const CameraIntrinsics& depth_camera,
                                                const CameraIntrinsics& rgb_camera, const Eigen::Isometry3d& rgb_T_depth);

}  // namespace wpca::robot
