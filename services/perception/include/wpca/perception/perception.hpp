#pragma once
// Perception: depth frame -> WP set (thesis §3.6.3, Algorithm 3; §3.7.1).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "wpca/perception/types.hpp"
#include "wpca/robot/frame.hpp"
#include "wpca/core/expected.hpp"

namespace wpca::perception {

// Eq. 3.1 back-projection with the camera's distortion removed, then
// robot_T_camera (belief 6); pixels without depth stay NaN.
[[nodiscard]] Cloud back_project(const robot::DepthFrame& frame, bool to_robot_frame = true);

// Which points RANSAC sees. The thesis keeps 72,363 of a frame's 217,088
// points (§3.7.1): exactly every 3rd point of the 512x424 frame in row-major
// order, 1/3. This project's default keeps every 3rd pixel in u and in v,
// 1/9 (not the thesis's ratio); bench/README.md measures both.
enum class Subsample {
  Grid,    // every n-th pixel in u and v: 1/n² of the points (default, n = 3: 1/9)
  Raster,  // every n-th pixel in row-major order: 1/n (n = 3: the thesis's 1/3, §3.7.1)
};

struct RansacConfig {
  double distance_threshold_m = 0.02;
  int max_iterations = 500;
  int max_planes = 8;
  std::size_t min_support = 800;   // smallest plane kept (points)
  int subsample = 3;               // n of `subsample_mode`; 1 keeps every point
  Subsample subsample_mode = Subsample::Grid;
  double merge_angle_deg = 5.0;    // duplicate planes: similar normal ...
  double merge_offset_m = 0.05;    // ... and similar distance (Algorithm 3 line 12)
};

// Sequential plane extraction with PCL's RANSAC (SACSegmentation, plane
// model); each plane refit by SVD of its inliers. Deterministic.
[[nodiscard]] std::vector<Plane> ransac_planes(const Cloud& cloud, const RansacConfig& config = {});

// The organized segmenter (CAPE-like: Proença & Gao, IROS 2018). Depth noise
// grows with the square of the range: sigma(z) = noise_sigma0_m +
// b * z², z the range in metres (Kinect v1: Khoshelham & Elberink 2012,
// b ~ 1.4e-3 /m; Kinect v2: Fankhauser et al. 2015, the simulator's model,
// b ~ 0.3e-3 /m). b is measured in every frame (the median over the image
// cells of their RMS beyond sigma0, over z²: most cells are flat) and kept
// within [noise_quadratic_min, noise_quadratic_max]; every tolerance below is
// in these sigmas.
struct OrganizedConfig {
  int cell_px = 10;                   // cells of cell x cell pixels
  double noise_sigma0_m = 0.001;
  double noise_quadratic_min = 0.0002, noise_quadratic_max = 0.002;  // b, per metre
  double min_cell_valid = 0.6;        // share of a cell's pixels with depth for it to be fitted
  double cell_sigmas = 3.0;           // a cell is planar if its RMS is within this many sigmas
  double smooth_angle_deg = 15.0;     // neighbouring cells of one smooth surface differ by less
  double region_sigmas = 3.0;         // a region (or two merged) is one plane if its RMS is within this many sigmas ...
  double region_rms_floor_m = 0.006;  // ... or within this (real depth is biased: a desk bends a few mm)
  double merge_angle_deg = 6.0;       // planes closer than this in normal are tested for a merge
  double merge_range_share = 0.02;    // a part may lie off the merged plane by this share of its range (depth bias)
  double pixel_sigmas = 3.0;          // a pixel is on a primitive within this many sigmas ...
  double pixel_tolerance_floor_m = 0.01;  // ... or this distance
  std::size_t min_support = 800;      // smallest primitive kept (pixels)
  // Cylinders (O ≀ R): a smooth region that is not a plane, whose cell
  // normals are all perpendicular to one axis and whose points lie on a circle
  // about it within the noise.
  double min_radius_m = 0.05, max_radius_m = 10.0;
  double max_axis_spread = 0.05;      // smallest/total eigenvalue of the normals' scatter
  double cylinder_radius_share = 0.02, cylinder_rms_max_m = 0.02;  // shape slack: this share of the radius, at most this
  bool cylinders = true;
};

struct OrganizedResult {
  std::vector<Plane> planes;         // largest first
  std::vector<Cylinder> cylinders;   // largest first; their pixels are in no plane
  double noise_quadratic_per_m = 0;  // b of this frame's noise model
  double noise_sigma0_m = 0;
  [[nodiscard]] double sigma_m(double range_m) const { return noise_sigma0_m + noise_quadratic_per_m * range_m * range_m; }
};

// The fast path: plane fits on image cells (NaN pixels skipped), smooth
// regions grown over neighbouring cells, each region tested as one plane on
// its merged moments (no refits over pixels), a cylinder, or split into
// planes; planes merged by a moment test; then every pixel near a primitive
// assigned to the nearest one within the depth-dependent tolerance.
[[nodiscard]] OrganizedResult organized_segment(const Cloud& cloud, const OrganizedConfig& config = {});
[[nodiscard]] std::vector<Plane> organized_planes(const Cloud& cloud, const OrganizedConfig& config = {});

// The thesis's choice (§3.7.1): every 3rd point in row-major order.
[[nodiscard]] inline RansacConfig thesis_ransac() {
  RansacConfig c;
  c.subsample = 3;
  c.subsample_mode = Subsample::Raster;
  return c;
}

struct PerceptionConfig;

// The planes (and cylinders) a segmenter finds in one cloud.
struct Segmentation {
  std::vector<Plane> planes;
  std::vector<Cylinder> cylinders;
};

// Plane segmenters are perception's extension point: each is one entry of
// the table in segmenters.cpp, chosen by name (PerceptionConfig::segmenter,
// `--segmenter NAME`). Adding one is one entry there.
struct SegmenterEntry {
  std::string_view name;     // "organized", "ransac"
  std::string_view summary;  // one line for --help
  Segmentation (*segment)(const Cloud& cloud, const PerceptionConfig& config);
  // After the floor is cleaned (§5.3.2.1), planes left with fewer inliers than this are dropped.
  std::size_t (*min_support_after_cleaning)(const PerceptionConfig& config);
};
[[nodiscard]] const std::vector<SegmenterEntry>& segmenters();
[[nodiscard]] const SegmenterEntry* find_segmenter(std::string_view name);  // nullptr: none of that name
[[nodiscard]] std::string segmenter_names();                                // "organized, ransac"

struct PerceptionConfig {
  std::string segmenter = "organized";  // a name of segmenters()
  RansacConfig ransac;
  OrganizedConfig organized;
  Eigen::Vector3d gravity{0, 0, -1};  // belief 2; resolve_gravity (gravity.hpp) chooses it per frame
  double floor_angle_deg = 10.0;
  // A mounted camera's robot frame has its origin on the floor: the floor is
  // the plane near z = 0 (within floor_height_tolerance_m). Without a mount
  // (a hand-held TUM camera: robot = camera) the floor is the lowest plane
  // facing up with at least min_floor_area_m2, at least min_floor_drop_m
  // below the camera.
  bool floor_height_known = true;
  double floor_height_tolerance_m = 0.1;  // §5.3 floor margin
  double min_floor_area_m2 = 0.5;
  double min_floor_drop_m = 0.3;
  double parallel_dot = 0.95;             // Algorithm 5: |n_i·n_j| ≈ 1
  double corner_radius_m = 0.3;           // Algorithm 6 sphere radius R
  double corner_min_score = 0.3;          // τ of Algorithm 5
  // A world-frame wall rises out of view (into the top wall_top_rows share of
  // the image) or above min_wall_height_m over the floor: furniture does not.
  double wall_top_rows = 0.05;
  double min_wall_height_m = 1.2;
  // classify_corner: a point counts as evidence when it is this far off the
  // other plane (beyond the depth noise), ...
  double corner_margin_m = 0.02;
  std::size_t corner_min_evidence = 20;   // ... an edge needs this many such points ...
  double corner_majority = 0.75;          // ... and this share of them on one side
  double orthogonal_tolerance_deg = 15.0;
  // A world-frame corner is two bounded room walls and the floor that meet
  // within their inlier extents (issue 19), not unbounded planes that happen
  // to intersect: each wall at least min_wall_width_m wide along the floor
  // (a pillar's facets are at most its diameter, 0.6 m in the atrium; a
  // shelf's side 0.35 m), flat across that width (the sagitta of a quadratic
  // fit of its residuals below max_wall_sagitta_m: a facet of a 0.3 m pillar
  // 0.3 m wide bows 4 cm), neither wall continuing past the other by more
  // than corner_overshoot_m (at most corner_overshoot_share of its inliers),
  // and each of the three planes with corner_min_inliers of its own inliers
  // within corner_radius_m of the corner, the nearest of them within
  // corner_reach_m of each of the other two planes (a segmentation stops a
  // few cells short of an edge; a partition 15 cm from a wall does not meet it).
  double min_wall_width_m = 0.7;
  double max_wall_sagitta_m = 0.02;
  double corner_overshoot_m = 0.05;
  double corner_overshoot_share = 0.03;
  std::size_t corner_min_inliers = 20;
  double corner_reach_m = 0.10;
  double min_area_m2 = 0.05;    // smaller 'planes' are facets of curved surfaces (pillars)
  double floor_clean_m = 0.03;  // §5.3.2.1: points this close to the floor are floor points
  // The path ahead (WpSet::clear_ahead_m, floor_ahead_m): a corridor of the
  // Create's radius (0.17 m) plus a margin; obstacles are points between
  // these heights over the floor; a gap in the floor longer than the jump
  // edge threshold (§5.3: 0.15 m) ends it.
  double path_half_width_m = 0.22;
  double obstacle_min_height_m = 0.05, obstacle_max_height_m = 1.0;
  double floor_gap_m = 0.15;
  // The frame's floor map (WpSet::floor_scan, measure_floor; thesis §5.3.2).
  // A floor point is within floor_map_margin_m of the floor plane. The thesis
  // takes 0.1 m (§5.3.2.4) to keep its Kinect v1's noisy wall foot on the
  // floor; the Kinect v2's noise is under 1 cm at 4.5 m, and 5 cm is the
  // path's obstacle_min_height_m, so what is floor here is never an
  // obstacle there (a 6 cm doorstop is not floor).
  double floor_map_margin_m = 0.05;
  double floor_cell_m = 0.05;      // FloorScan::cell_m
  int floor_band_px = 4;           // the boundary: one edge per band of this many image columns
  int floor_gap_px = 6;            // a floor run survives this many missing pixels in a column (dropout)
  // The run ends at an obstacle when the first pixels above it rise beyond
  // the margin within this horizontal distance of its last floor point (a
  // wall or furniture standing there), not farther (something seen across a drop).
  double floor_obstacle_reach_m = 0.2;
  double floor_jump_m = 0.15;      // §5.3.2.4: the jump-edge threshold between neighbouring edges
};

[[nodiscard]] WpSet perceive(const robot::DepthFrame& frame, const PerceptionConfig& config = {});

// Lines from plane pairs and points from plane triples (Algorithm 3 lines
// 14-21); every point classified by classify_corner on `cloud` (the cloud the
// planes' pixels index).
void add_lines_and_points(WpSet& set, const Cloud& cloud, const PerceptionConfig& config);

// One edge of a corner (planes i, j; normals towards the sensor): plane j's
// inliers within `radius_m` of `corner` lie on the normal side of plane i
// (concave, as floor and wall inside a room) or behind it (convex, as two faces
// of a box or a corridor mouth). Points closer than `margin_m` to plane i are
// no evidence; fewer than `min_evidence` others, or no `majority` share on one
// side, give Unknown.
struct EdgeEvidence {
  std::size_t positive = 0, negative = 0;  // points beyond the margin on each side
  geom::CornerKind kind = geom::CornerKind::Unknown;
};
[[nodiscard]] EdgeEvidence classify_edge(const Cloud& cloud, const Plane& i, const Plane& j, const Eigen::Vector3d& corner, double radius_m,
                                         const PerceptionConfig& config = {});
// Planes a, b, c meeting at `corner`: each of the six ordered pairs is an
// edge test (both directions of the three edges). Concave iff every edge with
// evidence is concave and each of the three edges has evidence in at least one
// direction; Convex if any edge is convex (a box on the floor: the edge
// between its two faces); Unknown otherwise.
[[nodiscard]] geom::CornerKind classify_corner(const Cloud& cloud, const std::vector<Plane>& planes, int a, int b, int c,
                                               const Eigen::Vector3d& corner, double radius_m, const PerceptionConfig& config = {});
// WpSet::clear_ahead_m and floor_ahead_m from the robot-frame cloud.
void measure_path_ahead(WpSet& set, const Cloud& cloud, const PerceptionConfig& config);
// WpSet::floor_scan (thesis §5.3.2.1-4) from the robot-frame organized cloud
// and the floor plane set.planes[set.floor]: every floor point's 5 cm cell,
// and per band of image columns the far end of the floor run that starts at
// the image bottom. Leaves an empty scan when there is no floor.
void measure_floor(WpSet& set, const Cloud& cloud, const PerceptionConfig& config);
// The floor: normal against gravity (within floor_angle_deg) and near the
// robot's z = 0 (belief 9), the one with most support; or, when
// !config.floor_height_known, the lowest such plane (the camera highest above
// it) that is large enough and far enough below `viewpoint_robot` (the camera
// centre). -1 when there is none.
[[nodiscard]] int find_floor(const std::vector<Plane>& planes, const PerceptionConfig& config,
                             const Eigen::Vector3d& viewpoint_robot = Eigen::Vector3d::Zero());
// Whether a plane is a room's wall rather than a furniture face (see
// PerceptionConfig::min_wall_height_m).
[[nodiscard]] bool is_room_wall(const Cloud& cloud, const Plane& plane, const Plane& floor, const PerceptionConfig& config);
// Algorithms 5-7 with the floor as one of the three planes; only concave
// corners (classify_corner) between two room walls (is_room_wall) are candidates.
// Every candidate turned down is appended to `rejected` (when given) with the reason.
[[nodiscard]] std::optional<WorldFrame> find_world_frame(const WpSet& set, const Cloud& cloud, const PerceptionConfig& config,
                                                         std::vector<RejectedCorner>* rejected = nullptr);

// One line per element: its WP string (wplang's printer) and parameters.
[[nodiscard]] std::string describe(const WpSet& set);

// Plane fit by SVD (Algorithm 3: normal, distance to origin, RMS error).
[[nodiscard]] Plane fit_plane(const Cloud& cloud, const std::vector<int>& pixels);
// The same from the inliers' mean and scatter matrix (sum of (x - mean)(x - mean)ᵀ), when already accumulated.
[[nodiscard]] Plane fit_plane(const Cloud& cloud, std::vector<int> pixels, const Eigen::Vector3d& mean, const Eigen::Matrix3d& scatter);

}  // namespace wpca::perception
