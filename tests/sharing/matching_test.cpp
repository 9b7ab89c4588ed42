// World-frame matching without the simulator (thesis §5.5.1): Eq. 5.6
// against values computed here by hand, corner patches of synthetic images
// rendered from known cameras, and the matcher's decision.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "wpca/beliefs/belief.hpp"
#include "wpca/sharing/matching.hpp"

namespace {
using namespace wpca;
using sharing::CornerImage;
using sharing::CornerMatcher;
using sharing::CornerPatch;

CornerPatch patch_of(int columns, int rows, std::vector<float> grey) {
  CornerPatch p;
  p.columns = columns;
  p.rows = rows;
  p.grey = std::move(grey);
  p.valid.assign(p.grey.size(), 1);
  return p;
}

// --- Eq. 5.6 -----------------------------------------------------------------

TEST(Correlate, IdenticalPatchesScoreOneNegatedMinusOne) {
  const auto a = patch_of(3, 2, {10, 20, 35, 5, 80, 42});
  EXPECT_NEAR(sharing::correlate(a, a, 2), 1.0, 1e-12);
  auto negated = a;
  for (auto& g : negated.grey) g = 255.0f - g;
  EXPECT_NEAR(sharing::correlate(a, negated, 2), -1.0, 1e-12);
  // Eq. 5.6 subtracts the means and divides by the spreads: gain and offset do not matter.
  auto brighter = a;
  for (auto& g : brighter.grey) g = 3.0f * g + 10.0f;
  EXPECT_NEAR(sharing::correlate(a, brighter, 2), 1.0, 1e-9);
}

TEST(Correlate, HandComputed3x3) {
  // A = 1..9 (mean 5): deviations -4 -3 -2 -1 0 1 2 3 4, sum of squares 60.
  // B = 1 3 2 4 6 5 7 9 8 (mean 5): deviations -4 -2 -3 -1 1 0 2 4 3, sum of squares 60.
  // Sum of products: 16 + 6 + 6 + 1 + 0 + 0 + 4 + 12 + 12 = 57, so c = 57 / sqrt(60 * 60) = 0.95.
  const auto a = patch_of(3, 3, {1, 2, 3, 4, 5, 6, 7, 8, 9});
  const auto b = patch_of(3, 3, {1, 3, 2, 4, 6, 5, 7, 9, 8});
  EXPECT_NEAR(sharing::correlate(a, b, 2), 0.95, 1e-12);
  EXPECT_NEAR(sharing::correlate(b, a, 2), 0.95, 1e-12);
}

TEST(Correlate, OnlyCellsValidInBothCountAndTheirMeans) {
  // The last cell of B is invalid: over the first 8 cells, A = 1..8 (mean 4.5), B = 1 3 2 4 6 5 7 9 (mean 4.625).
  auto a = patch_of(3, 3, {1, 2, 3, 4, 5, 6, 7, 8, 9});
  auto b = patch_of(3, 3, {1, 3, 2, 4, 6, 5, 7, 9, 1000});
  b.valid[8] = 0;
  double sa = 0, sb = 0;
  for (int i = 0; i < 8; ++i) sa += a.grey[i], sb += b.grey[i];
  const double ma = sa / 8, mb = sb / 8;
  double ab = 0, aa = 0, bb = 0;
  for (int i = 0; i < 8; ++i) {
    ab += (a.grey[i] - ma) * (b.grey[i] - mb);
    aa += (a.grey[i] - ma) * (a.grey[i] - ma);
    bb += (b.grey[i] - mb) * (b.grey[i] - mb);
  }
  EXPECT_NEAR(sharing::correlate(a, b, 2), ab / std::sqrt(aa * bb), 1e-12);
  EXPECT_LT(sharing::correlate(a, b, 2), 1.0);
}

TEST(Correlate, NoScoreWithoutVarianceEnoughCellsOrTheSameSize) {
  const auto a = patch_of(3, 3, {1, 2, 3, 4, 5, 6, 7, 8, 9});
  const auto flat = patch_of(3, 3, std::vector<float>(9, 7.0f));
  EXPECT_TRUE(std::isnan(sharing::correlate(a, flat, 2)));
  EXPECT_TRUE(std::isnan(sharing::correlate(a, a, 10)));  // 9 common cells < 10
  EXPECT_TRUE(std::isnan(sharing::correlate(a, patch_of(9, 1, a.grey), 2)));
}

// --- corner patches of rendered images --------------------------------------------

// A pattern on each wall of the corner frame (walls x = 0 and y = 0) as a
// function of the position along the wall s and the height h (metres).
using Pattern = float (*)(int wall, double s, double h);
float pattern_a(int wall, double s, double h) {
  const bool check = (static_cast<int>(std::floor(s / 0.18)) + static_cast<int>(std::floor(h / 0.18))) & 1;
  return static_cast<float>(wall == 0 ? (check ? 200 : 60) + 30 * std::sin(6 * h) : 120 + 90 * std::sin(9 * s) * std::cos(4 * h));
}
float pattern_b(int wall, double s, double h) {
  const bool band = static_cast<int>(std::floor(h / 0.25)) & 1;
  return static_cast<float>(wall == 0 ? (band ? 180 : 90) + 40 * std::cos(7 * s) : (s > 0.6 ? 210 : 70) + 20 * std::sin(11 * h));
}

Eigen::Isometry3d camera_looking_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d f = (target - eye).normalized();
  const Eigen::Vector3d r = f.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
  world_T_camera.linear().col(0) = r;             // x right
  world_T_camera.linear().col(1) = f.cross(r);    // y down
  world_T_camera.linear().col(2) = f;             // z forward
  world_T_camera.translation() = eye;
  return world_T_camera.inverse();
}

