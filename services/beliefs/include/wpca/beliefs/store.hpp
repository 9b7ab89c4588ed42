#pragma once
// One robot's belief store (thesis §3.2, §3.6.4 Algorithm 4, §3.6.5): the
// innate beliefs of its .wp file, belief revision (Ψ match, Γ merge) of each
// frame's WP set, the world frame (§3.2.3), combination into higher WPs
// (§3.2.5) and shape queries. No DDS and no SQLite here: the DDS node and the
// persistence layer are adapters around this class (snapshot()/restore()).

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <variant>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "wpca/mapping/floor_map.hpp"
#include "wpca/beliefs/belief.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/core/wp_set.hpp"

namespace wpca::lang {
struct Program;
}  // namespace wpca::lang

namespace wpca::beliefs {

// Success or an Error (core's Expected has no void specialisation).
using Status = Expected<std::monostate>;

// Thresholds of Ψ (match) and of combination. The defaults are about twice
// what perception already merges within one frame (5°, 5 cm:
// perception::RansacConfig), so that a wall re-seen from another pose (RMS
// ~1 cm, normal error ~1-2° at 3 m, odometry drift) still matches, and small
// enough that the faces of the lab's furniture (>= 0.3 m apart, 90° apart)
// never merge with each other or with the walls behind them.
struct RevisionConfig {
  double plane_angle_deg = 10.0;   // Ψ_[R×R]: angle between normals
  double plane_offset_m = 0.10;    // Ψ_[R×R]: |d1 - d2|
  double line_angle_deg = 10.0;    // Ψ_R: angle between directions (either sign)
  double line_distance_m = 0.10;   // Ψ_R: distance of the new line's point from the old line
  double point_distance_m = 0.15;  // Ψ_E: a corner seen from two sides moves by a few cm; boxes' corners are >= 0.3 m apart
  // Ψ_O≀R (cylinders: pillars are landmarks): axes parallel (either sign),
  // the new axis point within this distance of the old axis line, radii
  // within this difference. A pillar fit from one side has its radius right
  // to a few cm; the atrium's pillars are metres apart.
  double cylinder_angle_deg = 5.0;
  double cylinder_distance_m = 0.10;
  double cylinder_radius_m = 0.05;
  // Combination (§3.2.5): "parallel" / "perpendicular" within this angle.
  double combine_angle_deg = 10.0;
  double min_pair_separation_m = 0.3;  // thinner than this is one slab (a table top's two sides), not a Z2 pair
  // A pair is local (§3.2.5: "opposite walls of a room"): its planes face
  // each other (normals towards the sensor: both centroids in front of the
  // other plane, a room) or turn their backs on each other (both behind: an
  // object's opposite faces), their extents overlap seen along the normal
  // (centroids apart in the plane by at most the sum of sqrt(area)), and they
  // are at most this far apart: a room (the thesis's atrium is ~12 x 5 m), or
  // an object (a box, a cabinet; a room seen from outside, across the next
  // room, is not one).
  double max_pair_separation_m = 15.0;
  double max_object_pair_separation_m = 2.5;
  // A corner lies within max(reach, extent_factor * sqrt(area)) of each of
  // its planes' centroids. The factor: perception sees walls as long low
  // strips (the Kinect looks 28° down), whose ends are ~1.3 sqrt(area) from
  // their centroid for a 1:3 strip; 1.5 leaves margin. 1 m lets small
  // box faces (0.1 m²) meet at their own corners and not at a wall 2 m away.
  double corner_reach_m = 1.0;
  double corner_extent_factor = 1.5;
  // Per-observation sigmas never below these: a perfect fit must not make a
  // belief infinitely certain (inverse-variance weights stay finite).
  double min_sigma_m = 0.005;
  double min_sigma_rad = 0.002;
  // Validation bounds (one frame); also what keeps one revise() bounded.
  std::size_t max_planes = 256;
  std::size_t max_lines = 1024;
  std::size_t max_points = 1024;
  std::size_t max_cylinders = 64;         // the WpSet's bound (idl/wpca.idl)
  double max_cylinder_radius_m = 50.0;    // a larger "cylinder" is a curved wall fit gone wrong
  // At most this many index candidates (the nearest) are examined per lookup (pair, corner,
  // cube partners of one changed belief): revise() stays flat in store size
  // even where the store is dense.
  std::size_t max_candidates = 64;
  // A world frame perception found is adopted by the frame that carries it
  // (replaying a recording). The BDI brain turns this off: a candidate is
  // kept pending and adopted by the AdoptWorldFrame command of state 14
  // (§3.6.7), or dropped by the next frame without one.
  bool adopt_world_frame_on_sight = true;
  // Before the world frame, each frame is placed in the odometry frame by
  // its odometry pose, corrected by the walls it sees again: turning in
  // place in 45° steps, the Create's rotation error (Table 3.1: ~1.1° per
  // step, 1 sigma) adds up to several degrees over a turn, enough to put
  // one wall in two places. Large (>= register_min_area_m2) vertical planes
  // are matched to odometry-frame beliefs within register_max_yaw_deg and
  // register_max_shift_m (their distances from the robot compared); the
  // yaw is their weighted median difference, the shift the least-squares
  // fit of their offsets. 0 degrees: odometry as it is.
  double register_max_yaw_deg = 8.0;
  double register_max_shift_m = 0.15;
  double register_min_area_m2 = 0.5;
  // Landmark localization once the world frame is known (thesis §5.4,
  // Algorithms 9-12): the pose belief is an EKF. Motion updates predict
  // (Algorithm 9, with the odometry's own noise); every frame corrects from
  // the map's landmarks it sees again: upright planes (walls, furniture
  // faces) as line constraints on the floor with their orientation, corners
  // and cylinders (pillars) as range-and-bearing constraints (the range is
  // Algorithm 10's circle). Correspondences (Ψ/τ, Algorithm 11) are the
  // nearest landmark within a Mahalanobis gate; all of a frame's constraints
  // are combined by their variances in one update (Algorithm 12's optimal
  // estimate, generalised to constraints that bind one direction).
  bool localize = true;
  double localize_min_area_m2 = 0.3;   // smaller planes are no landmarks (a chair's back, a fragment)
  // Nor are upright planes narrower than this across the floor: a pillar
  // seen as a plane is a tall, narrow facet (a 0.3 m pillar's facet is under
  // 0.4 m wide) whose line turns with the viewpoint, so it would pull the
  // pose wherever the robot looks from.
  double localize_min_wall_width_m = 0.5;
  // Two map walls that both explain a wall in view, parallel and this close:
  // one wall mapped twice (localize(): the nearer is taken). Farther apart,
  // two walls (a corridor's sides are 1.5 m apart): none.
  double localize_duplicate_wall_m = 0.3;
  double localize_max_angle_deg = 15.0;  // Ψ: a plane's normal within this of the landmark's (beyond the gate's)
  double localize_gate_sigmas = 3.0;   // τ: a correspondence lies within this many sigmas of the prediction
  // A plane observation's noise: its fit (RMS over sqrt(support), at least
  // these) plus the landmark's own sigma.
  double localize_offset_sigma_m = 0.01;
  double localize_normal_sigma_rad = 0.00873;  // 0.5°
  double localize_point_sigma_m = 0.03;        // a corner or a pillar's axis, seen from one side
  int localize_iterations = 3;                  // the update re-linearised about its estimate (yaw couples)
  // Adopting the world frame: the pose's sigma starts from the corner fit's,
  // at least these.
  double adopt_sigma_m = 0.01, adopt_sigma_rad = 0.00873;
  // Lost (§3.7: rediscovery): this many frames in a row that see at least
  // two landmark-sized upright planes and match none of the map's makes the
  // robot lost; its covariance is then inflated to lost_sigma_m /
  // lost_sigma_rad (lost() in the plans: above lost_threshold_m).
  // A frame counts only when a wall of the map should be in view (its
  // centroid within this range and half field of view, the robot in front of
  // it): walls of a room entered for the first time are new, not wrong.
  std::uint32_t lost_after_frames = 3;
  double localize_expect_range_m = 4.5, localize_expect_half_fov_rad = 0.6;
  double lost_sigma_m = 10.0, lost_sigma_rad = 3.14159;
};

// One frame for revision: the WP set perception found (robot frame) and the
// odometry pose of the robot at that frame.
struct Observation {
  std::string robot_id;
  std::uint64_t seq = 0;
  wp::WpSet wps;
  bool has_odometry = false;
  Eigen::Isometry3d odom_T_robot = Eigen::Isometry3d::Identity();
  // The frame's registered RGB image (3 bytes a pixel, row-major) when the
  // frame carries the world frame: it becomes the world frame image, belief
  // 11 (§3.6.5), which sharing matches between robots. Empty: none.
  int rgb_width = 0, rgb_height = 0;
  std::vector<std::uint8_t> rgb;
  // The camera that took it, so that another robot can find the corner in
  // the image (§5.5.1): the pinhole intrinsics of the depth camera the RGB
  // is registered to, and its mount. Belief 11 then holds [width, height,
  // fx, fy, cx, cy, camera_T_world (16, row-major)], camera_T_world =
  // robot_T_camera⁻¹ · robot_T_world of the adopted corner. fx = 0: unknown
  // (belief 11 keeps [width, height]).
  double rgb_fx = 0.0, rgb_fy = 0.0, rgb_cx = 0.0, rgb_cy = 0.0;
  Eigen::Isometry3d robot_T_camera = Eigen::Isometry3d::Identity();
};

struct Change {
  enum class Kind : std::uint8_t { Added, Merged, Updated, Removed };  // wpca::msg::ChangeKind order
  BeliefId id = 0;
  Kind kind = Kind::Added;
  friend bool operator==(const Change&, const Change&) = default;
};
[[nodiscard]] const char* change_kind_name(Change::Kind kind);

// What one revise() (or assert_belief()) did: the BeliefUpdate message.
struct FrameReport {
  std::uint64_t seq = 0;
  bool duplicate = false;  // seq <= the last revised seq: ignored, store untouched
  std::size_t wps_in = 0;  // planes + lines + points + cylinders in
  std::size_t added = 0, merged = 0, removed = 0, updated = 0;
  std::vector<Change> changes;  // one per belief id, by id
  bool world_frame_known = false;
  std::size_t belief_count = 0;
  // Landmark localization (RevisionConfig::localize) in this frame: how
  // many constraints corrected the pose, by how much, and whether the
  // robot became lost here.
  std::size_t landmarks_matched = 0;
  double correction_m = 0.0, correction_rad = 0.0;
  bool lost = false;
  // The floor map after this frame (FloorMap::free_area_m2, boundary_length_m).
  double floor_free_m2 = 0.0, floor_boundary_m = 0.0;
  // Why the robot became lost here, or how relocalizing went (a lost
  // robot's adopt_world_frame); empty when there is nothing to say.
  std::string note;
  friend bool operator==(const FrameReport&, const FrameReport&) = default;
};

// What the executor asks of the store in one cycle (the belief-changing
// actions of the plans, thesis §3.6.7 and Appendix A.1).
enum class StoreCommand : std::uint8_t {
  Nothing,          // state 13: "Do Nothing" (still one acknowledged cycle)
  ForgetNonFloor,   // even states: drop the robot-frame WPs but the floor (only it stays fixed as the robot moves)
  FindFloor,        // belief 9's floor confirmed: its uncertainty from the plane's, gravity (2) = -its normal
  AdoptWorldFrame,  // state 14: adopt the pending world frame (Algorithm 7, §3.2.3)
  SetPlanDone,      // belief 12
  CombineWps,       // belief 5 / 10: combine every plane into higher WPs (§3.2.5)
  ExtendWps,        // belief 4: merge plane beliefs that now match each other (Ψ), then combine
  Terminate,        // belief 7
};
[[nodiscard]] const char* store_command_name(StoreCommand command);

struct QueryResult {
  std::vector<Belief> matches;  // by id, at most max_results
  std::size_t total_matches = 0;
};

// A query over beliefs held outside a store (the executor's copy of one,
// executor::BeliefView): BeliefStore::query's answer for a store holding
// exactly `beliefs` and no registered queries, from the same evaluation.
// `*`, a WP pattern, or a pattern with `where` (names in it, such as
// gravity, are resolved among `beliefs`); a name is an Error (NotFound: no
// query is registered). config: the thresholds `where` compares with
// (combine_angle_deg for perp/parallel, point_distance_m for ==), the
// store's own when it has other ones. max_results 0: all.
[[nodiscard]] Expected<QueryResult> query_beliefs(const std::map<BeliefId, Belief>& beliefs, std::string_view text,
                                                  const RevisionConfig& config = {}, std::size_t max_results = 0);

// StoreState (what persistence keeps beside the beliefs) is in belief.hpp.

// --- fleet sharing: adopting a peer's belief set (thesis §5.5; issue 10 §2) ---

// Bounds of one foreign belief: those of wpca::msg::Belief (idl/wpca.idl)
// and of the world frame image (2 Mpx RGB, the DepthFrame bound).
inline constexpr std::size_t kMaxValues = 32, kMaxUncertainties = 9, kMaxChildren = 32, kMaxWpChars = 1024, kMaxNameChars = 64;
inline constexpr std::size_t kMaxImageBytes = 2097152u * 3u;  // 6 MiB
inline constexpr BeliefId kInnateCount = 12;                  // beliefs 1..12 (§3.6.5, Appendix A.1)
inline constexpr BeliefId kWorldFrameImageId = 11;            // belief 11: the world frame image (IMAGE2)

// A peer's belief on its own, before anything is done with it: type, value
// size for the type, finite numbers (uncertainties of the innate kinds may
// be inf: "unknown"), the sequence bounds above, an IMAGE2's bytes =
// width * height * 3, a WP that parses and whose group structure is the
// type's (type_signature), unit normals and directions, a sane provenance.
// The Error names the belief id and the field: "belief 17: value[2] is not finite (nan)".
[[nodiscard]] Status check_foreign(const Belief& belief);

// How to adopt a peer's set.
struct Adoption {
  std::string source_robot;  // the peer whose store the set is (not this store's robot)
  Eigen::Isometry3d own_world_T_source_world = Eigen::Isometry3d::Identity();  // §5.5.2's B_T_A (sharing finds it)
  double transform_sigma_m = 0.0, transform_sigma_rad = 0.0;  // its uncertainty (1 sigma)
  // The innate kinds are the robot's own (§3.6.5) and never taken, except
  // belief 11, the world frame image, when this is set (§5.5.1: B acquires A's image).
  bool take_world_frame_image = false;
  std::size_t max_beliefs = 1u << 20;  // a larger set is refused (1M; a store holds 100k+)
};

struct SkippedBelief {
  BeliefId source_id = 0;
  std::string reason;
  friend bool operator==(const SkippedBelief&, const SkippedBelief&) = default;
};

// What one adopt() did.
struct AdoptReport {
  std::string source_robot;
  std::size_t received = 0;                     // beliefs in the set
  std::size_t added = 0, merged = 0, updated = 0;  // by foreign belief (several may merge into one)
  std::vector<SkippedBelief> skipped;           // by source id, with the reason
  std::vector<AdoptedRecord> adopted;           // the ledger entries this adoption wrote (for BeliefDb::commit_adoption)
  FrameReport changes;                          // the store's changes by id (the BeliefUpdate), seq = the store's last frame
  friend bool operator==(const AdoptReport&, const AdoptReport&) = default;
};

class BeliefStore {
 public:
  explicit BeliefStore(std::string robot_id, RevisionConfig config = {});
  ~BeliefStore();
  BeliefStore(BeliefStore&&) noexcept;
  BeliefStore& operator=(BeliefStore&&) noexcept;
  BeliefStore(const BeliefStore&);
  BeliefStore& operator=(const BeliefStore&);

