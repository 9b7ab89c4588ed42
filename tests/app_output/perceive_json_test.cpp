// `wpca perceive --json` on a real TUM RGB-D folder (../shared/data): the
// desk top in the world frame of the ground-truth poses, and gravity from the
// Kinect's own accelerometer (issue 9 §3).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace {

using nlohmann::json;

std::string data(const std::string& relative) {
  const char* env = std::getenv("WPCA_SHARED_DATA");
  const std::string path = std::string(env && *env ? env : WPCA_SHARED_DATA) + "/" + relative;
  if (!std::filesystem::exists(path)) ADD_FAILURE() << "missing test data " << path << " (../shared/data)";
  return path;
}

// One parsed JSON object per stdout line of `wpca perceive PATH ARGS --json`.
std::vector<json> perceive_json(const std::string& path, const std::string& args) {
  const std::string command = std::string(WPCA_BIN) + " perceive '" + path + "' " + args + " --json 2>/dev/null";
  std::vector<json> lines;
  FILE* out = popen(command.c_str(), "r");
  if (!out) {
    ADD_FAILURE() << "cannot run " << command;
    return lines;
  }
  std::string line;
  for (int c; (c = std::fgetc(out)) != EOF;) {
    if (c != '\n') {
      line.push_back(static_cast<char>(c));
      continue;
    }
    lines.push_back(json::parse(line));  // every line must be one JSON object
    line.clear();
  }
  EXPECT_EQ(pclose(out), 0) << command;
  EXPECT_TRUE(line.empty()) << "an unterminated last line: " << line;
  return lines;
}

Eigen::Vector3d vec(const json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }
double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / M_PI; }

// The desk: frame 0's largest horizontal plane; in later frames the plane
// nearest to it in the world frame.
struct Desk {
  Eigen::Vector3d normal;
  double offset;
  std::string orientation;
};
std::vector<Desk> desk_track(const std::vector<json>& frames) {
  std::vector<Desk> track;
  for (const auto& f : frames) {
    const json* best = nullptr;
    double best_cost = INFINITY;
    for (const auto& p : f.at("planes")) {
      if (!p.contains("world")) continue;
      const Eigen::Vector3d n = vec(p["world"]["normal"]);
      const double d = p["world"]["offset_m"].get<double>();
      const double cost = track.empty() ? (p["orientation"] == "horizontal" ? -p["support"].get<double>() : INFINITY)
                                        : angle_deg(n, track.front().normal) * M_PI / 180 + std::abs(d - track.front().offset);
      if (cost < best_cost) best_cost = cost, best = &p;
    }
    if (!best) {
      ADD_FAILURE() << "frame " << f["frame"] << ": no desk plane in the world frame";
      continue;
    }
    track.push_back({vec((*best)["world"]["normal"]), (*best)["world"]["offset_m"].get<double>(), (*best)["orientation"].get<std::string>()});
  }
  return track;
}

TEST(PerceiveJson, TumDeskTopInTheWorldFrameOfTheGroundTruthPoses) {
  const auto frames = perceive_json(data("tum_fr1_xyz_first37"), "--gravity poses");
  ASSERT_EQ(frames.size(), 37u);
  for (const auto& f : frames) {
    ASSERT_EQ(f["gravity"]["source"], "poses") << f["frame"];
    // The TUM world's z is up: down in the robot (= camera) frame is Rᵀ(0, 0, -1), a unit vector.
    EXPECT_NEAR(vec(f["gravity"]["down_robot"]).norm(), 1.0, 1e-9);
  }
  const auto track = desk_track(frames);
  ASSERT_EQ(track.size(), 37u);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double mean_offset = 0;
  for (const auto& d : track) mean += d.normal, mean_offset += d.offset / 37.0;
  double max_angle = 0, max_offset = 0;
  int horizontal = 0;
  for (const auto& d : track) {
    max_angle = std::max(max_angle, angle_deg(d.normal, mean));
    max_offset = std::max(max_offset, std::abs(d.offset - mean_offset));
    horizontal += d.orientation == "horizontal";
  }
  std::cout << "desk top in the TUM world over 37 frames: normal spread " << max_angle << "°, offset spread ±" << max_offset * 100 << " cm, "
            << horizontal << " frames labelled horizontal\n";
  EXPECT_LT(angle_deg(mean, Eigen::Vector3d::UnitZ()), 10.0);  // a desk top faces up
  EXPECT_LT(max_angle, 6.0);     // RealData.TumDeskPlaneCoincidesAcrossFramesInTheWorld's bounds
  EXPECT_LT(max_offset, 0.05);
  EXPECT_EQ(horizontal, 37);
}

TEST(PerceiveJson, TumAccelerometerGivesTheGroundTruthDownAndAHorizontalDesk) {
  const auto by_poses = perceive_json(data("tum_fr1_xyz_first37"), "--gravity poses");
  const auto by_accelerometer = perceive_json(data("tum_fr1_xyz_first37"), "--gravity accelerometer");
  ASSERT_EQ(by_poses.size(), 37u);
  ASSERT_EQ(by_accelerometer.size(), 37u);
  double worst = 0;
  for (std::size_t i = 0; i < 37; ++i) {
    ASSERT_EQ(by_accelerometer[i]["gravity"]["source"], "accelerometer");
    worst = std::max(worst, angle_deg(vec(by_accelerometer[i]["gravity"]["down_robot"]), vec(by_poses[i]["gravity"]["down_robot"])));
    // The largest plane facing up against the accelerometer's down is labelled horizontal.
    bool desk_horizontal = false;
    for (const auto& p : by_accelerometer[i]["planes"])
      if (p["support"].get<double>() > 20000 && p["orientation"] == "horizontal") desk_horizontal = true;
    EXPECT_TRUE(desk_horizontal) << "frame " << i;
  }
  std::cout << "accelerometer down vs ground-truth down: at most " << worst << "° apart\n";
  // The Kinect's accelerometer sits about 5° off the depth camera's axes
  // (Reader.TumAccelerometerAxesAgreeWithGroundTruthUp: mean 4.7°), and the
  // hand's motion adds a few degrees more within the 0.2 s mean.
  EXPECT_LT(worst, 10.0);
}

TEST(PerceiveJson, EveryLineIsOneFrameWithItsPrimitivesInTheCameraAndRobotFrames) {
  const auto frames = perceive_json(data("tum_fr1_xyz_first37"), "--first 3 --count 2");
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0]["frame"], 3);
  EXPECT_EQ(frames[1]["frame"], 4);
  for (const auto& f : frames)
    for (const auto& p : f["planes"]) {
      ASSERT_TRUE(p.contains("camera") && p.contains("robot") && p.contains("world"));
      // TUM: the robot is the camera, so the two frames agree.
      EXPECT_LT(angle_deg(vec(p["camera"]["normal"]), vec(p["robot"]["normal"])), 1e-6);
    }
}

}  // namespace
