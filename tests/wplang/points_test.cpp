// The generative back end: Table 2.1 shapes as point sets.
#include <cmath>
#include <set>

#include "test_util.hpp"
#include "wpca/wplang/points.hpp"

namespace wpca::lang {
namespace {

using test::parse_wp;
constexpr double kTolerance = 1e-9;

double distance(const Point3& a, const Point3& b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }

TEST(Points, SquareHasFourSidesOfTheGivenLengthMeetingAtCorners) {
  auto gen = generate_points(parse_wp("e{at:(0,0) m} wr Z2{range:[0, 1 m]} wr R{dir:(0,1)} wr Z4"), {.step_m = 0.1});
  ASSERT_TRUE(gen) << gen.error().message;
  ASSERT_EQ(gen->strokes.size(), 4u);
  std::vector<Point3> corners;
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& side = gen->strokes[i].points;
    ASSERT_EQ(side.size(), 11u);  // 1 m at 0.1 m steps, both ends
    EXPECT_NEAR(distance(side.front(), side.back()), 1.0, kTolerance);
    // Each side ends where the next begins: the outline is closed.
    EXPECT_NEAR(distance(side.back(), gen->strokes[(i + 1) % 4].points.front()), 0.0, kTolerance);
    // Consecutive sides are perpendicular.
    const auto& next = gen->strokes[(i + 1) % 4].points;
    const double dot = (side.back()[0] - side.front()[0]) * (next.back()[0] - next.front()[0]) +
                       (side.back()[1] - side.front()[1]) * (next.back()[1] - next.front()[1]);
    EXPECT_NEAR(dot, 0.0, kTolerance);
    corners.push_back(side.front());
  }
  // Corners of the unit square to the left of the first side (counter-clockwise Z4).
  const std::vector<Point3> expected{{0, 0, 0}, {0, 1, 0}, {-1, 1, 0}, {-1, 0, 0}};
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(distance(corners[i], expected[i]), 0.0, kTolerance) << i;
}

TEST(Points, TriangleIsEquilateral) {
  auto gen = generate_points(parse_wp("e wr Z2{range:[0, 2 m]} wr R wr Z3"));
  ASSERT_TRUE(gen);
  ASSERT_EQ(gen->strokes.size(), 3u);
  for (const auto& s : gen->strokes) EXPECT_NEAR(distance(s.points.front(), s.points.back()), 2.0, kTolerance);
  EXPECT_NEAR(distance(gen->strokes[2].points.back(), gen->strokes[0].points.front()), 0.0, kTolerance);
}

TEST(Points, CircleHasItsRadius) {
  auto gen = generate_points(parse_wp("O{center:(1, 2) m, radius: 50 cm}"), {.angle_step_rad = M_PI / 18});
  ASSERT_TRUE(gen);
  const auto pts = gen->points();
  EXPECT_EQ(pts.size(), 36u);
  for (const auto& p : pts) EXPECT_NEAR(distance(p, {1, 2, 0}), 0.5, kTolerance);
}

TEST(Points, CubeCoversSixFacesOfTheUnitCube) {
  auto gen = generate_points(parse_wp("e wr Z2 wr R2 wr Z2 wr Z3"), {.step_m = 0.5});
  ASSERT_TRUE(gen) << gen.error().message;
  int faces[6] = {0, 0, 0, 0, 0, 0};  // x=0, x=1, y=0, y=1, z=0, z=1
  for (const auto& p : gen->points()) {
    bool on_surface = false;
    for (int axis = 0; axis < 3; ++axis) {
      EXPECT_GT(p[axis], -kTolerance);
      EXPECT_LT(p[axis], 1 + 1e-6);
      if (std::abs(p[axis]) < 1e-6) ++faces[2 * axis], on_surface = true;
      if (std::abs(p[axis] - 1) < 1e-6) ++faces[2 * axis + 1], on_surface = true;
    }
    EXPECT_TRUE(on_surface);
  }
  for (int f = 0; f < 6; ++f) EXPECT_GE(faces[f], 9) << "face " << f;  // a 3x3 grid on every face
}

TEST(Points, StraightLineFromAToB) {
  auto gen = generate_points(parse_wp("e{at:(1, 1) m} wr Z2 wr R{to:(4, 5) m}"), {.step_m = 0.5});
  ASSERT_TRUE(gen);
  ASSERT_EQ(gen->strokes.size(), 1u);
  EXPECT_NEAR(distance(gen->strokes[0].points.front(), {1, 1, 0}), 0, kTolerance);
  EXPECT_NEAR(distance(gen->strokes[0].points.back(), {4, 5, 0}), 0, kTolerance);
  EXPECT_EQ(gen->strokes[0].points.size(), 11u);  // 5 m at 0.5 m
}

TEST(Points, WorldFrameIsThreeOrthogonalPlanesThroughTheCorner) {
  auto gen = generate_points(parse_wp("e wr [R x R] wr Z3"), {.step_m = 0.5});
  ASSERT_TRUE(gen);
  for (const auto& p : gen->points()) {
    const int zeros = (std::abs(p[0]) < 1e-9) + (std::abs(p[1]) < 1e-9) + (std::abs(p[2]) < 1e-9);
    EXPECT_GE(zeros, 1);  // on one of the planes x=0, y=0, z=0
  }
}

TEST(Points, HugeSetsAreRefused) {
  auto gen = generate_points(parse_wp("e wr Z2 wr R2{step: 0.001 m} wr Z1000"));
  ASSERT_FALSE(gen);
  EXPECT_NE(gen.error().message.find("would exceed"), std::string::npos) << gen.error().message;
}

// A circle lies in the plane through `center` perpendicular to `axis`, with its radius.
void expect_circle(const std::string& wp, const Point3& center, const Point3& axis, double radius) {
  auto gen = generate_points(parse_wp(wp), {.angle_step_rad = M_PI / 18});
  ASSERT_TRUE(gen) << gen.error().message;
  const auto pts = gen->points();
  ASSERT_EQ(pts.size(), 36u) << wp;
  const double norm = std::hypot(axis[0], axis[1], axis[2]);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto& p = pts[i];
    EXPECT_NEAR(distance(p, center), radius, kTolerance) << wp << " point " << i;
    const double along = ((p[0] - center[0]) * axis[0] + (p[1] - center[1]) * axis[1] + (p[2] - center[2]) * axis[2]) / norm;
    EXPECT_NEAR(along, 0.0, kTolerance) << wp << " point " << i;
    // Neighbours are a chord of 10° apart, so no two points coincide.
    EXPECT_NEAR(distance(p, pts[(i + 1) % pts.size()]), 2 * radius * std::sin(M_PI / 36), kTolerance) << wp << " point " << i;
  }
}

