// World-frame matching (thesis §5.5.1, Eq. 5.6): corner patches, their
// correlation, and the decision over the candidates robot B finds.
#include "wpca/sharing/matching.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "wpca/beliefs/belief.hpp"

namespace wpca::sharing {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Error invalid(std::string what) { return Error{ErrorCode::Invalid, std::move(what)}; }
}  // namespace

std::size_t CornerPatch::valid_count() const { return static_cast<std::size_t>(std::count(valid.begin(), valid.end(), std::uint8_t{1})); }

double CornerPatch::contrast() const {
  double sum = 0.0, sq = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < grey.size(); ++i)
    if (valid[i]) {
      sum += grey[i];
      ++n;
    }
  if (n < 2) return 0.0;
  const double mean = sum / static_cast<double>(n);
  for (std::size_t i = 0; i < grey.size(); ++i)
    if (valid[i]) sq += (grey[i] - mean) * (grey[i] - mean);
  return std::sqrt(sq / static_cast<double>(n - 1));
}

// --- the patch: "cropped around the corner to a common size" (§5.5.1) ------

Expected<CornerPatch> corner_patch(const CornerImage& image, const PatchConfig& config) {
  if (image.width <= 1 || image.height <= 1)
    return invalid(fmt::format("corner image: size {} x {} is too small to sample", image.width, image.height));
  const std::size_t want = static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3;
  if (image.rgb.size() != want)
    return invalid(fmt::format("corner image: {} RGB bytes, but {} x {} needs {}", image.rgb.size(), image.width, image.height, want));
  if (!(std::isfinite(image.fx) && std::isfinite(image.fy) && std::isfinite(image.cx) && std::isfinite(image.cy)) || image.fx == 0.0 ||
      image.fy == 0.0)
    return invalid(fmt::format("corner image: intrinsics fx {} fy {} cx {} cy {} are not a camera (finite, non-zero focal lengths)", image.fx,
                               image.fy, image.cx, image.cy));
  if (!image.camera_T_world.matrix().allFinite()) return invalid("corner image: camera_T_world is not finite");
  if (!(config.cell_m > 0.0) || !(config.wall_far_m > config.wall_near_m) || !(config.high_m > config.low_m))
    return invalid(fmt::format("patch config: cell {} m over [{}, {}] m x [{}, {}] m is not a grid", config.cell_m, config.wall_near_m,
                               config.wall_far_m, config.low_m, config.high_m));

  const int along = static_cast<int>(std::floor((config.wall_far_m - config.wall_near_m) / config.cell_m + 1e-9)) + 1;
  const int rows = static_cast<int>(std::floor((config.high_m - config.low_m) / config.cell_m + 1e-9)) + 1;
  const int columns = 2 * along;

  // Where each cell's wall point lands in the image (plain pinhole).
  cv::Mat map_u(rows, columns, CV_32F), map_v(rows, columns, CV_32F);
  for (int r = 0; r < rows; ++r) {
    const double h = config.high_m - r * config.cell_m;
    for (int c = 0; c < columns; ++c) {
      // Wall x = 0 (points (0, s, h)) far to near, then wall y = 0 ((s, 0, h)) near to far.
      const bool first = c < along;
      const double s = first ? config.wall_near_m + (along - 1 - c) * config.cell_m : config.wall_near_m + (c - along) * config.cell_m;
      const Eigen::Vector3d p_world = first ? Eigen::Vector3d(0.0, s, h) : Eigen::Vector3d(s, 0.0, h);
      const Eigen::Vector3d p = image.camera_T_world * p_world;
      float u = -1e6f, v = -1e6f;  // behind the camera: outside
      if (p.z() > 1e-3) {
        u = static_cast<float>(image.fx * p.x() / p.z() + image.cx);
        v = static_cast<float>(image.fy * p.y() / p.z() + image.cy);
      }
      map_u.at<float>(r, c) = u;
      map_v.at<float>(r, c) = v;
    }
  }

  // Grey levels, and which pixels are registered (the registration leaves
  // black holes where no depth maps onto the RGB: §5.5.1's "dark pixels").
  const cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
  cv::Mat grey, grey_f, registered(image.height, image.width, CV_32F);
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  grey.convertTo(grey_f, CV_32F);
  for (int v = 0; v < image.height; ++v) {
    const auto* px = rgb.ptr<cv::Vec3b>(v);
    auto* out = registered.ptr<float>(v);
    for (int u = 0; u < image.width; ++u) out[u] = (px[u][0] | px[u][1] | px[u][2]) != 0 ? 1.0f : 0.0f;
  }
  cv::Mat sampled, mask;
  cv::remap(grey_f, sampled, map_u, map_v, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::remap(registered, mask, map_u, map_v, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));

  CornerPatch patch;
  patch.columns = columns;
  patch.rows = rows;
  patch.grey.assign(static_cast<std::size_t>(rows * columns), 0.0f);
  patch.valid.assign(patch.grey.size(), 0);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < columns; ++c) {
      const std::size_t i = static_cast<std::size_t>(r * columns + c);
      const float u = map_u.at<float>(r, c), v = map_v.at<float>(r, c);
      const bool inside = u >= 0.0f && v >= 0.0f && u <= static_cast<float>(image.width - 1) && v <= static_cast<float>(image.height - 1);
      if (!inside || mask.at<float>(r, c) < 0.999f) continue;
      patch.grey[i] = sampled.at<float>(r, c);
      patch.valid[i] = 1;
    }
  if (patch.valid_count() == 0) return Error{ErrorCode::NotFound, "corner image: no cell of the corner's walls projects into the image"};

  if (config.per_wall_gain)
    for (int wall = 0; wall < 2; ++wall) {
      double sum = 0.0;
      std::size_t n = 0;
      for (int r = 0; r < rows; ++r)
        for (int c = wall * along; c < (wall + 1) * along; ++c) {
          const std::size_t i = static_cast<std::size_t>(r * columns + c);
          if (patch.valid[i]) sum += patch.grey[i], ++n;
        }
      if (n == 0 || sum <= 0.0) continue;
      const float gain = static_cast<float>(128.0 * static_cast<double>(n) / sum);  // the wall's mean becomes 128
      for (int r = 0; r < rows; ++r)
        for (int c = wall * along; c < (wall + 1) * along; ++c) patch.grey[static_cast<std::size_t>(r * columns + c)] *= gain;
    }
  return patch;
}

