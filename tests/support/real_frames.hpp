#pragma once
// Real 640x480 depth frames made by others (../shared/data), read with
// OpenCV/PCL and each data set's own formula (not through the project's
// readers, so the tests of those readers and of the segmenter stay apart).
// Shared by tests/perception and bench/.
#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "wpca/perception/types.hpp"

namespace wpca::real {

struct Pinhole {
  double fx, fy, cx, cy;
};

// z = raw * scale, x = (u - cx) z / fx, y = (v - cy) z / fy (camera frame; 0: no depth).
inline perception::Cloud depth_cloud(const cv::Mat& raw, const Pinhole& c, double metres_per_unit) {
  perception::Cloud cloud;
  cloud.width = raw.cols, cloud.height = raw.rows;
  cloud.points.assign(static_cast<std::size_t>(raw.total()), Eigen::Vector3f::Constant(NAN));
  for (int v = 0; v < raw.rows; ++v)
    for (int u = 0; u < raw.cols; ++u) {
      const auto d = raw.at<std::uint16_t>(v, u);
      if (d == 0) continue;
      const double z = d * metres_per_unit;
      cloud.points[static_cast<std::size_t>(v * raw.cols + u)] =
          Eigen::Vector3f(static_cast<float>((u - c.cx) * z / c.fx), static_cast<float>((v - c.cy) * z / c.fy), static_cast<float>(z));
    }
  return cloud;
}

inline cv::Mat read_depth(const std::string& path) {
  cv::Mat m = cv::imread(path, cv::IMREAD_ANYDEPTH);
  if (m.empty() || m.type() != CV_16UC1) throw std::runtime_error("cannot read a 16-bit depth PNG " + path);
  return m;
}

// SUN RGB-D's depth PNG: millimetres rotated left by 3 bits.
inline cv::Mat sun_to_mm(cv::Mat raw) {
  for (auto it = raw.begin<std::uint16_t>(); it != raw.end<std::uint16_t>(); ++it) *it = static_cast<std::uint16_t>(((*it >> 3) | (*it << 13)) & 0xFFFF);
  return raw;
}

inline perception::Cloud load_pcd(const std::string& path) {
  pcl::PointCloud<pcl::PointXYZ> pcd;
  if (pcl::io::loadPCDFile<pcl::PointXYZ>(path, pcd) != 0) throw std::runtime_error("cannot read " + path);
  perception::Cloud cloud;
  cloud.width = static_cast<int>(pcd.width), cloud.height = static_cast<int>(pcd.height);
  for (const auto& p : pcd.points) cloud.points.emplace_back(p.x, p.y, p.z);
  return cloud;
}

inline constexpr Pinhole kIclNuim{481.2, -480.0, 319.5, 239.5};   // y up
inline constexpr Pinhole kOpen3dDefault{525, 525, 319.5, 239.5};  // TUM's default, Open3D's for SUN
inline constexpr Pinhole kCapeIr{575.927, 576.408, 315.150, 230.586};  // calib_params.xml, the IR camera

struct Frame {
  std::string set, name;
  perception::Cloud cloud;  // camera frame
};

// Every real VGA frame of the data folder, grouped by set; `tum_stride`
// picks every n-th of fr1_xyz's 37 frames.
inline std::vector<Frame> all_real_frames(const std::string& root, int tum_stride = 4) {
  std::vector<Frame> out;
  for (int i = 1; i <= 5; ++i)
    out.push_back({"ICL-NUIM", fmt::format("livingroom {}", i), depth_cloud(read_depth(fmt::format("{}/iclnuim_livingroom_5/depth/{}.png", root, i)), kIclNuim, 1.0 / 5000)});
  out.push_back({"SUN", "corridor", depth_cloud(sun_to_mm(read_depth(root + "/open3d_rgbd_frames/other_formats/SUN_depth.png")), kOpen3dDefault, 0.001)});
  out.push_back({"TUM", "office", depth_cloud(read_depth(root + "/open3d_rgbd_frames/other_formats/TUM_depth.png"), kOpen3dDefault, 1.0 / 5000)});
  {
    std::ifstream list(root + "/tum_fr1_xyz_first37/depth.txt");
    std::string line;
    int k = 0;
    while (std::getline(list, line)) {
      if (line.empty() || line[0] == '#') continue;
      const std::string file = line.substr(line.find(' ') + 1);
      if (k++ % tum_stride == 0)
        out.push_back({"TUM fr1", file, depth_cloud(read_depth(root + "/tum_fr1_xyz_first37/" + file), kOpen3dDefault, 1.0 / 5000)});
    }
  }
  out.push_back({"CAPE", "tunnel", depth_cloud(read_depth(root + "/cape_tunnel_kinect1/depth_0.png"), kCapeIr, 0.001)});
  out.push_back({"PCL", "office1", load_pcd(root + "/pcl_test_clouds/office1.pcd")});
  out.push_back({"PCL", "table scene", load_pcd(root + "/pcl_test_clouds/table_scene_mug_stereo_textured.pcd")});
  return out;
}

}  // namespace wpca::real
