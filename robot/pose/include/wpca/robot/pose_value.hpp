#pragma once
// Poses written in the WP language, e.g. belief 6 of Appendix A:
//   belief camera_pose : POSE = symmbot.kinect.mount uncertainty 0.0001;
//   mount: rot_x(-117.864 deg) then translate(0, 0.2032 m, 0.82 m);
// `a then b` applies a first, then b: the pose is b * a.

#include <string>

#include <Eigen/Geometry>

#include "wpca/wplang/ast.hpp"
#include "wpca/core/expected.hpp"

namespace wpca::robot {

// Evaluates a pose value; dotted names (robot.component.property) are looked up in `program`.
[[nodiscard]] Expected<Eigen::Isometry3d> evaluate_pose(const lang::Value& value, const lang::Program& program);

// The camera→robot transform from the POSE belief named `belief` (default camera_pose) of a .wp file.
[[nodiscard]] Expected<Eigen::Isometry3d> load_camera_pose(const std::string& path, const std::string& belief = "camera_pose");

}  // namespace wpca::robot