// --- Eq. 5.6 ------------------------------------------------------------------

double correlate(const CornerPatch& a, const CornerPatch& b, std::size_t min_common) {
  if (a.rows != b.rows || a.columns != b.columns || a.grey.size() != b.grey.size() || a.valid.size() != a.grey.size() ||
      b.valid.size() != b.grey.size())
    return kNaN;
  double sum_a = 0.0, sum_b = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.grey.size(); ++i)
    if (a.valid[i] && b.valid[i]) {
      sum_a += a.grey[i];
      sum_b += b.grey[i];
      ++n;
    }
  if (n < std::max<std::size_t>(min_common, 2)) return kNaN;
  const double mean_a = sum_a / static_cast<double>(n), mean_b = sum_b / static_cast<double>(n);
  double ab = 0.0, aa = 0.0, bb = 0.0;
  for (std::size_t i = 0; i < a.grey.size(); ++i)
    if (a.valid[i] && b.valid[i]) {
      const double da = a.grey[i] - mean_a, db = b.grey[i] - mean_b;
      ab += da * db;
      aa += da * da;
      bb += db * db;
    }
  // Zero variance on either side: a flat patch correlates with nothing.
  if (!(aa > 1e-9 * static_cast<double>(n)) || !(bb > 1e-9 * static_cast<double>(n))) return kNaN;
  return ab / std::sqrt(aa * bb);
}

