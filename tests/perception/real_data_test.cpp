// Real data made by others (../shared/data, see its README.md).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>

#include <opencv2/imgcodecs.hpp>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "wpca/perception/perception.hpp"
#include "wpca/robot/reader.hpp"
#include "wpca/robot/recording.hpp"

namespace wpca::perception {
namespace {

// ../shared/data beside the repository, or $WPCA_SHARED_DATA.
std::string data(const std::string& relative) {
  const char* env = std::getenv("WPCA_SHARED_DATA");
  const std::string path = std::string(env && *env ? env : WPCA_SHARED_DATA) + "/" + relative;
  if (!std::filesystem::exists(path)) ADD_FAILURE() << "missing test data " << path << " (../shared/data)";
  return path;
}

template <typename PointT>
Cloud load_pcd(const std::string& path) {
  pcl::PointCloud<PointT> pcd;
  Cloud cloud;
  if (pcl::io::loadPCDFile<PointT>(path, pcd) != 0) {
    ADD_FAILURE() << "cannot read " << path;
    return cloud;
  }
  cloud.width = static_cast<int>(pcd.width);
  cloud.height = static_cast<int>(pcd.height);
  for (const auto& p : pcd.points) cloud.points.emplace_back(p.x, p.y, p.z);
  return cloud;
}

TEST(RealData, RansacRecoversThePlaneOfPclsOwnTest) {
  // PCL's test_sample_consensus_plane_models: threshold 3 cm, > 2000 inliers,
  // a/d = -0.8964, b/d = -0.5868, c/d = -1.208.
  const Cloud cloud = load_pcd<pcl::PointXYZ>(data("pcl_test_clouds/sac_plane_test.pcd"));
  ASSERT_EQ(cloud.points.size(), 3283u);
  RansacConfig config;
  config.subsample = 1;
  config.distance_threshold_m = 0.03;
  config.min_support = 500;
  const auto planes = ransac_planes(cloud, config);
  ASSERT_FALSE(planes.empty());
  const Plane& p = planes.front();
  EXPECT_GT(p.support, 2000u);
  // Our plane is n·x = d; PCL's is a x + b y + c z + d' = 0 with d' = -d.
  const double d_pcl = -p.offset_m;
  EXPECT_NEAR(p.normal.x() / d_pcl, -0.8964, 0.1);
  EXPECT_NEAR(p.normal.y() / d_pcl, -0.5868, 0.1);
  EXPECT_NEAR(p.normal.z() / d_pcl, -1.208, 0.1);
}

TEST(RealData, BackProjectionMatchesTheCloudPclExpects) {
  // PCL's test_grabbers: z = d / 1000, x = (u - 320) z / 525, y = (v - 240) z / 525.
  const std::string tiff = data("pcl_grabber_kinect_frames/tiff/frame_20121214T142255.814212_depth.tiff");
  const cv::Mat depth = cv::imread(tiff, cv::IMREAD_ANYDEPTH);
  ASSERT_FALSE(depth.empty());
  ASSERT_EQ(depth.type(), CV_16UC1);
  robot::DepthFrame frame;
  frame.camera.width = 640, frame.camera.height = 480;
  frame.camera.fx = frame.camera.fy = 525.0, frame.camera.cx = 320.0, frame.camera.cy = 240.0;
  frame.camera.k1 = frame.camera.k2 = frame.camera.p1 = frame.camera.p2 = frame.camera.k3 = 0.0;
  frame.depth_m.resize(frame.pixels());
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const auto raw = depth.at<std::uint16_t>(v, u);
      frame.depth_m[static_cast<std::size_t>(v * 640 + u)] = raw == 0 ? NAN : static_cast<float>(raw * 0.001);
    }
  const Cloud ours = back_project(frame, false);
  const Cloud pcl_cloud = load_pcd<pcl::PointXYZRGBA>(data("pcl_grabber_kinect_frames/pcd/frame_20121214T142255.814212.pcd"));
  ASSERT_EQ(pcl_cloud.points.size(), ours.points.size());
  std::size_t valid = 0;
  for (std::size_t i = 0; i < ours.points.size(); ++i) {
    const auto& a = ours.points[i];
    const auto& b = pcl_cloud.points[i];
    ASSERT_EQ(std::isfinite(a.z()), std::isfinite(b.z())) << i;
    if (!std::isfinite(a.z())) continue;
    ++valid;
    ASSERT_NEAR(a.x(), b.x(), 1e-5) << i;
    ASSERT_NEAR(a.y(), b.y(), 1e-5) << i;
    ASSERT_NEAR(a.z(), b.z(), 1e-5) << i;
  }
  EXPECT_EQ(valid, 271575u);  // the README's count of valid pixels
}

// A PCD read as a frame (points_camera): back-projection gives PCL's own points,
// moved by the mount, whatever the (default) intrinsics say.
TEST(RealData, BackProjectionUsesThePointsOfAPcdFrame) {
  const std::string path = data("pcl_test_clouds/office1.pcd");
  robot::ReadOptions options;
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();
  mount.translation() = Eigen::Vector3d(0.1, 0.2, 0.3);
  options.mount = mount;
  auto reader = robot::RecordingReader::open(path, options);
  ASSERT_TRUE(reader) << reader.error().message;
  auto frame = reader->next();
  ASSERT_TRUE(frame && *frame);
  const Cloud camera = back_project(**frame, false);
  const Cloud robot = back_project(**frame, true);
  const Cloud pcl_cloud = load_pcd<pcl::PointXYZ>(path);
  ASSERT_EQ(camera.points.size(), pcl_cloud.points.size());
  EXPECT_EQ(camera.width, 640);
  EXPECT_EQ(camera.valid_count(), 254456u);  // README: 254456 valid points
  for (std::size_t i = 0; i < pcl_cloud.points.size(); i += 37) {
    const Eigen::Vector3f& p = pcl_cloud.points[i];
    if (!p.allFinite()) {
      EXPECT_FALSE(camera.points[i].allFinite()) << i;
      continue;
    }
    EXPECT_EQ(camera.points[i], p) << i;
    EXPECT_TRUE(robot.points[i].isApprox(p + Eigen::Vector3f(0.1f, 0.2f, 0.3f), 1e-6f)) << i;
  }
}

TEST(RealData, TumDeskPlaneCoincidesAcrossFramesInTheWorld) {
  auto frames = robot::read_recording(data("tum_fr1_xyz_first37"));
  ASSERT_TRUE(frames) << frames.error().message;
  ASSERT_EQ(frames->size(), 37u);
  std::vector<Eigen::Vector3d> normals;
  std::vector<double> offsets;
  for (const auto& f : *frames) {
    ASSERT_TRUE(f.has_true_pose);
    const Cloud cloud = back_project(f, false);
    const auto planes = organized_planes(cloud);
    ASSERT_FALSE(planes.empty());
    // Every plane into the world by the ground-truth camera pose; the desk is
    // the largest plane of the first frame, and in each later frame the
    // plane nearest to it.
    std::size_t best = 0;
    double best_cost = INFINITY;
    for (std::size_t k = 0; k < planes.size(); ++k) {
      const Eigen::Vector3d n = f.world_T_robot.linear() * planes[k].normal;
      const double d = planes[k].offset_m + n.dot(f.world_T_robot.translation());
      const double cost = normals.empty() ? -static_cast<double>(planes[k].support)
                                          : std::acos(std::clamp(n.dot(normals.front()), -1.0, 1.0)) + std::abs(d - offsets.front());
      if (cost < best_cost) best_cost = cost, best = k;
    }
    const Eigen::Vector3d n = f.world_T_robot.linear() * planes[best].normal;
    normals.push_back(n);
    offsets.push_back(planes[best].offset_m + n.dot(f.world_T_robot.translation()));
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& n : normals) mean += n;
  mean.normalize();
  double max_angle = 0, mean_offset = 0, max_offset_dev = 0;
  for (double o : offsets) mean_offset += o / static_cast<double>(offsets.size());
  for (std::size_t i = 0; i < normals.size(); ++i) {
    max_angle = std::max(max_angle, std::acos(std::clamp(normals[i].dot(mean), -1.0, 1.0)) * 180 / M_PI);
    max_offset_dev = std::max(max_offset_dev, std::abs(offsets[i] - mean_offset));
  }
  std::cout << "TUM fr1_xyz, largest plane in 37 frames, in the world: normal spread " << max_angle << " deg, offset spread ±"
            << max_offset_dev * 100 << " cm\n";
  // Kinect v1 depth is biased (fr1 is uncalibrated): the desk bends by a few degrees.
  EXPECT_LT(max_angle, 6.0);
  EXPECT_LT(max_offset_dev, 0.05);
}

TEST(RealData, BothSegmentersRunOnPclsOrganizedScenes) {
  for (const char* file : {"pcl_test_clouds/office1.pcd", "pcl_test_clouds/table_scene_mug_stereo_textured.pcd"}) {
    const Cloud cloud = load_pcd<pcl::PointXYZ>(data(file));
    ASSERT_EQ(cloud.width, 640) << file;
    ASSERT_EQ(cloud.height, 480) << file;
    const auto organized = organized_planes(cloud);
    const auto ransac = ransac_planes(cloud);
    ASSERT_FALSE(organized.empty()) << file;
    ASSERT_FALSE(ransac.empty()) << file;
    // Real clouds: the planes found are flat and large.
    EXPECT_GT(organized.front().support, 1000u) << file;
    EXPECT_LT(organized.front().rms_m, 0.03) << file;
    std::cout << file << ": organized " << organized.size() << " planes (largest " << organized.front().support << " px), RANSAC "
              << ransac.size() << " planes\n";
  }
}

}  // namespace
}  // namespace wpca::perception
