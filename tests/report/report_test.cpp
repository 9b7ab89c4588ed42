// The run report: TUM text that parses back, and the bird's-eye PNG
// (written, readable, the right colours where the trajectories and walls are).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include "report.hpp"

namespace wpca::report {
namespace {

namespace fs = std::filesystem;

const robot::sim::World& lab() {
  static const robot::sim::World world = [] {
    auto w = robot::sim::World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/lab.wp");
    if (!w) throw std::runtime_error(w.error().message);
    return *w;
  }();
  return world;
}

// A fresh folder per test process, removed at the end (kept when a test failed, to look at).
struct Scratch : ::testing::Environment {
  static fs::path& dir() {
    static fs::path d;
    return d;
  }
  void TearDown() override {
    if (!dir().empty() && !::testing::UnitTest::GetInstance()->Failed()) fs::remove_all(dir());
  }
};
[[maybe_unused]] const auto* const kScratch = ::testing::AddGlobalTestEnvironment(new Scratch);

fs::path scratch() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("wpca_report_test_" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    Scratch::dir() = d;
    return d;
  }();
  return dir;
}

Eigen::Isometry3d pose_xy_yaw(double x_m, double y_m, double yaw_rad) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translate(Eigen::Vector3d(x_m, y_m, 0));
  p.rotate(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
  return p;
}

// From (0.5, 2.5) to (2.0, 2.5) in the lab: clear of the furniture.
std::vector<Stamped> straight_line(double y_m) {
  std::vector<Stamped> out;
  for (int i = 0; i <= 15; ++i) out.push_back({0.1 * i, pose_xy_yaw(0.5 + 0.1 * i, y_m, -M_PI / 2)});  // y forward: facing +x
  return out;
}

beliefs::Belief plane(const Eigen::Vector3d& normal, double offset_m, const Eigen::Vector3d& centroid, double area_m2, beliefs::Frame frame) {
  beliefs::Belief b;
  b.type = beliefs::BeliefType::Plane;
  b.set(beliefs::PlaneValue{normal, offset_m, centroid, area_m2});
  b.frame = frame;
  return b;
}

cv::Vec3b pixel(const cv::Mat& image, const Eigen::Vector2d& px) {
  return image.at<cv::Vec3b>(static_cast<int>(std::lround(px.y())), static_cast<int>(std::lround(px.x())));
}

// Whether some pixel within 1 px of `px` matches (anti-aliased lines).
template <typename Pred>
bool near_pixel(const cv::Mat& image, const Eigen::Vector2d& px, Pred pred) {
  for (int dv = -1; dv <= 1; ++dv)
    for (int du = -1; du <= 1; ++du)
      if (pred(pixel(image, px + Eigen::Vector2d(du, dv)))) return true;
  return false;
}

bool green(const cv::Vec3b& bgr) { return bgr[1] > 120 && bgr[0] < 80 && bgr[2] < 80; }
bool red(const cv::Vec3b& bgr) { return bgr[2] > 150 && bgr[0] < 80 && bgr[1] < 80; }
bool blue(const cv::Vec3b& bgr) { return bgr[0] > 150 && bgr[2] < 80; }

TEST(Tum, ParsesBackWithUnitQuaternions) {
  std::vector<Stamped> poses;
  for (int i = 0; i < 5; ++i) {
    Eigen::Isometry3d p = pose_xy_yaw(0.25 * i, -0.5 * i, 0.7 * i);
    p.rotate(Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitX()));
    p.translation().z() = 0.01 * i;
    poses.push_back({1.5 + 0.033 * i, p});
  }
  const std::string text = tum_trajectory(poses, "wpca run lab\nseed 7");
  std::istringstream in(text);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "# wpca run lab seed 7");  // one header line
  std::size_t count = 0;
  std::string line;
  while (std::getline(in, line)) {
    ASSERT_LT(count, poses.size());
    std::istringstream fields(line);
    double t, tx, ty, tz, qx, qy, qz, qw;
    ASSERT_TRUE(fields >> t >> tx >> ty >> tz >> qx >> qy >> qz >> qw) << line;
    std::string rest;
    EXPECT_FALSE(fields >> rest) << line;
    const Stamped& s = poses[count];
    EXPECT_NEAR(t, s.t_s, 1e-6);
    EXPECT_TRUE(Eigen::Vector3d(tx, ty, tz).isApprox(s.pose.translation(), 1e-5) || s.pose.translation().norm() < 1e-9);
    const Eigen::Quaterniond q(qw, qx, qy, qz);
    EXPECT_NEAR(q.norm(), 1.0, 1e-5);
    EXPECT_GE(qw, 0.0);
    EXPECT_TRUE(q.normalized().toRotationMatrix().isApprox(s.pose.linear(), 1e-5));
    ++count;
  }
  EXPECT_EQ(count, poses.size());
  EXPECT_EQ(tum_trajectory({}, ""), "#\n");
}

