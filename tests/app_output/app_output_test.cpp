// `wpca perceive --json` objects and PNGs (apps/wpca: percept_json, draw_wp_set).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "draw.hpp"
#include "percept_json.hpp"
#include "wpca/perception/gravity.hpp"
#include "wpca/perception/labels.hpp"
#include "wpca/perception/perception.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"

namespace wpca::app {
namespace {

using nlohmann::json;
using robot::sim::Pose2;

const robot::sim::World& lab() {
  static const robot::sim::World w = [] {
    auto loaded = robot::sim::World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/lab.wp");
    if (!loaded) throw std::runtime_error(loaded.error().message);
    return std::move(*loaded);
  }();
  return w;
}

Eigen::Vector3d vec(const json& j) { return Eigen::Vector3d(j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()); }

struct Perceived {
  robot::DepthFrame frame;
  perception::Gravity gravity;
  wp::WpSet set;
  std::vector<perception::PlaneLabel> labels;
};

// The lab's (0,0) corner, with the simulator's true pose (a world frame for the JSON).
const Perceived& corner() {
  static const Perceived p = [] {
    Perceived out;
    const Pose2 pose{1.2, 1.2, 135.0 * M_PI / 180.0};
    out.frame = robot::sim::KinectSimulator(lab()).render(pose.isometry(), 11);
    out.gravity = perception::resolve_gravity(out.frame);
    out.set = perception::perceive(out.frame, perception::PerceptionConfig{}, out.gravity);
    out.labels = perception::label_planes(out.set, out.gravity.down_robot, out.frame.robot_T_camera.translation());
    return out;
  }();
  return p;
}

TEST(PerceptJson, KeysAndFrames) {
  const Perceived& p = corner();
  ASSERT_TRUE(p.frame.has_true_pose);
  ASSERT_GE(p.set.floor, 0);
  ASSERT_FALSE(p.set.lines.empty());
  const json j = percept_json(7, p.frame, p.set, p.labels, p.gravity);
  for (const char* key : {"frame", "timestamp_s", "status", "message", "valid_pixels", "gravity", "floor", "planes", "cylinders", "lines",
                          "points", "world_frame", "rejected_corners", "clear_ahead_m", "floor_ahead_m"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["frame"], 7);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["valid_pixels"], p.frame.valid_pixels());
  EXPECT_EQ(j["gravity"]["source"], "poses");
  EXPECT_EQ(j["floor"], p.set.floor);
  ASSERT_EQ(j["planes"].size(), p.set.planes.size());
  EXPECT_EQ(j["planes"][static_cast<std::size_t>(p.set.floor)]["label"], "floor");

  const Eigen::Isometry3d camera_T_robot = p.frame.robot_T_camera.inverse();
  for (std::size_t i = 0; i < p.set.planes.size(); ++i) {
    const json& jp = j["planes"][i];
    for (const char* key : {"label", "orientation", "support", "area_m2", "rms_m", "extent_m", "camera", "robot", "world"})
      EXPECT_TRUE(jp.contains(key)) << key;
    const auto& plane = p.set.planes[i];
    // A point of the plane (its centroid projected onto it), moved by the
    // pose, lies on the JSON's plane in each frame: n'·(T x) = d'.
    const Eigen::Vector3d on_plane = plane.centroid - plane.distance(plane.centroid) * plane.normal;
    for (const auto& [name, t] : {std::pair<const char*, Eigen::Isometry3d>{"robot", Eigen::Isometry3d::Identity()},
                                  {"camera", camera_T_robot}, {"world", p.frame.world_T_robot}}) {
      const Eigen::Vector3d n = vec(jp[name]["normal"]);
      const double d = jp[name]["offset_m"].get<double>();
      EXPECT_NEAR(n.norm(), 1.0, 1e-9) << name;
      EXPECT_NEAR(n.dot(t * on_plane), d, 1e-9) << name << " plane " << i;
      EXPECT_LT((vec(jp[name]["centroid_m"]) - t * plane.centroid).norm(), 1e-9) << name;
    }
  }
  // The floor in the world is z = 0 (the simulator's ground truth).
  const json& floor_world = j["planes"][static_cast<std::size_t>(p.set.floor)]["world"];
  EXPECT_GT(vec(floor_world["normal"]).z(), 0.999);
  EXPECT_NEAR(floor_world["offset_m"].get<double>(), 0.0, 0.02);
  // Lines: bounded ones have their ends, on the line.
  for (std::size_t i = 0; i < p.set.lines.size(); ++i) {
    const json& jl = j["lines"][i];
    ASSERT_EQ(jl["bounded"], p.set.lines[i].bounded);
    if (!p.set.lines[i].bounded) {
      EXPECT_TRUE(jl["robot"]["start_m"].is_null());
      continue;
    }
    const Eigen::Vector3d a = vec(jl["world"]["start_m"]), b = vec(jl["world"]["end_m"]);
    const Eigen::Vector3d q = vec(jl["world"]["point_m"]), dir = vec(jl["world"]["direction"]);
    EXPECT_LT((a - q).cross(dir).norm(), 1e-9);
    EXPECT_LT((b - q).cross(dir).norm(), 1e-9);
    EXPECT_LT((p.frame.world_T_robot * p.set.lines[i].start() - a).norm(), 1e-9);
  }
  for (const auto& jpt : j["points"]) {
    EXPECT_TRUE(jpt.contains("corner"));
    EXPECT_TRUE(jpt["robot"].contains("position_m"));
  }
  if (p.set.world_frame) {
    ASSERT_EQ(j["world_frame"]["robot_T_world"].size(), 16u);
    // Row-major: element (0, 3) is the x of the corner.
    EXPECT_DOUBLE_EQ(j["world_frame"]["robot_T_world"][3].get<double>(), p.set.world_frame->robot_T_world.translation().x());
  }
  // Every corner candidate turned down, with its reason (issue 19).
  ASSERT_EQ(j["rejected_corners"].size(), p.set.rejected_corners.size());
  for (std::size_t i = 0; i < p.set.rejected_corners.size(); ++i) {
    EXPECT_EQ(j["rejected_corners"][i]["reason"], p.set.rejected_corners[i].reason);
    EXPECT_EQ(j["rejected_corners"][i]["planes"][0], p.set.rejected_corners[i].plane_a);
    EXPECT_DOUBLE_EQ(j["rejected_corners"][i]["robot_position_m"][0].get<double>(), p.set.rejected_corners[i].position.x());
  }
  // The whole object survives a text round trip.
  EXPECT_EQ(json::parse(j.dump()), j);
}

TEST(PerceptJson, NonFiniteNumbersAreNullAndNoWorldWithoutAPose) {
  Perceived p = corner();
  p.frame.has_true_pose = false;
  p.set.clear_ahead_m = std::numeric_limits<double>::infinity();
  p.set.planes[0].rms_m = NAN;
  p.set.planes[0].centroid.x() = -std::numeric_limits<double>::infinity();
  wp::Cylinder c;
  c.radius_m = NAN;
  c.pixels = {1, 2, 3};
  p.set.cylinders.push_back(c);
  p.set.world_frame.reset();
  const json j = percept_json(0, p.frame, p.set, {}, p.gravity);
  EXPECT_TRUE(j["clear_ahead_m"].is_null());
  EXPECT_TRUE(j["planes"][0]["rms_m"].is_null());
  EXPECT_TRUE(j["planes"][0]["robot"]["centroid_m"][0].is_null());
  EXPECT_TRUE(j["planes"][0]["label"].is_null());  // no labels given
  EXPECT_FALSE(j["planes"][0].contains("world"));
  EXPECT_TRUE(j["world_frame"].is_null());
  ASSERT_EQ(j["cylinders"].size(), 1u);
  EXPECT_TRUE(j["cylinders"][0]["radius_m"].is_null());
  EXPECT_TRUE(j["cylinders"][0]["robot"].contains("axis"));
  EXPECT_EQ(json::parse(j.dump()), j);  // no NaN in the value: the text is the same value
  // No NaN or Infinity spelled in the text.
  const std::string text = j.dump();
  EXPECT_EQ(text.find("NaN"), std::string::npos);
  EXPECT_EQ(text.find("nan"), std::string::npos);
  EXPECT_EQ(text.find("Infinity"), std::string::npos);
}

TEST(DrawWpSet, WritesAPngWithPlanesCylindersAndSegments) {
  Perceived p = corner();
  const int w = p.frame.camera.width;
  // A cylinder patch where no plane is: its pixels are coloured too.
  wp::Cylinder c;
  for (int v = 10; v < 20; ++v)
    for (int u = 10; u < 20; ++u) c.pixels.push_back(v * w + u);
  p.set.cylinders.push_back(c);
  const auto dir = std::filesystem::temp_directory_path() / ("wpca_draw_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "frame.png").string();
  ASSERT_TRUE(draw_wp_set(p.frame, p.set, path));
  const cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, w);
  EXPECT_EQ(image.rows, p.frame.camera.height);
  // Without the primitives the cylinder's pixels look different.
  wp::WpSet nothing;
  const std::string bare = (dir / "bare.png").string();
  ASSERT_TRUE(draw_wp_set(p.frame, nothing, bare));
  const cv::Mat plain = cv::imread(bare, cv::IMREAD_COLOR);
  EXPECT_NE(image.at<cv::Vec3b>(12, 12), plain.at<cv::Vec3b>(12, 12));
  // Every floor pixel is tinted.
  std::size_t changed = 0;
  const auto& floor = p.set.planes[static_cast<std::size_t>(p.set.floor)].pixels;
  for (int px : floor) changed += image.at<cv::Vec3b>(px / w, px % w) != plain.at<cv::Vec3b>(px / w, px % w);
  EXPECT_GT(static_cast<double>(changed), 0.95 * static_cast<double>(floor.size()));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace wpca::app
