// wpca::core: errors, Expected, units and geometry value types.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "wpca/core/error.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/core/geometry.hpp"
#include "wpca/core/units.hpp"

namespace wpca {
namespace {

constexpr double kTol = 1e-12;

Expected<int> parse_digit(char c) {
  if (c < '0' || c > '9') return Error{ErrorCode::Parse, std::string("not a digit: ") + c, SourceLocation{"in.txt", 3, 7}};
  return c - '0';
}

TEST(Error, CarriesCodeMessageAndLocation) {
  auto bad = parse_digit('x');
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::Parse);
  EXPECT_EQ(bad.error().message, "not a digit: x");
  ASSERT_TRUE(bad.error().where.has_value());
  EXPECT_EQ(bad.error().where->file, "in.txt");
  EXPECT_EQ(bad.error().to_string(), "in.txt:3:7: not a digit: x");
}

TEST(Error, WithoutLocationPrintsTheMessageOnly) {
  const Error e{ErrorCode::Io, "cannot read 'a.wp'"};
  EXPECT_FALSE(e.where.has_value());
  EXPECT_EQ(e.to_string(), "cannot read 'a.wp'");
  EXPECT_EQ(SourceLocation({"", 2, 5}).to_string(), "2:5");
  EXPECT_EQ(SourceLocation({"f.wp", 0, 0}).to_string(), "f.wp");
}

TEST(Error, CodeNamesAreDistinct) {
  EXPECT_STREQ(error_code_name(ErrorCode::Io), "io");
  EXPECT_STREQ(error_code_name(ErrorCode::Parse), "parse");
  EXPECT_STREQ(error_code_name(ErrorCode::Invalid), "invalid");
  EXPECT_STREQ(error_code_name(ErrorCode::NotFound), "not-found");
  EXPECT_STREQ(error_code_name(ErrorCode::Unsupported), "unsupported");
  EXPECT_STREQ(error_code_name(ErrorCode::Internal), "internal");
}

TEST(Expected, HoldsAValue) {
  auto ok = parse_digit('7');
  ASSERT_TRUE(ok.has_value());
  EXPECT_EQ(*ok, 7);
  *ok = 8;
  EXPECT_EQ(ok.value(), 8);
  Expected<std::string> s = std::string("abc");
  EXPECT_EQ(s->size(), 3u);
}

TEST(Units, ScaleToMetresAndRadians) {
  using units::Unit;
  EXPECT_DOUBLE_EQ(units::si_scale(Unit::Centimetre), 0.01);
  EXPECT_DOUBLE_EQ(units::si_scale(Unit::Millimetre), 0.001);
  EXPECT_DOUBLE_EQ(units::si_scale(Unit::Metre), 1.0);
  EXPECT_DOUBLE_EQ(units::si_scale(Unit::None), 1.0);
  EXPECT_DOUBLE_EQ(units::si_scale(Unit::Radian), 1.0);
  EXPECT_NEAR(90.0 * units::si_scale(Unit::Degree), 1.5707963267948966, kTol);  // pi/2 written out
  EXPECT_NEAR(units::deg_to_rad(180.0), 3.141592653589793, kTol);
  EXPECT_NEAR(units::rad_to_deg(units::deg_to_rad(-117.864)), -117.864, kTol);
}

TEST(Units, Kinds) {
  using units::Unit;
  for (Unit u : {Unit::Metre, Unit::Centimetre, Unit::Millimetre}) {
    EXPECT_TRUE(units::is_length(u));
    EXPECT_FALSE(units::is_angle(u));
  }
  for (Unit u : {Unit::Degree, Unit::Radian}) {
    EXPECT_TRUE(units::is_angle(u));
    EXPECT_FALSE(units::is_length(u));
  }
  EXPECT_FALSE(units::is_length(Unit::None));
  EXPECT_FALSE(units::is_angle(Unit::None));
  EXPECT_STREQ(units::symbol(Unit::Millimetre), "mm");
  EXPECT_STREQ(units::symbol(Unit::Degree), "deg");
  EXPECT_STREQ(units::symbol(Unit::None), "");
}

TEST(Geometry, PlaneDistanceAndTransform) {
  // The floor z = 0 seen from a camera 0.82 m up: in the camera's frame
  // (identity rotation) the floor is z = -0.82.
  const geom::Plane floor{Eigen::Vector3d::UnitZ(), 0.0};
  EXPECT_NEAR(floor.distance(Eigen::Vector3d(3, 4, 2)), 2.0, kTol);
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
  world_T_camera.translation() = Eigen::Vector3d(1, 2, 0.82);
  const geom::Plane in_camera = floor.transformed(world_T_camera.inverse());
  EXPECT_NEAR(in_camera.offset_m, -0.82, kTol);
  // Independent check: a point on the floor, mapped into the camera frame, lies on the plane.
  const Eigen::Vector3d p_world(5, -3, 0);
  EXPECT_NEAR(in_camera.distance(world_T_camera.inverse() * p_world), 0.0, kTol);
  // And under a rotation about x by 90 degrees.
  Eigen::Isometry3d a_T_b = Eigen::Isometry3d::Identity();
  a_T_b.linear() = Eigen::AngleAxisd(units::deg_to_rad(90), Eigen::Vector3d::UnitX()).toRotationMatrix();
  a_T_b.translation() = Eigen::Vector3d(0, 1, 0);
  const geom::Plane in_a = floor.transformed(a_T_b);
  EXPECT_NEAR(in_a.normal.y(), -1.0, kTol);  // R_x(90°) maps z to -y
  EXPECT_NEAR(in_a.distance(a_T_b * p_world), 0.0, kTol);
}

TEST(Geometry, LineDistance) {
  const geom::Line x_axis{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()};
  EXPECT_NEAR(x_axis.distance(Eigen::Vector3d(7, 3, 4)), 5.0, kTol);
}

}  // namespace
}  // namespace wpca