// --- the decision -------------------------------------------------------------

const char* decision_kind_name(CornerMatcher::Decision::Kind kind) {
  switch (kind) {
    case CornerMatcher::Decision::Kind::None: return "none";
    case CornerMatcher::Decision::Kind::Accepted: return "accepted";
    case CornerMatcher::Decision::Kind::Ambiguous: return "ambiguous";
  }
  return "?";
}

Expected<CornerMatcher> CornerMatcher::create(CornerPatch reference, MatchConfig config) {
  if (reference.valid_count() < 16)
    return invalid(fmt::format("fleet reference: only {} cells of the reference corner are in its image (need 16)", reference.valid_count()));
  if (!(config.accept_threshold > -1.0 && config.accept_threshold <= 1.0) || !(config.ambiguity_margin >= 0.0) || !(config.same_corner_m > 0.0))
    return invalid(fmt::format("match config: threshold {} (in (-1, 1]), margin {} (>= 0), same-corner distance {} m (> 0)", config.accept_threshold,
                               config.ambiguity_margin, config.same_corner_m));
  return CornerMatcher(std::move(reference), config);
}

bool CornerMatcher::reference_informative() const { return reference_.contrast() >= config_.min_reference_contrast; }

CornerMatcher::Scored CornerMatcher::add(const CornerPatch& candidate, const Eigen::Vector3d& position_in_odom_m) {
  Scored out;
  const auto min_common = static_cast<std::size_t>(std::ceil(config_.min_overlap * static_cast<double>(reference_.valid_count())));
  out.score = correlate(reference_, candidate, std::max<std::size_t>(min_common, 16));
  int nearest = -1;
  double nearest_m = config_.same_corner_m;
  for (std::size_t i = 0; i < corners_.size(); ++i) {
    const double d = (corners_[i].position_in_odom_m - position_in_odom_m).norm();
    if (d < nearest_m) nearest_m = d, nearest = static_cast<int>(i);
  }
  if (nearest < 0) {
    corners_.push_back({position_in_odom_m, kNaN, 0});
    nearest = static_cast<int>(corners_.size() - 1);
  }
  Corner& c = corners_[static_cast<std::size_t>(nearest)];
  ++c.sightings;
  if (std::isfinite(out.score) && !(c.best_score >= out.score)) c.best_score = out.score;  // NaN best: replaced
  out.corner = nearest;
  return out;
}

CornerMatcher::Decision CornerMatcher::decision() const {
  Decision d;
  d.best_score = d.second_score = kNaN;
  d.margin = std::numeric_limits<double>::infinity();
  d.threshold = config_.accept_threshold;
  d.required_margin = config_.ambiguity_margin;
  std::vector<int> order;
  for (std::size_t i = 0; i < corners_.size(); ++i)
    if (std::isfinite(corners_[i].best_score)) order.push_back(static_cast<int>(i));
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return corners_[static_cast<std::size_t>(a)].best_score > corners_[static_cast<std::size_t>(b)].best_score;
  });
  if (!order.empty()) {
    d.best = order[0];
    d.best_score = corners_[static_cast<std::size_t>(d.best)].best_score;
  }
  if (order.size() > 1) {
    d.second = order[1];
    d.second_score = corners_[static_cast<std::size_t>(d.second)].best_score;
    d.margin = d.best_score - d.second_score;
  }
  if (!reference_informative()) {
    d.reason = fmt::format("the reference image is uninformative (grey level std dev {:.1f} < {:.1f}: a plain wall matches any plain wall)",
                           reference_.contrast(), config_.min_reference_contrast);
    return d;
  }
  if (d.best < 0) {
    d.reason = corners_.empty() ? "no candidate corner yet" : "no candidate corner could be compared (too little overlap or no contrast)";
    return d;
  }
  if (d.best_score < config_.accept_threshold) {
    d.reason = fmt::format("best corner {} scores {:.2f} < {:.2f}", d.best, d.best_score, config_.accept_threshold);
    return d;
  }
  d.kind = d.margin < config_.ambiguity_margin ? Decision::Kind::Ambiguous : Decision::Kind::Accepted;
  return d;
}