TEST(BirdsEye, LabPngHasTheTrajectoriesAndWallsWhereTheyAre) {
  BirdsEye in;
  in.world = &lab();
  in.world_frame_known = true;  // sim_T_world = identity: the lab's origin corner
  in.truth = straight_line(2.5);
  in.estimated = straight_line(2.2);
  in.beliefs.push_back(plane({1, 0, 0}, 0.0, {0.0, 2.0, 1.25}, 4.0, beliefs::Frame::World));  // the west wall, y 1..3
  in.beliefs.push_back(plane({0, 0, 1}, 0.0, {2.5, 2.0, 0.0}, 20.0, beliefs::Frame::World));  // the floor: not drawn
  in.beliefs.push_back(plane({1, 0, 0}, 3.0, {3.0, 2.0, 1.25}, 4.0, beliefs::Frame::Robot));  // robot frame: not drawn
  in.title = "lab, seed 1";
  const fs::path png = scratch() / "lab.png";
  auto done = draw_birds_eye(in, png.string());
  ASSERT_TRUE(done) << done.error().message;

  const cv::Mat image = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  // 5.6 x 4.6 m at ~100 px/m, plus caption and legend.
  EXPECT_GE(image.cols, 600);
  EXPECT_LE(image.cols, 1000);
  EXPECT_GE(image.rows, 450);
  EXPECT_LE(image.rows, 750);

  auto layout = birds_eye_layout(in);
  ASSERT_TRUE(layout) << layout.error().message;
  EXPECT_EQ(layout->width_px, image.cols);
  EXPECT_EQ(layout->height_px, image.rows);
  EXPECT_NEAR(layout->px_per_m, 100.0, 1e-9);
  EXPECT_TRUE(near_pixel(image, layout->pixel_of({1.25, 2.5}), green));
  EXPECT_TRUE(near_pixel(image, layout->pixel_of({1.25, 2.2}), blue));
  EXPECT_TRUE(near_pixel(image, layout->pixel_of({0.0, 2.0}), red));  // the wall belief over the true west wall
  EXPECT_FALSE(near_pixel(image, layout->pixel_of({3.0, 2.0}), red));
  EXPECT_FALSE(near_pixel(image, layout->pixel_of({2.5, 2.0}), red));
  // y up: the truth (y = 2.5) is above the estimate (y = 2.2).
  EXPECT_LT(layout->pixel_of({1.0, 2.5}).y(), layout->pixel_of({1.0, 2.2}).y());
}

TEST(BirdsEye, AtriumIsWiderThanHighWithItsPillars) {
  auto atrium = robot::sim::World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/atrium.wp");
  ASSERT_TRUE(atrium) << atrium.error().message;
  BirdsEye in;
  in.world = &*atrium;
  const fs::path png = scratch() / "atrium.png";
  ASSERT_TRUE(draw_birds_eye(in, png.string()));
  const cv::Mat image = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_GT(image.cols, 1200);  // 12 m
  EXPECT_GT(image.rows, 800);   // 8 m with the corridors
  auto layout = birds_eye_layout(in);
  ASSERT_TRUE(layout);
  const cv::Vec3b pillar = pixel(image, layout->pixel_of(atrium->cylinders()[0].center));
  EXPECT_LT(pillar[0], 250);  // filled, not background
  EXPECT_EQ(pillar[0], pillar[2]);  // grey
}

TEST(BirdsEye, BeforeTheWorldFrameEveryBeliefIsDrawnInTheStartFrame) {
  BirdsEye in;
  in.sim_T_world = pose_xy_yaw(1.0, 1.0, 0.0);  // the start pose
  in.beliefs.push_back(plane({1, 0, 0}, 1.0, {1.0, 0.0, 1.0}, 1.0, beliefs::Frame::Robot));
  auto layout = birds_eye_layout(in);
  ASSERT_TRUE(layout) << layout.error().message;
  const fs::path png = scratch() / "start.png";
  ASSERT_TRUE(draw_birds_eye(in, png.string()));
  const cv::Mat image = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_TRUE(near_pixel(image, layout->pixel_of({2.0, 1.0}), red));
}

TEST(BirdsEye, UnwritablePathGivesAnErrorNamingIt) {
  BirdsEye in;
  in.world = &lab();
  auto done = draw_birds_eye(in, "/nonexistent/dir/x.png");
  ASSERT_FALSE(done);
  EXPECT_EQ(done.error().code, ErrorCode::Io);
  EXPECT_NE(done.error().message.find("/nonexistent/dir/x.png"), std::string::npos) << done.error().message;
}

TEST(BirdsEye, NothingToDrawGivesAnError) {
  const fs::path png = scratch() / "empty.png";
  auto done = draw_birds_eye(BirdsEye{}, png.string());
  ASSERT_FALSE(done);
  EXPECT_NE(done.error().message.find(png.string()), std::string::npos) << done.error().message;
  EXPECT_FALSE(fs::exists(png));
  // Beliefs that draw nothing (the floor, NaN) are nothing too.
  BirdsEye only_floor;
  only_floor.beliefs.push_back(plane({0, 0, 1}, 0.0, {0, 0, 0}, 10.0, beliefs::Frame::World));
  only_floor.beliefs.push_back(plane({1, 0, 0}, 0.0, {NAN, 0, 1}, 1.0, beliefs::Frame::World));
  EXPECT_FALSE(draw_birds_eye(only_floor, png.string()));
  EXPECT_FALSE(birds_eye_layout(only_floor));
  // A known world frame alone is something: its axes.
  BirdsEye only_frame;
  only_frame.world_frame_known = true;
  EXPECT_TRUE(birds_eye_layout(only_frame));
}

}  // namespace
}  // namespace wpca::report
