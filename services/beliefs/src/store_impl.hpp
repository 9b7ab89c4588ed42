#pragma once
// BeliefStore internals: the beliefs, the indexes over them, and the helpers
// the revision, combination and query sources share.

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "wpca/beliefs/store.hpp"
#include "wpca/wplang/ast.hpp"

namespace wpca::beliefs {

// Hash cells: up to four small signed integers packed into 64 bits.
using CellKey = std::uint64_t;
[[nodiscard]] inline CellKey pack(long a, long b, long c, long d = 0) {
  auto u = [](long v) { return static_cast<std::uint64_t>(std::clamp(v, -32767L, 32767L) + 32768L) & 0xffffu; };
  return u(a) | (u(b) << 16) | (u(c) << 32) | (u(d) << 48);
}

// A normal cell (components in [-4, 4]) and a spatial cell in one key.
[[nodiscard]] inline CellKey pack_normal_space(long nx, long ny, long nz, long sx, long sy, long sz) {
  auto n = [](long v) { return static_cast<std::uint64_t>(std::clamp(v, -8L, 7L) + 8L) & 0xfu; };
  auto c = [](long v) { return static_cast<std::uint64_t>(std::clamp(v, -65535L, 65535L) + 65536L) & 0x1ffffu; };
  return n(nx) | (n(ny) << 4) | (n(nz) << 8) | (c(sx) << 12) | (c(sy) << 29) | (c(sz) << 46);
}

// cell -> belief ids, each cell's ids sorted, so that every lookup visits
// candidates in id order whatever the history of inserts (restore() then
// revise() must choose exactly what an uninterrupted store chooses).
class CellIndex {
 public:
  void insert(CellKey key, BeliefId id) {
    auto& v = cells_[key];
    v.insert(std::lower_bound(v.begin(), v.end(), id), id);
  }
  void erase(CellKey key, BeliefId id) {
    auto it = cells_.find(key);
    if (it == cells_.end()) return;
    auto& v = it->second;
    auto at = std::lower_bound(v.begin(), v.end(), id);
    if (at != v.end() && *at == id) v.erase(at);
    if (v.empty()) cells_.erase(it);
  }
  [[nodiscard]] const std::vector<BeliefId>* at(CellKey key) const {
    auto it = cells_.find(key);
    return it == cells_.end() ? nullptr : &it->second;
  }
  void clear() { cells_.clear(); }

 private:
  std::unordered_map<CellKey, std::vector<BeliefId>> cells_;
};

// Normals (unit vectors) are bucketed by their components in cubes of this
// size: a normal within angle a of another is at chord 2 sin(a/2) from it,
// so the ±r neighbourhood with r = ceil(chord / cell) holds every match.
inline constexpr double kNormalCell = 0.25;
inline constexpr double kOffsetCell_m = 0.25;  // plane offsets (Ψ lookups)
inline constexpr double kLineCell_m = 1.0;     // a line's foot point (closest to the origin)
inline constexpr double kPointCell_m = 0.5;    // point and corner positions
inline constexpr double kCylinderCell_m = 1.0; // a cylinder axis's foot point (closest to the origin)
// Combination partners are looked up among planes whose centroids lie in the
// 3x3x3 spatial cells of this size around the changed plane's: a corner's
// planes are within 2 x kMaxReach_m of each other, a pair's within one cell.
inline constexpr double kSpaceCell_m = 10.0;
inline constexpr double kMaxReach_m = kSpaceCell_m / 2;

[[nodiscard]] inline long cell(double x, double size) { return static_cast<long>(std::floor(x / size)); }
[[nodiscard]] inline int normal_radius(double angle_rad) {
  return std::max(1, static_cast<int>(std::ceil(2.0 * std::sin(angle_rad / 2.0) / kNormalCell)));
}

struct NamedQuery {
  lang::WpExpr wp;
  lang::Expr where;
  bool has_where = false;
};

struct BeliefStore::Impl {
  std::string robot_id;
  RevisionConfig config;

  std::map<BeliefId, Belief> beliefs;
  StoreState state;
  std::unordered_map<std::string, BeliefId> by_name;
  std::array<std::set<BeliefId>, kBeliefTypeCount> by_type;
  std::unordered_map<std::string, std::set<BeliefId>> by_signature;