bool CornerMatcher::accepts(int corner) const {
  const Decision d = decision();
  return d.kind == Decision::Kind::Accepted && d.best == corner;
}

std::string CornerMatcher::Decision::describe() const {
  switch (kind) {
    case Kind::None: return fmt::format("no match: {}", reason);
    case Kind::Accepted:
      return second < 0 ? fmt::format("accepted: corner {} scores {:.2f} >= {:.2f} (no other corner compared)", best, best_score, threshold)
                        : fmt::format("accepted: corner {} scores {:.2f} >= {:.2f}, next corner {} {:.2f} (margin {:.2f} >= {:.2f})", best,
                                      best_score, threshold, second, second_score, margin, required_margin);
    case Kind::Ambiguous:
      return fmt::format("ambiguous: corners {} and {} score {:.2f} and {:.2f} (margin {:.2f} < {:.2f})", best, second, best_score, second_score,
                         margin, required_margin);
  }
  return "?";
}

// --- belief 11 ------------------------------------------------------------------

namespace {
beliefs::Image2Value corner_image_belief_value(const CornerImage& image) {
  return beliefs::Image2Value{static_cast<double>(image.width), static_cast<double>(image.height),
                              beliefs::ImageCamera{image.fx, image.fy, image.cx, image.cy, image.camera_T_world}};
}

}  // namespace

std::vector<double> corner_image_value(const CornerImage& image) { return beliefs::encode(corner_image_belief_value(image)); }

Expected<CornerImage> corner_image_from_belief(const beliefs::Belief& b) {
  if (b.type != beliefs::BeliefType::Image2)
    return invalid(fmt::format("belief {} ('{}') is a {}, not the IMAGE2 of a world frame", b.id, b.name, beliefs::type_name(b.type)));
  const beliefs::Image2Value v = b.as<beliefs::Image2Value>();
  const std::vector<double>& flat = b.flat_value();  // the numbers as they came, checked before they are trusted
  if (!v.camera && flat.size() == 2 && v.width == 0.0 && v.height == 0.0)
    return Error{ErrorCode::NotFound, fmt::format("belief {} ('{}') is empty: the world frame has not been adopted yet", b.id, b.name)};
  if (flat.size() != kCornerImageValues)
    return invalid(fmt::format("belief {} ('{}') has {} values; a world frame image has {} (width, height, fx, fy, cx, cy, camera_T_world 4x4)",
                               b.id, b.name, flat.size(), kCornerImageValues));
  for (std::size_t i = 0; i < flat.size(); ++i)
    if (!std::isfinite(flat[i])) return invalid(fmt::format("belief {} ('{}'): value[{}] is not finite", b.id, b.name, i));
  CornerImage image;
  image.width = static_cast<int>(v.width);
  image.height = static_cast<int>(v.height);
  if (image.width != v.width || image.height != v.height || image.width <= 0 || image.height <= 0)
    return invalid(fmt::format("belief {} ('{}'): size {} x {} is not a positive whole number of pixels", b.id, b.name, v.width, v.height));
  image.fx = v.camera->fx;
  image.fy = v.camera->fy;
  image.cx = v.camera->cx;
  image.cy = v.camera->cy;
  image.camera_T_world = v.camera->camera_T_world;
  const std::size_t want = static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3;
  if (b.image.size() != want)
    return invalid(fmt::format("belief {} ('{}'): {} image bytes, but {} x {} RGB needs {}", b.id, b.name, b.image.size(), image.width, image.height, want));
  image.rgb = b.image;
  return image;
}

}  // namespace wpca::sharing