// Ray casts the corner (floor z = 0, walls x = 0 and y = 0, 2.5 m high) for a pinhole camera.
CornerImage render(const Eigen::Isometry3d& camera_T_world, Pattern pattern) {
  CornerImage im;
  im.width = 320;
  im.height = 240;
  im.fx = 260;
  im.fy = 260;
  im.cx = 160;
  im.cy = 120;
  im.camera_T_world = camera_T_world;
  im.rgb.assign(static_cast<std::size_t>(im.width * im.height * 3), 0);
  const Eigen::Isometry3d world_T_camera = camera_T_world.inverse();
  for (int v = 0; v < im.height; ++v)
    for (int u = 0; u < im.width; ++u) {
      const Eigen::Vector3d d = world_T_camera.linear() * Eigen::Vector3d((u - im.cx) / im.fx, (v - im.cy) / im.fy, 1.0);
      const Eigen::Vector3d o = world_T_camera.translation();
      double best = 1e9;
      float grey = 0;
      for (int plane = 0; plane < 3; ++plane) {  // 0: wall x = 0, 1: wall y = 0, 2: floor
        const int axis = plane;
        if (std::abs(d[axis]) < 1e-12) continue;
        const double t = -o[axis] / d[axis];
        if (t <= 0 || t >= best) continue;
        const Eigen::Vector3d x = o + t * d;
        if (x.x() < -1e-9 || x.y() < -1e-9 || x.z() < -1e-9 || x.z() > 2.5) continue;
        best = t;
        grey = plane == 2 ? 100.0f : pattern(plane, plane == 0 ? x.y() : x.x(), x.z());
      }
      const auto g = static_cast<std::uint8_t>(std::clamp(grey, 1.0f, 255.0f));  // 0 is "not registered"
      for (int c = 0; c < 3; ++c) im.rgb[static_cast<std::size_t>(3 * (v * im.width + u) + c)] = g;
    }
  return im;
}

TEST(CornerPatch, TheSameCornerFromTwoViewpointsGivesTheSamePatch) {
  const Eigen::Vector3d target(0.4, 0.4, 0.7);
  const auto near_left = render(camera_looking_at({2.2, 1.2, 0.7}, target), pattern_a);
  const auto far_right = render(camera_looking_at({1.3, 3.0, 0.8}, target), pattern_a);
  auto a = sharing::corner_patch(near_left);
  auto b = sharing::corner_patch(far_right);
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_EQ(a->rows, b->rows);
  EXPECT_EQ(a->columns, b->columns);
  EXPECT_GT(a->valid_count(), a->grey.size() / 2);
  const double same = sharing::correlate(*a, *b);
  RecordProperty("same_corner_two_views", std::to_string(same));
  EXPECT_GT(same, 0.9);

  auto other = sharing::corner_patch(render(camera_looking_at({1.3, 3.0, 0.8}, target), pattern_b));
  ASSERT_TRUE(other) << other.error().message;
  const double different = sharing::correlate(*a, *other);
  RecordProperty("different_texture", std::to_string(different));
  EXPECT_LT(std::abs(different), 0.3);
}

