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

#include "wpca/beliefs/belief_values.hpp"
#include "wpca/core/geometry.hpp"
#include "wpca/mapping/floor_map.hpp"

namespace wpca::beliefs {

using BeliefId = std::uint32_t;  // 1..12 are the innate beliefs (Appendix A.1); 0 is "none"


// "POSE", "VECTOR", ... "WORLD_FRAME", "CYLINDER" (Appendix A spelling for the innate kinds).
[[nodiscard]] const char* type_name(BeliefType type);
[[nodiscard]] std::optional<BeliefType> parse_type(std::string_view name);
// The IDL's spelling (wpca::msg::BeliefType): "BELIEF_POSE", ... "BELIEF_CYLINDER";
// the JSON exports use it (idl/README.md).
[[nodiscard]] const char* idl_type_name(BeliefType type);

[[nodiscard]] const char* corner_kind_name(CornerKind kind);

// The same order as wpca::msg::BeliefFrame. Robot: before the world frame,
// the odometry frame (the start pose's robot frame, each observation placed
// by Algorithm 9's pose) when frames carry odometry, else that moment's robot
// frame (thesis §3.2.3); World: the adopted world frame.
enum class Frame : std::uint8_t { Robot, World };
// The IDL's spelling (wpca::msg::BeliefFrame): "FRAME_ROBOT", "FRAME_WORLD".
[[nodiscard]] const char* idl_frame_name(Frame frame);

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
  // The other beliefs whose evidence is fused into it (issue 22 §2), each as
  // its origin "robot#id" (evidence_tokens below), sorted and unique. A
  // peer's belief whose evidence shares a token with this one's may hold the
  // same evidence: it is merged by covariance intersection, never counted
  // twice (adopt.cpp).
  std::vector<std::string> contributors;

  // The typed value. V must be the value type of `type` (else
  // std::logic_error: a bug of the caller).
  template <typename V>
  [[nodiscard]] V as() const {
    check_type(V::kType);
    return decode_as<V>(value_);
  }
  [[nodiscard]] BeliefValue typed() const { return decode(type, value_); }
  // Sets the value (and the type it is of).
  template <typename V>
  void set(const V& v) {
    type = V::kType;
    value_ = encode(BeliefValue{v});
  }
  void set(const BeliefValue& v) {
    type = type_of(v);
    value_ = encode(v);
  }
  // The uncertainty. Plane: PlaneSigma; Line/Point/PlanePair/Corner/Cube:
  // PositionSigma; Cylinder: CylinderSigma; WorldFrame: WorldFrameSigma;
  // Pose: PoseCovariance once moved; innate beliefs: DeclaredSigma.
  template <typename S>
  [[nodiscard]] S sigma() const {
    return decode_sigma<S>(uncertainty_);
  }
  template <typename S>
  void set_sigma(const S& s) {
    uncertainty_ = encode_sigma(s);
  }
  [[nodiscard]] bool has_sigma() const { return !uncertainty_.empty(); }
  // The largest sigma, whatever the kind (NaN if one is NaN; 0 if none): a
  // belief's uncertainty as one number (queries' `uncertainty`).
  [[nodiscard]] double largest_sigma() const;

  // The flat (wire) layout of the value and the uncertainty, for the
  // conversions only: the IDL (idl/), the SQLite rows (persistence), the
  // checks of numbers that came from a peer or a file (check_flat), and
  // listings that print every number. Everything else uses as/set above.
  [[nodiscard]] const std::vector<double>& flat_value() const { return value_; }
  [[nodiscard]] const std::vector<double>& flat_sigma() const { return uncertainty_; }
  void set_flat_value(std::vector<double> flat) { value_ = std::move(flat); }
  void set_flat_sigma(std::vector<double> flat) { uncertainty_ = std::move(flat); }
  // Same value and uncertainty, number for number.
  [[nodiscard]] bool same_numbers(const Belief& o) const { return value_ == o.value_ && uncertainty_ == o.uncertainty_; }

  friend bool operator==(const Belief&, const Belief&) = default;

 private:
  void check_type(BeliefType want) const;
  std::vector<double> value_;        // the value, flat: only belief_values.cpp knows the layout
  std::vector<double> uncertainty_;  // the uncertainty, flat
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
  // The pose filter's memory (thesis §5.4, Algorithm 9 predicts from the
  // odometry's own growth): the odometry covariance of the last motion
  // update, and how many frames in a row saw walls but matched none of the
  // map's (a robot moved without odometry: RevisionConfig::lost_after_frames)
  // since which frame: what those frames added is no landmark until a frame
  // matches the map again (a misplaced wall must not confirm itself).
  Eigen::Matrix3d odom_covariance = Eigen::Matrix3d::Zero();
  std::uint32_t unmatched_frames = 0;
  std::uint64_t unmatched_since_seq = 0;
  // The floor map (thesis §5.3, BeliefStore::floor_map), in the beliefs'
  // world frame: BeliefDb keeps it in its floor_map table (schema 7), written
  // by a commit only when it changed since the last one.
  mapping::FloorMap floor_map{};
  bool operator==(const StoreState& o) const {
    return next_id == o.next_id && has_last_seq == o.has_last_seq && last_seq == o.last_seq && world_frame_known == o.world_frame_known &&
           world_T_odom.matrix() == o.world_T_odom.matrix() && odom_covariance == o.odom_covariance && unmatched_frames == o.unmatched_frames &&
           unmatched_since_seq == o.unmatched_since_seq && floor_map == o.floor_map;
  }
};

// A belief's own origin, "robot#id": the robot that first held it and its id
// there (an adopted belief: source_robot and provenance.source_id; else
// source_robot and its id). The same belief has the same origin in every
// store it reaches.
[[nodiscard]] std::string origin_token(const Belief& b);
// The evidence a belief holds (sorted): its origin and its contributors.
[[nodiscard]] std::vector<std::string> evidence_tokens(const Belief& b);

// A Pose's or a WorldFrame's transform (identity for other types).
[[nodiscard]] Eigen::Isometry3d pose(const Belief& b);
// A transform's flat form (16, row-major): Provenance::transform, world_T_odom.
[[nodiscard]] inline std::vector<double> pose_value(const Eigen::Isometry3d& pose) { return flat_pose(pose); }

}  // namespace wpca::beliefs