  CellIndex plane_by_normal_offset;  // (normal cell, offset cell): Ψ_[R×R]
  CellIndex plane_by_normal;         // (normal cell, spatial cell of the centroid): pair and corner partners
  CellIndex line_foot;            // Ψ_R
  CellIndex point_position;       // Ψ_E (points)
  CellIndex cylinder_foot;        // Ψ_O≀R: the axis's foot point
  std::unordered_map<BeliefId, std::vector<BeliefId>> pairs_of;  // plane -> its plane pairs (sorted): cube partners
  // Combined beliefs: (type, sorted children) -> id, and child -> combined ids.
  std::map<std::pair<BeliefType, std::vector<BeliefId>>, BeliefId> combo_by_children;
  std::unordered_map<BeliefId, std::set<BeliefId>> combos_of;

  std::map<std::string, NamedQuery> queries;
  // The floor map (§5.3, in the world frame) is state.floor_map: persisted and restored with the state.
  // The last frame's world frame when adopt_world_frame_on_sight is off.
  std::optional<Observation> pending_world_frame;
  std::optional<Eigen::Isometry3d> pending_placement;  // where its WPs were placed in the odometry frame

  // The adoption ledger (fleet sharing): (source robot, source id) -> record.
  std::map<std::pair<std::string, BeliefId>, AdoptedRecord> adopted;

  // Set while adopt() merges a peer's belief (issue 22 §2). When the
  // evidence it holds and the matched belief's share a token, the
  // peer's estimate may already hold this one's evidence (it adopted it
  // before, or both have it from a third robot), and nothing says how much.
  // It is then fused by covariance intersection (Julier & Uhlmann 1997),
  // which never counts shared evidence twice, not by the inverse-variance
  // merge of independent observations; the observation count is the larger
  // of the two, not their sum; and a merge that changes nothing is no change
  // (no revision, so the peer does not fetch it back). Evidence of robots
  // apart is independent: merged as observations are, the counts added.
  // `merged_changed` says whether the last merge changed the belief.
  struct PeerEvidence {
    std::uint32_t observations = 1;
    std::vector<std::string> tokens;  // the evidence the peer's belief holds (evidence_tokens), sorted
  };
  std::optional<PeerEvidence> peer_evidence;
  bool merged_changed = false;
  // Whether a merge into `b` is of shared evidence (above).
  [[nodiscard]] bool shared_evidence(const Belief& b) const;
  // The end of a merge: under peer_evidence, a merge that left the belief as
  // it was (`before`) is undone without a revision; else modify_end(Merged).
  void finish_merge(BeliefId id, const std::optional<Belief>& before);

  // The changes of the operation under way, consolidated per id.
  std::map<BeliefId, Change::Kind> changes;

  // --- bookkeeping (store.cpp)
  void index(const Belief& b);
  void unindex(const Belief& b);
  void rebuild_indexes();
  BeliefId add(Belief b);            // assigns the id, indexes, records Added
  void remove(BeliefId id);          // unindexes, records Removed
  Belief& modify_begin(BeliefId id);  // unindexes; the caller changes it and calls modify_end
  void modify_end(BeliefId id, Change::Kind kind);
  void note(BeliefId id, Change::Kind kind);
  FrameReport finish(std::uint64_t seq, std::size_t wps_in);
  std::string report_note;  // FrameReport::note of the report finish() makes next
  const Belief* named(const std::string& name, BeliefId fallback_id) const;
  void set_innate(const std::string& name, BeliefId fallback_id, const BeliefValue& value);
  // An IMAGE2 belief's pixels (value: width, height[, fx, fy, cx, cy, camera_T_world]).
  void set_image(const std::string& name, BeliefId fallback_id, const Image2Value& value, const std::vector<std::uint8_t>& rgb);