TEST(CornerPatch, NoSignOfTheFocalLengthIsAssumed) {
  // The same camera with its image rows stored bottom-up: v grows upwards, so fy < 0 and cy is mirrored.
  const Eigen::Vector3d target(0.4, 0.4, 0.7);
  auto upright = render(camera_looking_at({2.2, 1.2, 0.7}, target), pattern_a);
  CornerImage mirrored = upright;
  for (int v = 0; v < upright.height; ++v)
    std::copy_n(upright.rgb.begin() + 3 * v * upright.width, 3 * upright.width,
                mirrored.rgb.begin() + 3 * (upright.height - 1 - v) * upright.width);
  mirrored.fy = -upright.fy;
  mirrored.cy = upright.height - 1 - upright.cy;
  auto a = sharing::corner_patch(upright);
  auto b = sharing::corner_patch(mirrored);
  ASSERT_TRUE(a && b);
  EXPECT_GT(sharing::correlate(*a, *b), 0.99);
}

TEST(CornerPatch, CellsOutsideTheImageOrUnregisteredAreInvalid) {
  // Facing the y = 0 wall from 1 m: the x = 0 wall is beside the camera, outside its 63° view.
  auto im = render(camera_looking_at({1.0, 1.0, 0.8}, {1.1, 0.0, 0.8}), pattern_a);
  auto full = sharing::corner_patch(im);
  ASSERT_TRUE(full) << full.error().message;
  EXPECT_LT(full->valid_count(), full->grey.size() * 3 / 4);
  EXPECT_GT(full->valid_count(), 0u);
  std::fill(im.rgb.begin(), im.rgb.end(), std::uint8_t{0});  // nothing registered
  auto none = sharing::corner_patch(im);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("no cell"), std::string::npos) << none.error().message;
}

TEST(CornerPatch, ErrorsNameTheProblem) {
  CornerImage im = render(camera_looking_at({2, 2, 0.7}, {0.3, 0.3, 0.7}), pattern_a);
  im.rgb.pop_back();
  auto bad = sharing::corner_patch(im);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("RGB bytes"), std::string::npos) << bad.error().message;
  im.rgb.push_back(0);
  im.fx = 0;
  bad = sharing::corner_patch(im);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("focal"), std::string::npos) << bad.error().message;
}

// --- the decision ------------------------------------------------------------------

CornerPatch random_patch(std::uint32_t seed, float spread = 60.0f) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(128.0f, spread);
  CornerPatch p;
  p.columns = 20;
  p.rows = 10;
  for (int i = 0; i < 200; ++i) p.grey.push_back(g(rng));
  p.valid.assign(200, 1);
  return p;
}
CornerPatch noisy(const CornerPatch& p, std::uint32_t seed, float sigma) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, sigma);
  CornerPatch q = p;
  for (auto& v : q.grey) v += g(rng);
  return q;
}

TEST(CornerMatcher, AcceptsTheCornerThatLooksLikeTheReference) {
  const auto reference = random_patch(1);
  auto m = CornerMatcher::create(reference);
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->decision().kind, CornerMatcher::Decision::Kind::None);
  auto wrong = m->add(random_patch(2), {1, 0, 0});
  EXPECT_EQ(wrong.corner, 0);
  EXPECT_LT(wrong.score, 0.3);
  EXPECT_FALSE(m->accepts(0));
  EXPECT_EQ(m->decision().kind, CornerMatcher::Decision::Kind::None);
  EXPECT_NE(m->decision().describe().find("< 0.65"), std::string::npos) << m->decision().describe();
  auto right = m->add(noisy(reference, 3, 15), {5, 4, 0});
  EXPECT_EQ(right.corner, 1);
  EXPECT_GT(right.score, 0.9);
  EXPECT_TRUE(m->accepts(1));
  EXPECT_FALSE(m->accepts(0));
  const auto d = m->decision();
  EXPECT_EQ(d.kind, CornerMatcher::Decision::Kind::Accepted);
  EXPECT_EQ(d.best, 1);
  EXPECT_EQ(d.second, 0);
  EXPECT_NEAR(d.margin, d.best_score - d.second_score, 1e-12);
  // Seen again 30 cm away (odometry drift): the same corner, still accepted.
  auto again = m->add(noisy(reference, 4, 40), {5.3, 4, 0});
  EXPECT_EQ(again.corner, 1);
  EXPECT_EQ(m->corners().size(), 2u);
  EXPECT_EQ(m->corners()[1].sightings, 2);
  EXPECT_NEAR(m->corners()[1].best_score, right.score, 1e-12);  // the best is kept
  EXPECT_TRUE(m->accepts(1));
}

