#pragma once
// World-frame matching between robots (thesis §5.5.1, scenario 1): robot B
// holds robot A's world frame image (belief 11, IMAGE2: the registered RGB of
// the frame in which A adopted its world frame, a concave room corner) and
// scores every candidate corner it finds with the 2D correlation of Eq. 5.6
// on grey levels. "The size of the images are different and they are
// shifted" (§5.5.1), so both images are first cropped around the corner to a
// common size: the grey levels at the projections of one fixed metric grid
// on the corner's two walls (corner_patch), the same cells whatever the view.
// The thesis's figures: 0.8506 and 0.9043 for the true corner, 0.36-0.46 for
// wrong ones; two corners that look alike have no 2D solution (§5.5.1), so
// the matcher reports them as ambiguous and never guesses.
//
// No OpenCV here: it stays in src/matching.cpp.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/core/expected.hpp"

namespace wpca::beliefs {
struct Belief;
}

namespace wpca::sharing {

// One frame's registered RGB (3 bytes a pixel, row-major, registered to the
// depth camera) with the camera that took it and the candidate corner.
struct CornerImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  // Pinhole intrinsics of the depth camera the RGB is registered to
  // (u = fx x/z + cx, v = fy y/z + cy; no sign assumed).
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  // The candidate corner's frame in the camera's optical frame: origin at
  // the corner on the floor, z up, the walls are its planes x = 0 and y = 0
  // (wp::WorldFrame, Algorithm 7), room inside at x, y > 0.
  Eigen::Isometry3d camera_T_world = Eigen::Isometry3d::Identity();
};

// The metric grid on the two walls (corner frame, metres).
struct PatchConfig {
  double wall_near_m = 0.05, wall_far_m = 1.2;  // along each wall from the corner
  double low_m = 0.10, high_m = 1.50;           // above the floor
  double cell_m = 0.025;                        // grid spacing (both ways)
  // Divide each wall's grey levels by that wall's mean: the camera's gain and
  // the light's incidence on each wall change with the view (a wall seen
  // obliquely is darker), the wall's pattern does not. Eq. 5.6 is invariant
  // to one gain and offset over the whole patch only.
  bool per_wall_gain = true;
};

// The grey levels on the grid: `columns` = 2 x cells along a wall (wall
// x = 0, far to near, then wall y = 0, near to far), `rows` from the top.
struct CornerPatch {
  int columns = 0, rows = 0;
  std::vector<float> grey;      // rows x columns, row-major
  std::vector<std::uint8_t> valid;  // 1: the cell projects into the image onto a registered pixel
  [[nodiscard]] std::size_t valid_count() const;
  // Sample standard deviation of the valid grey levels (0 for < 2 cells).
  [[nodiscard]] double contrast() const;
};

// Error: an image whose size does not match its bytes, zero focal lengths,
// a pose that is not finite, or a corner no cell of which is in view.
[[nodiscard]] Expected<CornerPatch> corner_patch(const CornerImage& image, const PatchConfig& config = {});

// Eq. 5.6 over the cells valid in both patches:
//   c = Σ (A - Ā)(B - B̄) / sqrt(Σ (A - Ā)² Σ (B - B̄)²),
// Ā, B̄ the means over those common cells. NaN when the patches differ in
// size, fewer than `min_common` cells are common, or either side has zero
// variance over them (nothing to correlate: never a score).
[[nodiscard]] double correlate(const CornerPatch& a, const CornerPatch& b, std::size_t min_common = 16);

struct MatchConfig {
  // Measured in tests/sharing (fleet_room, 10 seeds, views 1.6-2.6 m away):
  // the true corner 0.84-0.97, wrong corners <= 0.35 (<= 0.41 over other
  // A runs); inside Find World Frame runs (less central views) the true
  // corner scored 0.76-0.89.
  // Thesis §5.5.1: 0.85 / 0.90 vs 0.36-0.46. 0.65 sits between with margin.
  double accept_threshold = 0.65;
  double ambiguity_margin = 0.10;  // a second distinct corner within this of the best: ambiguous
  double same_corner_m = 0.5;      // candidates this close in the odometry frame are one corner
  // A reference whose grey levels vary less than this (std dev, 0-255) is a
  // plain wall: it matches every plain corner equally, so it accepts nothing.
  double min_reference_contrast = 4.0;
  // A candidate sharing fewer cells than this fraction of the reference's
  // valid cells is too little of the corner to judge: scored NaN.
  double min_overlap = 0.3;
};

class CornerMatcher {
 public:
  // Error: a reference with too few valid cells.
  [[nodiscard]] static Expected<CornerMatcher> create(CornerPatch reference, MatchConfig config = {});

  struct Scored {
    double score = 0.0;  // Eq. 5.6; NaN: not comparable (too little overlap, no contrast)
    int corner = -1;     // which distinct corner (0, 1, ...), by first sighting
  };
  // Scores a candidate seen at `position_in_odom_m` (the corner's origin in
  // the odometry frame); a corner keeps its best score.
  Scored add(const CornerPatch& candidate, const Eigen::Vector3d& position_in_odom_m);

  struct Decision {
    enum class Kind : std::uint8_t { None, Accepted, Ambiguous };
    Kind kind = Kind::None;
    int best = -1, second = -1;  // corner indices (-1: none)
    double best_score = 0.0, second_score = 0.0;  // NaN when absent
    double margin = 0.0;  // best - second (infinite without a second)
    double threshold = 0.0, required_margin = 0.0;  // the MatchConfig it was decided with
    std::string reason;   // None: why nothing is accepted
    [[nodiscard]] std::string describe() const;
  };
  [[nodiscard]] Decision decision() const;
  // Whether a candidate at `corner` may be adopted now: its score reaches
  // the threshold and no other distinct corner is within the margin.
  [[nodiscard]] bool accepts(int corner) const;

  struct Corner {
    Eigen::Vector3d position_in_odom_m = Eigen::Vector3d::Zero();
    double best_score = 0.0;  // NaN until one sighting was comparable
    int sightings = 0;
  };
  [[nodiscard]] const std::vector<Corner>& corners() const { return corners_; }
  [[nodiscard]] const MatchConfig& config() const { return config_; }
  [[nodiscard]] bool reference_informative() const;

 private:
  CornerMatcher(CornerPatch reference, MatchConfig config) : reference_(std::move(reference)), config_(config) {}
  CornerPatch reference_;
  MatchConfig config_;
  std::vector<Corner> corners_;
};

[[nodiscard]] const char* decision_kind_name(CornerMatcher::Decision::Kind kind);

// Belief 11's value layout (thesis §3.6.5, Appendix A.1): [width, height, fx,
// fy, cx, cy, camera_T_world (16, row-major)]; the pixels are Belief::image.
inline constexpr std::size_t kCornerImageValues = 22;
[[nodiscard]] std::vector<double> corner_image_value(const CornerImage& image);  // flat: beliefs::encode(Image2Value)
// Error: not an IMAGE2, an empty one (the innate `IMAGE2 = ""`), the old
// 2-value layout without a camera, or bytes that do not fit the size.
[[nodiscard]] Expected<CornerImage> corner_image_from_belief(const beliefs::Belief& image2);

}  // namespace wpca::sharing
