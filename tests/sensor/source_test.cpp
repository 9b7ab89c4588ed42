// Frame sources of the sensor service: simulated and recorded frames, one at a time.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "wpca/sensor/source.hpp"

namespace wpca::sensor {
namespace {

namespace fs = std::filesystem;

std::string lab() { return std::string(WPCA_SOURCE_DIR) + "/examples/worlds/lab.wp"; }

SimSpec lab_spec(std::uint64_t seed) {
  SimSpec s;
  s.world_path = lab();
  s.poses = {{1.2, 1.2, 135.0 * M_PI / 180.0}, {2.5, 2.0, 0.0}, {1.0, 3.0, -M_PI / 2}};
  s.seed = seed;
  return s;
}

std::vector<robot::DepthFrame> drain(FrameSource& source) {
  std::vector<robot::DepthFrame> out;
  while (true) {
    auto f = source.next();
    if (!f) {
      ADD_FAILURE() << f.error().message;
      break;
    }
    if (!*f) break;
    out.push_back(std::move(**f));
  }
  return out;
}

bool same_depth(const robot::DepthFrame& a, const robot::DepthFrame& b) {
  if (a.depth_m.size() != b.depth_m.size()) return false;
  for (std::size_t i = 0; i < a.depth_m.size(); ++i)
    if (!(a.depth_m[i] == b.depth_m[i] || (std::isnan(a.depth_m[i]) && std::isnan(b.depth_m[i])))) return false;
  return a.rgb == b.rgb;
}

// A temporary folder, removed at the end of the test.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name) : path(fs::temp_directory_path() / ("wpca_sensor_test_" + name)) { fs::remove_all(path); }
  ~TempDir() { fs::remove_all(path); }
};

TEST(SimSource, YieldsOneFramePerPoseWithItsTruePoseThenNothing) {
  auto source = SimSource::open(lab_spec(7));
  ASSERT_TRUE(source) << source.error().message;
  EXPECT_EQ((*source)->size(), 3u);
  const auto frames = drain(**source);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ((*source)->position(), 3u);
  const auto spec = lab_spec(7);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_TRUE(frames[i].has_true_pose);
    EXPECT_TRUE(frames[i].world_T_robot.isApprox(spec.poses[i].isometry(), 1e-12)) << i;
    EXPECT_DOUBLE_EQ(frames[i].timestamp_s, static_cast<double>(i) / 30.0);
    EXPECT_GT(frames[i].valid_pixels(), 100000u) << i;
    EXPECT_TRUE(frames[i].robot_T_camera.isApprox(robot::kinect_mount(), 1e-12));
  }
  // Exhausted: stays exhausted.
  auto again = (*source)->next();
  ASSERT_TRUE(again);
  EXPECT_FALSE(*again);
  EXPECT_NE((*source)->describe().find("world 'lab'"), std::string::npos) << (*source)->describe();
}

TEST(SimSource, SameSeedSameFramesOtherSeedOtherNoise) {
  auto a = SimSource::open(lab_spec(7)), b = SimSource::open(lab_spec(7)), c = SimSource::open(lab_spec(8));
  ASSERT_TRUE(a && b && c);
  const auto fa = drain(**a), fb = drain(**b), fc = drain(**c);
  ASSERT_EQ(fa.size(), 3u);
  ASSERT_EQ(fb.size(), 3u);
  ASSERT_EQ(fc.size(), 3u);
  for (std::size_t i = 0; i < fa.size(); ++i) {
    EXPECT_TRUE(same_depth(fa[i], fb[i])) << i;
    EXPECT_FALSE(same_depth(fa[i], fc[i])) << i;
  }
}

TEST(SimSource, RandomPosesAreSeededAndClear) {
  SimSpec s = lab_spec(5);
  s.poses.clear();
  s.random_count = 4;
  auto a = SimSource::open(s), b = SimSource::open(s);
  ASSERT_TRUE(a && b);
  ASSERT_EQ((*a)->size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ((*a)->poses()[i].x_m, (*b)->poses()[i].x_m);
    EXPECT_FALSE((*a)->world().collides({(*a)->poses()[i].x_m, (*a)->poses()[i].y_m}, 0.4));
  }
}

TEST(SimSource, ErrorsNameTheFile) {
  SimSpec s = lab_spec(1);
  s.world_path = "/nonexistent/world.wp";
  auto a = open_source(s);
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find("/nonexistent/world.wp"), std::string::npos) << a.error().message;
  s = lab_spec(1);
  s.world_name = "no_such_world";
  auto b = open_source(s);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("no_such_world"), std::string::npos) << b.error().message;
  s = lab_spec(1);
  s.robot_path = "/nonexistent/robot.wp";
  auto c = open_source(s);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("/nonexistent/robot.wp"), std::string::npos) << c.error().message;
}

