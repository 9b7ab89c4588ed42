#pragma once
// Lowering to the executor's IR (JSON): FSM plans with their actions, WP
// motion programs compiled to per-actuator command streams, goals, and
// shape queries.

#include <nlohmann/json.hpp>

#include "wpca/wplang/ast.hpp"
#include "wpca/wplang/expected.hpp"
#include "wpca/wplang/points.hpp"

namespace wpca::lang {

// The actuators a WP motion program can drive (DESIGN §4.2, thesis §3.6.8, §4.5).
struct BaseCommand {
  enum class Op { Rotate, Translate };
  Op op = Op::Rotate;
  double value = 0.0;  // degrees (rotate, + = counter-clockwise) or metres (translate)
};

struct CameraParams {
  Point3 position{0, 0, 0};  // the point under the camera
  double height_m = 1.0;     // §4.5.1: above the drawing
};

struct ArmParams {
  double link_m = 0.5;  // §4.5.2: two equal links
  Point3 base{0, 0, 0};
};

// Follows the generated strokes with a differential base that starts at the
// first point heading +Y (the robot frame's forward axis, §3.4): rotate
// towards each next vertex, then translate (§3.6.8.1).
[[nodiscard]] std::vector<BaseCommand> lower_to_base(const GeneratedPoints& points);
// Pan and tilt (radians) aimed at each point (§4.5.1).
[[nodiscard]] std::vector<std::array<double, 2>> lower_to_camera(const GeneratedPoints& points, const CameraParams& camera);
// Joint angles (θ1, θ2 in radians) for each reachable point (§4.5.2); points
// out of reach are skipped and counted in `unreachable`.
[[nodiscard]] std::vector<std::array<double, 2>> lower_to_arm(const GeneratedPoints& points, const ArmParams& arm,
                                                              std::size_t* unreachable = nullptr);

[[nodiscard]] Expected<nlohmann::json> plan_ir(const Program& program, const PointOptions& options = {});
[[nodiscard]] nlohmann::json query_ir(const Program& program);

}  // namespace wpca::lang