  // --- revision (revise.cpp)
  BeliefId revise_plane(const wp::Plane& plane, Frame frame, std::uint64_t seq, const std::string& source);
  // The same with the observation's sigmas given (offset_m, normal_rad): adopted beliefs bring their own.
  // `pose_part`: how much of them the placing pose contributes (see correlated_floor in revise.cpp).
  BeliefId revise_plane(const wp::Plane& plane, double sigma_d, double sigma_n, Frame frame, std::uint64_t seq,
                        const std::string& source, const PlaneSigma& pose_part = {});
  BeliefId revise_line(const Eigen::Vector3d& point, const Eigen::Vector3d& direction, double sigma_m, Frame frame,
                       std::uint64_t seq, const std::string& source);
  BeliefId revise_point(const Eigen::Vector3d& position, double sigma_m, CornerKind kind, Frame frame, std::uint64_t seq,
                        const std::string& source, double pose_part_m = 0);
  // A cylinder O ≀ R in `frame` (already transformed into it), with its
  // sigmas (radial_m, axis_rad): merged into the matching belief or added.
  BeliefId revise_cylinder(const wp::Cylinder& c, double sigma_m, double sigma_rad, Frame frame, std::uint64_t seq,
                           const std::string& source);
  // Ψ_O≀R: the best matching cylinder belief in `frame` (0: none), `exclude` skipped.
  BeliefId match_cylinder(const wp::Cylinder& c, Frame frame, BeliefId exclude = 0) const;

  // Ψ_[R×R]: the best matching plane belief in `frame` (0: none), `exclude` skipped.
  BeliefId match_plane(const Eigen::Vector3d& normal, double offset_m, Frame frame, BeliefId exclude = 0) const;
  Expected<FrameReport> revise(const Observation& o, bool adopt_pending);
  // At adoption (DESIGN.md §3, "Frames"): every odometry-frame WP belief
  // carried into the world frame by world_T_odom (ids kept); the combined
  // ones re-derived from the carried planes.
  void reexpress_in_world(const Eigen::Isometry3d& world_T_odom, std::uint64_t seq);
  // Before the world frame: odometry's placement of a frame corrected by the
  // large vertical planes it sees again (DESIGN.md §3, "Frames").
  Eigen::Isometry3d register_in_odometry_frame(const wp::WpSet& wps, const Eigen::Isometry3d& odom_T_robot) const;

  // --- localization (localize.cpp, thesis §5.4): the pose belief as an EKF.
  struct Localized {
    Eigen::Isometry3d world_T_robot = Eigen::Isometry3d::Identity();
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    std::size_t walls_seen = 0;  // landmark-sized upright planes in the frame
    std::size_t matched = 0;     // correspondences that corrected the pose
    std::size_t walls_matched = 0;  // of them, those matched to a wall of the map
    std::size_t expected = 0;       // fewer than half matched: the map's walls that should have been in view
    double correction_m = 0, correction_rad = 0;
  };
  // How a frame's floor scan, placed at world_T_robot, sits on the floor map
  // (§5.3: the floor map is a map too): its floor cells on known free floor,
  // its wall and obstacle edges `deep_m` (0.15 m, §5.3.2.4's jump edge, or
  // more for an uncertain pose) deep inside free floor.
  struct FloorAgreement {
    std::size_t cells = 0, on_free = 0, edges = 0, deep = 0;
    // Most of the frame's floor off the map's free floor (on a wall, in the unknown beyond one).
    [[nodiscard]] bool floor_off_map() const { return cells >= 50 && 10 * on_free < 7 * cells; }
    // A wall or an obstacle in view where the map saw open floor all round.
    [[nodiscard]] bool walls_on_free_floor() const { return edges >= 10 && 5 * deep > edges; }
  };
  [[nodiscard]] FloorAgreement floor_agreement(const wp::FloorScan& scan, const Eigen::Isometry3d& world_T_robot, double deep_m = 0.15) const;
  // Algorithms 10-12: the predicted pose corrected by the landmarks the frame sees again.
  [[nodiscard]] Localized localize(const wp::WpSet& wps, const Eigen::Isometry3d& predicted, const Eigen::Matrix3d& covariance) const;
  // Algorithm 9: the world pose's covariance after the odometry moved from
  // odom_before to odom_after (its covariance now odom_covariance_after).
  [[nodiscard]] Eigen::Matrix3d predict_pose(const Eigen::Isometry3d& odom_before, const Eigen::Isometry3d& odom_after,
                                             const Eigen::Matrix3d& odom_covariance_after, const Eigen::Matrix3d& covariance) const;
  [[nodiscard]] Eigen::Matrix3d pose_covariance() const;  // the pose belief's (lost if it has none)
  // A lost robot's pose again (§3.7: rediscovery) from the corner its frame
  // sees: which of the map's concave corners it is, told by the frame's other
  // walls and pillars; an Error when none fits or several fit equally.
  struct Relocalized {
    Eigen::Isometry3d world_T_robot = Eigen::Isometry3d::Identity();
    int score = 0;            // the frame's walls and pillars on the map's
    std::size_t corners = 0;  // the distinct hypotheses weighed
  };
  [[nodiscard]] Expected<Relocalized> relocalize(const wp::WpSet& wps) const;
  [[nodiscard]] bool lost(const Eigen::Matrix3d& covariance) const;
  // The filter lives in the pose belief (1): a store without one (a bare
  // store, a replay without a robot program) keeps odometry as it is.
  [[nodiscard]] bool has_pose_belief() const {
    const Belief* pose = named("robot_pose", 1);
    return pose && pose->type == BeliefType::Pose;
  }
  void set_pose(const Eigen::Isometry3d& world_T_robot, const Eigen::Matrix3d& covariance);