  // A store holding the program's innate beliefs and queries (load_innate).
  [[nodiscard]] static Expected<BeliefStore> from_program(std::string robot_id, const lang::Program& program, RevisionConfig config = {});
  // The `belief` declarations become beliefs 1..N in declaration order
  // (Appendix A.1); the `query` declarations become named queries. Only on
  // an empty store; on error the store is unchanged.
  [[nodiscard]] Status load_innate(const lang::Program& program);

  // Algorithm 4 (§3.6.4) for one frame, then combination (§3.2.5).
  [[nodiscard]] Expected<FrameReport> revise(const Observation& observation);
  [[nodiscard]] Status validate(const Observation& observation) const;
  // One plan action on the store, as cycle `seq` (a seq already done is a
  // duplicate: nothing changes). AdoptWorldFrame without a pending world
  // frame is an Error (NotFound) and changes nothing.
  [[nodiscard]] Expected<FrameReport> apply(StoreCommand command, std::uint64_t seq);
  // Whether the last frame carried a world frame not adopted yet.
  [[nodiscard]] bool world_frame_pending() const;
  // The floor map (thesis §5.3): every frame's floor scan laid in at its
  // localized pose, once the world frame is known (and the robot not lost).
  [[nodiscard]] const mapping::FloorMap& floor_map() const;
  // The motion update (Algorithm 9's result, §5.4.1): the robot pose belief
  // (1) from odometry, in the world frame once it is known (else the
  // odometry frame), its uncertainty the 3x3 (x, y, yaw) covariance.
  [[nodiscard]] Expected<FrameReport> motion_update(std::uint64_t seq, const Eigen::Isometry3d& odom_T_robot, const Eigen::Matrix3d& covariance);
  // The uncertainty level the plans' known()/uncertain() compare with a threshold:
  // the largest entry (a 9-entry covariance: sqrt of its largest diagonal
  // entry); infinite for a belief without uncertainty numbers.
  [[nodiscard]] static double uncertainty_level(const Belief& belief);
  // A belief another participant proposes (fleet sharing): validated, then
  // merged like an observation of its kind (planes, lines, points), or added
  // (combined and innate kinds replace the value of the belief with that id).
  [[nodiscard]] Expected<FrameReport> assert_belief(const Belief& proposal, std::string_view from_robot);

