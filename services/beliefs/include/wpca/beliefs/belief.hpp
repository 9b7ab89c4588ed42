#pragma once
// A belief (thesis §3.2, §3.6.5, Appendix A.1): one entry of the robot's
// belief store. Plain value type: no DDS, no SQLite; idl/ converts it to the
// wire type wpca::msg::Belief and persistence.hpp to a table row.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/core/geometry.hpp"

namespace wpca::beliefs {

using BeliefId = std::uint32_t;  // 1..12 are the innate beliefs (Appendix A.1); 0 is "none"

// The same order as wpca::msg::BeliefType in idl/wpca.idl.
enum class BeliefType : std::uint8_t {
  Pose,        // value: 16 (4x4 row-major)
  Vector,      // value: 3
  Action,      // value: 1 (0 not active, 1 active)
  Fact,        // value: 1 (a flag, a count or a belief id)
  Image2,      // value: width, height; pixels in Belief::image
  Plane,       // e wr R2: normal(3), offset_m, centroid(3), area_m2
  Line,        // e wr R: point(3), direction(3)
  Point,       // e: position(3), corner kind
  PlanePair,   // [R x R] wr Z2: normal(3) of the first child, separation_m
  Corner,      // e wr [R x R] wr Z3: position(3), corner kind
  Cube,        // e wr Z2 wr R2 wr Z2 wr Z3: centre(3), size(3)
  WorldFrame,  // the adopted world frame: 16 (world_T_corner = identity, kept as robot_T_world at adoption)
  Cylinder,    // O wr R: axis_point(3), axis(3) (unit), radius_m, length_m, support (inliers merged: the merge weight)
};
inline constexpr int kBeliefTypeCount = 13;

// "POSE", "VECTOR", ... "WORLD_FRAME", "CYLINDER" (Appendix A spelling for the innate kinds).
[[nodiscard]] const char* type_name(BeliefType type);
[[nodiscard]] std::optional<BeliefType> parse_type(std::string_view name);

using geom::CornerKind;  // Unknown, Concave, Convex (core/geometry.hpp)
[[nodiscard]] const char* corner_kind_name(CornerKind kind);

// The same order as wpca::msg::BeliefFrame. Robot: before the world frame,
// the odometry frame (the start pose's robot frame, each observation placed
// by Algorithm 9's pose) when frames carry odometry, else that moment's robot
// frame (thesis §3.2.3); World: the adopted world frame.
enum class Frame : std::uint8_t { Robot, World };

// Where an adopted belief came from (fleet sharing, thesis §5.5; issue 10
// §2). The source robot is Belief::source_robot; this is the rest. A belief
// the robot observed itself has the default (source_id 0, no transform); a
// belief adopted from a peer's set has the id and revision it had in the
// peer's store and the transform that carried it into this robot's world
// frame (§5.5.2's B_T_A), with that transform's uncertainty.
struct Provenance {
  BeliefId source_id = 0;             // the belief's id in the source store; 0: not adopted
  std::uint32_t source_revision = 0;  // its revision there when it was adopted
  std::vector<double> transform;      // 16, row-major own_world_T_source_world; empty: none
  double transform_sigma_m = 0.0;     // the transform's translation sigma
  double transform_sigma_rad = 0.0;   // the transform's rotation sigma
  [[nodiscard]] bool adopted() const { return source_id != 0; }
  friend bool operator==(const Provenance&, const Provenance&) = default;
};

struct Belief {
  BeliefId id = 0;
  BeliefType type = BeliefType::Fact;
  std::string name;
  std::vector<double> value;        // layout by type (above)
  std::vector<double> uncertainty;  // Plane: (offset_m, normal_rad); Line/Point/Corner: (position_m); Cylinder: (radial_m, axis_rad); innate: as declared
  BeliefId parent = 0;
  std::vector<BeliefId> children;   // combined WPs name the beliefs they are made of
  std::string wp;                   // annotated WP string (wplang's ASCII printer)
  std::string source_robot;
  std::uint32_t revision = 0;       // bumped on every change
  std::uint32_t observations = 0;   // frames merged into it (0 for innate beliefs)
  Frame frame = Frame::World;
  std::uint64_t first_seq = 0, last_seq = 0;  // frames that first and last saw it
  std::vector<std::uint8_t> image;  // Image2: RGB bytes (width * height * 3); stays in the store
  Provenance provenance;            // adopted from a peer: where from (above)

  friend bool operator==(const Belief&, const Belief&) = default;
};

// One entry of the adoption ledger (issue 10 §2): a peer's belief, as it
// was when adopted, and the belief of this store it was added as or merged
// into. Adopting the same (source_robot, source_id) at the same or an older
// revision again is recognised and skipped, so a set adopted twice is not
// counted twice; a newer revision is revised in again.
struct AdoptedRecord {
  std::string source_robot;
  BeliefId source_id = 0;
  std::uint32_t source_revision = 0;
  BeliefId into = 0;  // the belief of this store
  friend bool operator==(const AdoptedRecord&, const AdoptedRecord&) = default;
};

// Everything beyond the beliefs that a store must keep to resume exactly:
// the BeliefStore's state, saved by BeliefDb with every frame.
struct StoreState {
  BeliefId next_id = 1;        // the id the next new belief gets
  bool has_last_seq = false;   // whether a frame was revised yet (seq 0 is a valid first frame)
  std::uint64_t last_seq = 0;  // the last frame revised into the store
  bool world_frame_known = false;
  // Once the world frame is known: the world frame from odometry's. Before:
  // the correction that walls seen again made to odometry (the beliefs'
  // frame from odometry's; BeliefStore::revise, RevisionConfig::register_*).
  Eigen::Isometry3d world_T_odom = Eigen::Isometry3d::Identity();
  bool operator==(const StoreState& o) const {
    return next_id == o.next_id && has_last_seq == o.has_last_seq && last_seq == o.last_seq && world_frame_known == o.world_frame_known &&
           world_T_odom.matrix() == o.world_T_odom.matrix();
  }
};

// Typed views of Belief::value (the caller checks the type).
[[nodiscard]] Eigen::Vector3d vec3(const Belief& b, std::size_t at = 0);
[[nodiscard]] Eigen::Isometry3d pose(const Belief& b);  // Pose, WorldFrame
[[nodiscard]] std::vector<double> pose_value(const Eigen::Isometry3d& pose);

}  // namespace wpca::beliefs