  // --- combination (combine.cpp): over the planes changed by this operation.
  void combine(const std::set<BeliefId>& changed_planes, std::uint64_t seq);
};

// --- shared helpers (wp.cpp)
[[nodiscard]] std::string num(double x);  // at most 4 decimals, no trailing zeros
[[nodiscard]] std::string tuple(const Eigen::Vector3d& v);
[[nodiscard]] std::string plane_wp(const Eigen::Vector3d& normal, const Eigen::Vector3d& centroid, Frame frame);
[[nodiscard]] std::string line_wp(const Eigen::Vector3d& point, const Eigen::Vector3d& direction, Frame frame);
[[nodiscard]] std::string point_wp(const Eigen::Vector3d& position, Frame frame);
[[nodiscard]] std::string pair_wp(const Eigen::Vector3d& normal);
[[nodiscard]] std::string corner_wp(const Eigen::Vector3d& position, Frame frame);
[[nodiscard]] std::string cube_wp(const Eigen::Vector3d& centre, Frame frame);
[[nodiscard]] std::string cylinder_wp(const Eigen::Vector3d& axis_point, const Eigen::Vector3d& axis, double radius_m, double length_m,
                                      Frame frame);
[[nodiscard]] std::string world_frame_wp();
[[nodiscard]] std::string signature_of(const lang::WpExpr& wp);
[[nodiscard]] inline std::size_t value_size(BeliefType type) { return flat_size(type); }

// Plane belief views.
[[nodiscard]] inline Eigen::Vector3d plane_normal(const Belief& b) { return b.as<PlaneValue>().normal; }
[[nodiscard]] inline double plane_offset(const Belief& b) { return b.as<PlaneValue>().offset_m; }
[[nodiscard]] inline Eigen::Vector3d plane_centroid(const Belief& b) { return b.as<PlaneValue>().centroid; }
[[nodiscard]] inline double plane_area(const Belief& b) { return b.as<PlaneValue>().area_m2; }
[[nodiscard]] inline double plane_extent(const Belief& b) { return b.as<PlaneValue>().extent_m(); }
// Cylinder belief views.
[[nodiscard]] inline Eigen::Vector3d cylinder_point(const Belief& b) { return b.as<CylinderValue>().axis_point; }
[[nodiscard]] inline Eigen::Vector3d cylinder_axis(const Belief& b) { return b.as<CylinderValue>().axis; }
[[nodiscard]] inline double cylinder_radius(const Belief& b) { return b.as<CylinderValue>().radius_m; }
[[nodiscard]] inline double cylinder_length(const Belief& b) { return b.as<CylinderValue>().length_m; }
[[nodiscard]] inline double cylinder_support(const Belief& b) { return b.as<CylinderValue>().support; }
// A cylinder belief as a percept (for revision: asserted, adopted); rms_m from the radial sigma.
[[nodiscard]] inline wp::Cylinder cylinder_of(const Belief& b) {
  const auto v = b.as<CylinderValue>();
  wp::Cylinder c;
  c.axis_point = v.axis_point;
  c.axis = v.axis;
  c.radius_m = v.radius_m;
  c.length_m = v.length_m;
  c.support = static_cast<std::size_t>(std::clamp(v.support, 1.0, 1e15));
  c.rms_m = b.sigma<CylinderSigma>().radial_m;
  return c;
}
[[nodiscard]] inline Eigen::Vector3d axis_foot(const Eigen::Vector3d& p, const Eigen::Vector3d& d) { return p - p.dot(d) * d; }
[[nodiscard]] inline double deg(double d) { return d * M_PI / 180.0; }

}  // namespace wpca::beliefs