  // Adopts a peer's belief set (thesis §5.5; issue 10 §2). The whole set is
  // validated first (check_foreign, unique ids, the Adoption itself); on any
  // error nothing changes. Then each world-frame PLANE, LINE, POINT and CYLINDER
  // of the peer is carried into this world frame by own_world_T_source_world,
  // its uncertainty grown by the transform's (variances add; the rotation
  // sigma times the distance from the peer's origin for positions), and
  // revised in like an observation (Algorithm 4, §3.6.4: Ψ match, Γ merge):
  // a match merges into this store's belief (its id, source_robot and
  // provenance stay; observations grow by the peer's count, revision bumps),
  // else it is added with full provenance. Combined WPs (PLANE_PAIR, CORNER,
  // CUBE) are re-derived here from the adopted planes (§3.2.5), the peer's
  // are skipped; so are its innate beliefs (1..12, innate kinds; belief 11
  // is taken when asked), its WORLD_FRAME and its robot-frame beliefs. A
  // belief already in the ledger at this revision or newer is skipped: the
  // same set twice changes nothing. Needs this store's world frame (§3.2.3).
  [[nodiscard]] Expected<AdoptReport> adopt(const std::vector<Belief>& foreign, const Adoption& how);
  // The adoption ledger, by (source robot, source id).
  [[nodiscard]] std::vector<AdoptedRecord> adopted() const;