// Small synthetic frames: frame i has depth 1 + i/10 m everywhere and pose x = i.
std::vector<robot::DepthFrame> numbered_frames(std::size_t n) {
  std::vector<robot::DepthFrame> frames;
  for (std::size_t i = 0; i < n; ++i) {
    robot::DepthFrame f;
    f.camera.width = 16, f.camera.height = 12;
    f.depth_m.assign(f.pixels(), 1.0f + 0.1f * static_cast<float>(i));
    f.timestamp_s = 0.5 * static_cast<double>(i);
    f.robot_T_camera = robot::kinect_mount();
    f.has_true_pose = true;
    f.world_T_robot = Eigen::Isometry3d(Eigen::Translation3d(static_cast<double>(i), 0, 0));
    frames.push_back(std::move(f));
  }
  return frames;
}

TEST(RecordingSource, ReadsARangeWithAStride) {
  TempDir dir("range");
  auto written = robot::write_recording(dir.path.string(), numbered_frames(8));
  ASSERT_TRUE(written) << written.error().message;
  auto source = open_source(RecordingSpec{dir.path.string(), {.first = 1, .count = 3, .stride = 2}});
  ASSERT_TRUE(source) << source.error().message;
  EXPECT_EQ((*source)->size(), 3u);
  const auto frames = drain(**source);
  ASSERT_EQ(frames.size(), 3u);
  const std::size_t expected[] = {1, 3, 5};
  for (std::size_t k = 0; k < 3; ++k) {
    const double i = static_cast<double>(expected[k]);
    EXPECT_NEAR(frames[k].depth_m[0], 1.0 + 0.1 * i, 1e-3) << k;  // whole millimetres
    EXPECT_DOUBLE_EQ(frames[k].timestamp_s, 0.5 * i);
    EXPECT_TRUE(frames[k].has_true_pose);
    EXPECT_NEAR(frames[k].world_T_robot.translation().x(), i, 1e-9);
  }
  EXPECT_NE((*source)->describe().find("frames 1..5 step 2, 3 of 8"), std::string::npos) << (*source)->describe();
}

TEST(RecordingSource, RangeBeyondTheEndGivesWhatThereIs) {
  TempDir dir("tail");
  ASSERT_TRUE(robot::write_recording(dir.path.string(), numbered_frames(4)));
  auto all = open_source(RecordingSpec{dir.path.string(), {}});
  ASSERT_TRUE(all);
  EXPECT_EQ(drain(**all).size(), 4u);
  auto tail = open_source(RecordingSpec{dir.path.string(), {.first = 3, .count = 10, .stride = 1}});
  ASSERT_TRUE(tail);
  EXPECT_EQ(drain(**tail).size(), 1u);
  auto none = open_source(RecordingSpec{dir.path.string(), {.first = 9}});
  ASSERT_TRUE(none);
  EXPECT_EQ((*none)->size(), 0u);
  EXPECT_EQ(drain(**none).size(), 0u);
}

TEST(RecordingSource, ErrorsNameTheFolderOrFile) {
  auto missing = open_source(RecordingSpec{"/nonexistent/recording", {}});
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("/nonexistent/recording"), std::string::npos) << missing.error().message;
  TempDir dir("bad");
  ASSERT_TRUE(robot::write_recording(dir.path.string(), numbered_frames(3)));
  auto zero = open_source(RecordingSpec{dir.path.string(), {.stride = 0}});
  ASSERT_FALSE(zero);
  EXPECT_NE(zero.error().message.find("stride"), std::string::npos);
  // A frame spoilt after the index was read: an error naming the PNG, at that frame.
  auto source = open_source(RecordingSpec{dir.path.string(), {}});
  ASSERT_TRUE(source);
  fs::resize_file(dir.path / "depth" / "000001.png", 10);
  auto f0 = (*source)->next();
  ASSERT_TRUE(f0 && *f0);
  auto f1 = (*source)->next();
  ASSERT_FALSE(f1);
  EXPECT_NE(f1.error().message.find("000001.png"), std::string::npos) << f1.error().message;
}

TEST(RecordingSource, ReadsTumRgbdWithTruePoses) {
  const char* env = std::getenv("WPCA_SHARED_DATA");
  const std::string folder = std::string(env && *env ? env : WPCA_SHARED_DATA) + "/tum_fr1_xyz_first37";
  ASSERT_TRUE(fs::exists(folder)) << "missing test data " << folder;
  auto source = open_source(RecordingSpec{folder, {.first = 30, .stride = 3}});
  ASSERT_TRUE(source) << source.error().message;
  const auto frames = drain(**source);
  ASSERT_EQ(frames.size(), 3u);  // 30, 33, 36
  for (const auto& f : frames) {
    EXPECT_TRUE(f.has_true_pose);
    EXPECT_EQ(f.camera.width, 640);
    EXPECT_GT(f.valid_pixels(), 100000u);
  }
  EXPECT_LT(frames[0].timestamp_s, frames[1].timestamp_s);
}

}  // namespace
}  // namespace wpca::sensor
