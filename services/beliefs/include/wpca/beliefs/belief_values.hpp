#pragma once
// The value of a belief, one type per BeliefType (thesis Appendix A.1,
// §3.2): declared once here, with their uncertainties. belief_values.cpp is
// the one place that knows their flat layout, the `sequence<double> value`
// of wpca::msg::Belief (idl/wpca.idl) and the `value` BLOB of the SQLite
// store: encode() and decode(). Everything else reads a belief through
// Belief::as<V>() and writes it through Belief::set(V); the JSON form is
// value_json() (documented in idl/README.md, "Beliefs as JSON").

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>

#include "wpca/core/geometry.hpp"

namespace wpca::beliefs {

// The same order as wpca::msg::BeliefType in idl/wpca.idl (the variant
// below follows it too: BeliefValue's index is the BeliefType).
enum class BeliefType : std::uint8_t {
  Pose,        // PoseValue
  Vector,      // VectorValue
  Action,      // ActionValue
  Fact,        // FactValue
  Image2,      // Image2Value; pixels in Belief::image
  Plane,       // PlaneValue      e wr R2
  Line,        // LineValue       e wr R
  Point,       // PointValue      e
  PlanePair,   // PlanePairValue  [R x R] wr Z2
  Corner,      // CornerValue     e wr [R x R] wr Z3
  Cube,        // CubeValue       e wr Z2 wr R2 wr Z2 wr Z3
  WorldFrame,  // WorldFrameValue the adopted world frame
  Cylinder,    // CylinderValue   O wr R
};
inline constexpr int kBeliefTypeCount = 13;

using geom::CornerKind;  // Unknown, Concave, Convex (core/geometry.hpp)

// ---- the values ---------------------------------------------------------------

// A pose (the robot's, the camera's mount): a 4x4 transform, row-major on the
// wire (16). Its uncertainty is PoseCovariance once motion has updated it,
// else the numbers the plan declared.
struct PoseValue {
  static constexpr BeliefType kType = BeliefType::Pose;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};
struct VectorValue {  // 3 (gravity: the direction of the floor's -normal)
  static constexpr BeliefType kType = BeliefType::Vector;
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
};
struct ActionValue {  // 1 (0 not active, 1 active)
  static constexpr BeliefType kType = BeliefType::Action;
  double state = 0.0;
  [[nodiscard]] bool active() const { return state != 0.0; }
};
struct FactValue {  // 1: a flag, a count or a belief id
  static constexpr BeliefType kType = BeliefType::Fact;
  double value = 0.0;
  // The belief id a fact names (belief 9, the floor): 0 if none.
  [[nodiscard]] std::uint32_t id() const { return value > 0 ? static_cast<std::uint32_t>(value) : 0; }
};
// The camera of a world-frame image (belief 11, §5.5.1).
struct ImageCamera {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  Eigen::Isometry3d camera_T_world = Eigen::Isometry3d::Identity();
};
struct Image2Value {  // width, height [, fx, fy, cx, cy, camera_T_world (16)]
  static constexpr BeliefType kType = BeliefType::Image2;
  double width = 0, height = 0;
  std::optional<ImageCamera> camera;
  [[nodiscard]] std::size_t rgb_bytes() const { return static_cast<std::size_t>(width * height * 3); }
};
struct PlaneValue {  // normal(3), offset_m, centroid(3), area_m2
  static constexpr BeliefType kType = BeliefType::Plane;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset_m = 0.0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double area_m2 = 0.0;
  [[nodiscard]] double extent_m() const;  // sqrt of the area (0 if none)
};
struct LineValue {  // point(3), direction(3)
  static constexpr BeliefType kType = BeliefType::Line;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();
};
struct PointValue {  // position(3), corner kind (0, 1 concave, 2 convex)
  static constexpr BeliefType kType = BeliefType::Point;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double kind = 0.0;  // a CornerKind; kept as its wire number (validate() checks it)
  [[nodiscard]] CornerKind corner_kind() const { return static_cast<CornerKind>(static_cast<int>(kind)); }
};
struct PlanePairValue {  // normal(3) of the first child, separation_m
  static constexpr BeliefType kType = BeliefType::PlanePair;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();
  double separation_m = 0.0;
};
struct CornerValue {  // position(3), corner kind
  static constexpr BeliefType kType = BeliefType::Corner;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double kind = 0.0;  // a CornerKind
  [[nodiscard]] CornerKind corner_kind() const { return static_cast<CornerKind>(static_cast<int>(kind)); }
};
struct CubeValue {  // centre(3), size(3)
  static constexpr BeliefType kType = BeliefType::Cube;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};
struct WorldFrameValue {  // robot_T_world at adoption (16, row-major)
  static constexpr BeliefType kType = BeliefType::WorldFrame;
  Eigen::Isometry3d robot_T_world = Eigen::Isometry3d::Identity();
};
struct CylinderValue {  // axis_point(3), axis(3) (unit), radius_m, length_m, support
  static constexpr BeliefType kType = BeliefType::Cylinder;
  Eigen::Vector3d axis_point = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double radius_m = 0.0, length_m = 0.0;
  double support = 0.0;  // inliers merged: the merge weight
};

// Indexed by BeliefType.
using BeliefValue = std::variant<PoseValue, VectorValue, ActionValue, FactValue, Image2Value, PlaneValue, LineValue, PointValue,
                                 PlanePairValue, CornerValue, CubeValue, WorldFrameValue, CylinderValue>;
static_assert(std::variant_size_v<BeliefValue> == kBeliefTypeCount);
[[nodiscard]] inline BeliefType type_of(const BeliefValue& v) { return static_cast<BeliefType>(v.index()); }

// ---- the uncertainties --------------------------------------------------------

// Plane: (offset_m, normal_rad).
struct PlaneSigma {
  double offset_m = 0.0, normal_rad = 0.0;
};
// Line, Point, PlanePair, Corner, Cube: (position_m); a combined WP's is its
// planes' largest offset sigma.
struct PositionSigma {
  double position_m = 0.0;
};
// Cylinder: (radial_m, axis_rad).
struct CylinderSigma {
  double radial_m = 0.0, axis_rad = 0.0;
};
// World frame: (x_m, y_m, yaw_rad) of the corner it was adopted from.
struct WorldFrameSigma {
  double x_m = 0.0, y_m = 0.0, yaw_rad = 0.0;
};
// Pose after a motion update: the (x, y, yaw) covariance, 9 in Eigen's
// (column-major) order; the matrix is symmetric, so either order reads it.
struct PoseCovariance {
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
};
// An innate belief's (Appendix A.1): the numbers its declaration gives, as
// many as it declares (belief 9, the floor: one, its offset sigma; belief 2,
// gravity: x, y, z).
struct DeclaredSigma {
  std::vector<double> numbers;
};

// ---- the one conversion to and from the flat layout ---------------------------

// The flat layout (the IDL's `value`, the SQLite `value` BLOB).
[[nodiscard]] std::vector<double> encode(const BeliefValue& value);
// The value of a `type` from its flat layout. Missing numbers read as NaN
// (validate() tells a short value apart); extra ones are ignored, but for an
// IMAGE2 of 22 (with its camera).
[[nodiscard]] BeliefValue decode(BeliefType type, const std::vector<double>& flat);
// How many numbers a `type`'s flat layout has: 0 for ACTION, FACT, IMAGE2
// (checked elsewhere: innate kinds are as declared; an IMAGE2 has 2 or 22).
[[nodiscard]] std::size_t flat_size(BeliefType type);
// Whether a flat value (a peer's, a file's) has the size of its type and
// finite numbers: the message if not ("value has 3 numbers; a PLANE has 8",
// "value[2] is not finite (nan)"). An IMAGE2 has 2 or, with its camera (belief
// 11, §5.5.1), 22: [w, h, fx, fy, cx, cy, camera_T_world (16)].
[[nodiscard]] std::optional<std::string> check_flat(BeliefType type, const std::vector<double>& flat);

// The uncertainty's flat layout (the IDL's `uncertainty`). A missing number
// reads as 0.
[[nodiscard]] std::vector<double> encode_sigma(const PlaneSigma& s);
[[nodiscard]] std::vector<double> encode_sigma(const PositionSigma& s);
[[nodiscard]] std::vector<double> encode_sigma(const CylinderSigma& s);
[[nodiscard]] std::vector<double> encode_sigma(const WorldFrameSigma& s);
[[nodiscard]] std::vector<double> encode_sigma(const PoseCovariance& s);
[[nodiscard]] std::vector<double> encode_sigma(const DeclaredSigma& s);
template <typename S>
[[nodiscard]] S decode_sigma(const std::vector<double>& flat);
template <>
[[nodiscard]] PlaneSigma decode_sigma<PlaneSigma>(const std::vector<double>& flat);
template <>
[[nodiscard]] PositionSigma decode_sigma<PositionSigma>(const std::vector<double>& flat);
template <>
[[nodiscard]] CylinderSigma decode_sigma<CylinderSigma>(const std::vector<double>& flat);
template <>
[[nodiscard]] WorldFrameSigma decode_sigma<WorldFrameSigma>(const std::vector<double>& flat);
template <>
[[nodiscard]] PoseCovariance decode_sigma<PoseCovariance>(const std::vector<double>& flat);
template <>
[[nodiscard]] DeclaredSigma decode_sigma<DeclaredSigma>(const std::vector<double>& flat);
// The largest number of an uncertainty's flat layout (NaN if one is NaN,
// 0 if none); a PoseCovariance's largest standard deviation.
[[nodiscard]] double largest_sigma(const std::vector<double>& flat);

// A 4x4 transform, row-major (16): the flat form of poses and frames.
[[nodiscard]] std::vector<double> flat_pose(const Eigen::Isometry3d& pose);
[[nodiscard]] Eigen::Isometry3d pose_of_flat(const std::vector<double>& flat, std::size_t at = 0);

// The value of a V from its flat layout (decode(), without the variant).
template <typename V>
[[nodiscard]] V decode_as(const std::vector<double>& flat);

// ---- JSON -----------------------------------------------------------------------

// The value's named fields ({"normal": [x, y, z], "offset_m": d, ...}); the
// key of each field is the struct member's name. Non-finite numbers are the
// strings "inf", "-inf", "nan" (JSON has none).
[[nodiscard]] nlohmann::json value_json(const BeliefValue& value);
// The value from value_json's form (for readers of exported stores).
[[nodiscard]] std::optional<BeliefValue> value_from_json(BeliefType type, const nlohmann::json& j);

}  // namespace wpca::beliefs