TEST(Points, CircleLiesInThePlanePerpendicularToItsAxis) {
  expect_circle("O{axis: x}", {0, 0, 0}, {1, 0, 0}, 1.0);
  expect_circle("O{axis: y, radius: 2 m}", {0, 0, 0}, {0, 1, 0}, 2.0);
  expect_circle("O{axis: z}", {0, 0, 0}, {0, 0, 1}, 1.0);
  expect_circle("O{radius: 1 m, axis: (1, 1, 1)}", {0, 0, 0}, {1, 1, 1}, 1.0);
  expect_circle("O{center: (1, 2, 3) m, radius: 50 cm, axis: (0, -2, 1)}", {1, 2, 3}, {0, -2, 1}, 0.5);
  // The z axis keeps the start point (r, 0, 0) of Table 2.1.
  auto gen = generate_points(parse_wp("O{radius: 2 m}"));
  ASSERT_TRUE(gen);
  EXPECT_NEAR(distance(gen->points().front(), {2, 0, 0}), 0.0, kTolerance);
}

TEST(Points, NonFiniteStepsAreErrorsNotEndlessLoops) {
  const WpExpr square = parse_wp("e wr Z2 wr R wr Z4");
  for (double bad : {std::nan(""), double{INFINITY}, 0.0, -1.0}) {
    auto gen = generate_points(square, {.step_m = bad});
    ASSERT_FALSE(gen) << bad;
    EXPECT_NE(gen.error().message.find("sampling step must be a positive, finite length"), std::string::npos) << gen.error().message;
    auto arc = generate_points(parse_wp("O"), {.angle_step_rad = bad});
    ASSERT_FALSE(arc) << bad;
    EXPECT_NE(arc.error().message.find("angle step must be a positive, finite angle"), std::string::npos) << arc.error().message;
  }
}

TEST(Points, TranslationsOfADirectProductSpanIndependentAxes) {
  // [R x R x R] is R³: the unit cube's lattice, the same set as [R x R2] and [R2 x R].
  auto set_of = [](const std::string& wp) {
    auto gen = generate_points(parse_wp(wp), {.step_m = 0.5});
    EXPECT_TRUE(gen) << wp;
    std::set<std::array<long, 3>> out;
    if (gen)
      for (const auto& p : gen->points()) out.insert({std::lround(p[0] * 2), std::lround(p[1] * 2), std::lround(p[2] * 2)});
    return out;
  };
  const auto cube = set_of("e wr [R x R x R]");
  EXPECT_EQ(cube.size(), 27u);
  for (const auto& p : cube)
    for (long c : p) EXPECT_TRUE(c >= 0 && c <= 2);
  EXPECT_EQ(set_of("e wr [R x [R x R]]"), cube);
  EXPECT_EQ(set_of("e wr [[R x R] x R]"), cube);
  EXPECT_EQ(set_of("e wr [R2 x R]"), cube);
  // A Z2 range cuts every translation of the product, as it cuts both axes of R2.
  EXPECT_EQ(set_of("e wr Z2{range: [0, 2 m]} wr [R x R x R]").size(), 125u);
  EXPECT_EQ(set_of("e wr Z2{range: [0, 2 m]} wr [R x R2]"), set_of("e wr Z2{range: [0, 2 m]} wr [R x R x R]"));
}

}  // namespace
}  // namespace wpca::lang