TEST(CornerMatcher, TwoCornersThatLookAlikeAreAmbiguousNeverAGuess) {
  const auto reference = random_patch(7);
  auto m = CornerMatcher::create(reference);
  ASSERT_TRUE(m);
  m->add(noisy(reference, 8, 20), {0, 0, 0});
  EXPECT_TRUE(m->accepts(0));  // alone, it is the best
  m->add(noisy(reference, 9, 22), {6, 5, 0});
  const auto d = m->decision();
  EXPECT_EQ(d.kind, CornerMatcher::Decision::Kind::Ambiguous);
  EXPECT_FALSE(m->accepts(0));
  EXPECT_FALSE(m->accepts(1));
  EXPECT_LT(d.margin, 0.1);
  const std::string text = d.describe();
  EXPECT_NE(text.find("ambiguous: corners"), std::string::npos) << text;
  EXPECT_NE(text.find("< 0.10"), std::string::npos) << text;
}

TEST(CornerMatcher, APlainReferenceAcceptsNothing) {
  const auto plain = random_patch(11, 1.5f);  // a plain wall: grey levels vary by ~1.5 of 255
  auto m = CornerMatcher::create(plain);
  ASSERT_TRUE(m);
  EXPECT_FALSE(m->reference_informative());
  const auto s = m->add(plain, {0, 0, 0});  // even its own image
  EXPECT_NEAR(s.score, 1.0, 1e-9);
  EXPECT_FALSE(m->accepts(s.corner));
  EXPECT_EQ(m->decision().kind, CornerMatcher::Decision::Kind::None);
  EXPECT_NE(m->decision().describe().find("uninformative"), std::string::npos) << m->decision().describe();
}

TEST(CornerMatcher, TooLittleOverlapIsNoScore) {
  const auto reference = random_patch(12);
  auto m = CornerMatcher::create(reference);
  ASSERT_TRUE(m);
  auto glimpse = reference;
  for (std::size_t i = 20; i < glimpse.valid.size(); ++i) glimpse.valid[i] = 0;  // 20 of 200 cells: 10% < 30%
  const auto s = m->add(glimpse, {0, 0, 0});
  EXPECT_TRUE(std::isnan(s.score));
  EXPECT_FALSE(m->accepts(0));
  EXPECT_EQ(m->decision().kind, CornerMatcher::Decision::Kind::None);
}

// --- belief 11 ------------------------------------------------------------------

TEST(CornerImageBelief, TheValueLayoutRoundTrips) {
  CornerImage im = render(camera_looking_at({2, 2, 0.7}, {0.3, 0.3, 0.7}), pattern_a);
  beliefs::Belief b;
  b.id = 11;
  b.name = "world_frame_image";
  b.type = beliefs::BeliefType::Image2;
  b.set_flat_value(sharing::corner_image_value(im));
  b.image = im.rgb;
  ASSERT_EQ(b.flat_value().size(), sharing::kCornerImageValues);
  EXPECT_EQ(b.as<beliefs::Image2Value>().width, 320);
  EXPECT_EQ(b.as<beliefs::Image2Value>().height, 240);
  ASSERT_TRUE(b.as<beliefs::Image2Value>().camera);
  EXPECT_EQ(b.as<beliefs::Image2Value>().camera->fx, im.fx);
  EXPECT_EQ(b.flat_value()[6 + 3], im.camera_T_world.matrix()(0, 3));  // row-major: row 0, column 3
  auto back = sharing::corner_image_from_belief(b);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->width, im.width);
  EXPECT_EQ(back->height, im.height);
  EXPECT_EQ(back->fy, im.fy);
  EXPECT_EQ(back->cx, im.cx);
  EXPECT_TRUE(back->camera_T_world.matrix().isApprox(im.camera_T_world.matrix(), 1e-15));
  EXPECT_EQ(back->rgb, im.rgb);
}

TEST(CornerImageBelief, EmptyOldOrBrokenBeliefsAreRefusedByName) {
  beliefs::Belief b;
  b.id = 11;
  b.name = "world_frame_image";
  b.type = beliefs::BeliefType::Image2;
  b.set(beliefs::Image2Value{.width = 0, .height = 0, .camera = std::nullopt});  // the innate IMAGE2 = ""
  auto r = sharing::corner_image_from_belief(b);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::NotFound);
  b.set(beliefs::Image2Value{.width = 4, .height = 2, .camera = std::nullopt});  // the layout without a camera
  b.image.assign(24, 9);
  r = sharing::corner_image_from_belief(b);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("22"), std::string::npos) << r.error().message;
  b.type = beliefs::BeliefType::Pose;
  r = sharing::corner_image_from_belief(b);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("not the IMAGE2"), std::string::npos) << r.error().message;
}

}  // namespace