  // `*`, a registered query's name, a WP pattern, or a pattern with `where`
  // constraints. max_results 0: all.
  [[nodiscard]] Expected<QueryResult> query(std::string_view text, std::size_t max_results = 0) const;
  [[nodiscard]] std::vector<std::string> query_names() const;

  [[nodiscard]] const Belief* find(BeliefId id) const;
  [[nodiscard]] const Belief* find(std::string_view name) const;
  [[nodiscard]] std::vector<Belief> all() const;  // by id
  [[nodiscard]] std::vector<BeliefId> ids_of(BeliefType type) const;  // by id
  [[nodiscard]] std::size_t size() const;
  [[nodiscard]] const std::string& robot_id() const;
  [[nodiscard]] bool world_frame_known() const;
  [[nodiscard]] const RevisionConfig& config() const;

  // Persistence: the beliefs and the state; restore() replaces both and
  // rebuilds every index, so that revising afterwards behaves exactly as if
  // the store had never stopped. Named queries and config are kept.
  [[nodiscard]] std::vector<Belief> snapshot() const { return all(); }
  [[nodiscard]] StoreState state() const;
  [[nodiscard]] Status restore(std::vector<Belief> beliefs, const StoreState& state, std::vector<AdoptedRecord> adopted = {});

  [[nodiscard]] nlohmann::json to_json() const;
  [[nodiscard]] std::string describe() const;  // one line per belief

 struct Impl;  // opaque: the indexes live in src/

 private:
  std::unique_ptr<Impl> impl_;
};

// One belief as JSON (non-finite numbers as "inf", "-inf", "nan"; images as
// their byte count): the rows of BeliefStore::to_json() and of `wpca query --json`.
[[nodiscard]] nlohmann::json to_json(const Belief& belief);

// The group structure of a WP (its WpTree levels, leaves first, annotations
// and tags ignored, R x R read as R2, leading `e` fibers dropped): "R2" for a
// plane, "R2 wr Z3" for a corner. Error: the text is not one WP expression.
[[nodiscard]] Expected<std::string> wp_signature(std::string_view wp_text);
// The signature every belief of `type` has ("" for the innate kinds).
[[nodiscard]] const char* type_signature(BeliefType type);

}  // namespace wpca::beliefs
