// The generative back end: Table 2.1 shapes as point sets.
#include <cmath>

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

}  // namespace
}  // namespace wpca::lang
