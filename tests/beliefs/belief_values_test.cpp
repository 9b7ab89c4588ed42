// The typed belief values (belief_values.hpp): the one conversion to the flat
// layout of idl/wpca.idl (written out here by hand, from the IDL's comments)
// and to JSON.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "wpca/beliefs/belief.hpp"

namespace wpca::beliefs {
namespace {

TEST(BeliefValues, FlatLayoutsAreTheIdls) {
  // BELIEF_PLANE: normal(3), offset_m, centroid(3), area_m2
  EXPECT_EQ(encode(PlaneValue{{0, 0, 1}, 0.5, {1, 2, 3}, 4}), (std::vector<double>{0, 0, 1, 0.5, 1, 2, 3, 4}));
  // BELIEF_LINE: point(3), direction(3)
  EXPECT_EQ(encode(LineValue{{1, 2, 3}, {0, 1, 0}}), (std::vector<double>{1, 2, 3, 0, 1, 0}));
  // BELIEF_POINT / BELIEF_CORNER: position(3), corner kind
  EXPECT_EQ(encode(PointValue{{1, 2, 3}, 2}), (std::vector<double>{1, 2, 3, 2}));
  EXPECT_EQ(encode(CornerValue{{1, 2, 3}, 1}), (std::vector<double>{1, 2, 3, 1}));
  // BELIEF_PLANE_PAIR: normal(3) of the first, separation_m
  EXPECT_EQ(encode(PlanePairValue{{1, 0, 0}, 2.5}), (std::vector<double>{1, 0, 0, 2.5}));
  // BELIEF_CUBE: centre(3), size(3)
  EXPECT_EQ(encode(CubeValue{{1, 2, 3}, {4, 5, 6}}), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  // BELIEF_CYLINDER: axis_point(3), axis(3), radius_m, length_m, support
  EXPECT_EQ(encode(CylinderValue{{1, 2, 3}, {0, 0, 1}, 0.2, 1.5, 300}), (std::vector<double>{1, 2, 3, 0, 0, 1, 0.2, 1.5, 300}));
  // BELIEF_POSE / BELIEF_WORLD_FRAME: 4x4 row-major
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(7, 8, 9);
  const std::vector<double> flat{1, 0, 0, 7, 0, 1, 0, 8, 0, 0, 1, 9, 0, 0, 0, 1};
  EXPECT_EQ(encode(PoseValue{T}), flat);
  EXPECT_EQ(encode(WorldFrameValue{T}), flat);
  // BELIEF_VECTOR: 3; BELIEF_ACTION, BELIEF_FACT: 1; BELIEF_IMAGE2: width, height [, fx, fy, cx, cy, camera_T_world]
  EXPECT_EQ(encode(VectorValue{{0, 0, -1}}), (std::vector<double>{0, 0, -1}));
  EXPECT_EQ(encode(ActionValue{1}), (std::vector<double>{1}));
  EXPECT_EQ(encode(FactValue{13}), (std::vector<double>{13}));
  EXPECT_EQ(encode(Image2Value{4, 3, std::nullopt}), (std::vector<double>{4, 3}));
  std::vector<double> with_camera{4, 3, 500, 501, 2, 1.5};
  with_camera.insert(with_camera.end(), flat.begin(), flat.end());
  EXPECT_EQ(encode(Image2Value{4, 3, ImageCamera{500, 501, 2, 1.5, T}}), with_camera);
  for (int t = 0; t < kBeliefTypeCount; ++t) {
    const auto type = static_cast<BeliefType>(t);
    if (flat_size(type) != 0) {
      EXPECT_EQ(encode(decode(type, std::vector<double>(flat_size(type), 0.5))).size(), flat_size(type)) << type_name(type);
    }
  }
}

TEST(BeliefValues, DecodeIsTheInverseBitForBit) {
  const double nan_payload = std::bit_cast<double>(0x7ff8000000000123ull);
  const std::vector<double> odd{-0.0, std::numeric_limits<double>::denorm_min(), nan_payload, -std::numeric_limits<double>::infinity(), 0.1 + 0.2,
                                1e300, 3, 4, 5};
  for (int t = 0; t < kBeliefTypeCount; ++t) {
    const auto type = static_cast<BeliefType>(t);
    const std::size_t n = type == BeliefType::Pose || type == BeliefType::WorldFrame ? 16 : flat_size(type) == 0 ? 1 : flat_size(type);
    std::vector<double> flat(n);
    for (std::size_t i = 0; i < n; ++i) flat[i] = odd[i % odd.size()];
    if (type == BeliefType::Image2) flat = {odd[0], odd[4]};
    const auto back = encode(decode(type, flat));
    ASSERT_EQ(back.size(), flat.size()) << type_name(type);
    for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(std::bit_cast<std::uint64_t>(back[i]), std::bit_cast<std::uint64_t>(flat[i])) << type_name(type) << " " << i;
  }
  // A short value reads NaN where numbers are missing (check_flat tells it apart).
  EXPECT_TRUE(std::isnan(decode_as<PlaneValue>({0, 0, 1}).offset_m));
  EXPECT_EQ(check_flat(BeliefType::Plane, {0, 0, 1}), "value has 3 numbers; a PLANE has 8");
  EXPECT_EQ(check_flat(BeliefType::Line, {0, 0, 1, 0, std::nan(""), 0}), "value[4] is not finite (nan)");
  EXPECT_EQ(check_flat(BeliefType::Image2, std::vector<double>(22, 1.0)), std::nullopt);
}

TEST(BeliefValues, BeliefsAreReadAndWrittenTyped) {
  Belief b;
  b.id = 5;
  b.set(PlaneValue{{0, 1, 0}, -2, {0, 2, 1}, 3});
  b.set_sigma(PlaneSigma{0.01, 0.002});
  EXPECT_EQ(b.type, BeliefType::Plane);
  EXPECT_EQ(b.as<PlaneValue>().offset_m, -2);
  EXPECT_EQ(b.as<PlaneValue>().extent_m(), std::sqrt(3.0));
  EXPECT_EQ(b.sigma<PlaneSigma>().normal_rad, 0.002);
  EXPECT_EQ(b.flat_sigma(), (std::vector<double>{0.01, 0.002}));
  EXPECT_THROW((void)b.as<LineValue>(), std::logic_error);  // a bug of the caller, named
  Eigen::Matrix3d cov;
  cov << 1, 2, 3, 2, 5, 6, 3, 6, 9;
  Belief p;
  p.set_sigma(PoseCovariance{cov});
  EXPECT_EQ(p.sigma<PoseCovariance>().covariance, cov);
}

TEST(BeliefValues, JsonNamesTheFieldsAndTheIdlsTypes) {
  EXPECT_STREQ(idl_type_name(BeliefType::Corner), "BELIEF_CORNER");
  EXPECT_STREQ(idl_type_name(BeliefType::WorldFrame), "BELIEF_WORLD_FRAME");
  EXPECT_STREQ(idl_frame_name(Frame::World), "FRAME_WORLD");
  EXPECT_STREQ(idl_frame_name(Frame::Robot), "FRAME_ROBOT");
  EXPECT_EQ(parse_type("BELIEF_CYLINDER"), BeliefType::Cylinder);
  EXPECT_EQ(parse_type("CYLINDER"), BeliefType::Cylinder);
  const auto j = value_json(CornerValue{{1, 2, std::numeric_limits<double>::infinity()}, 2});
  EXPECT_EQ(j, nlohmann::json::parse(R"({"position": [1.0, 2.0, "inf"], "kind": 2.0, "kind_name": "convex"})"));
  for (int t = 0; t < kBeliefTypeCount; ++t) {
    const auto type = static_cast<BeliefType>(t);
    const std::size_t n = flat_size(type) == 0 ? 1 : flat_size(type);
    std::vector<double> flat(n);
    for (std::size_t i = 0; i < n; ++i) flat[i] = 0.25 * static_cast<double>(i + 1);
    const auto back = value_from_json(type, value_json(decode(type, flat)));
    ASSERT_TRUE(back) << type_name(type);
    EXPECT_EQ(encode(*back), flat) << type_name(type);
  }
  EXPECT_FALSE(value_from_json(BeliefType::Plane, nlohmann::json::parse(R"({"normal": [0, 0]})")));
}

}  // namespace
}  // namespace wpca::beliefs
