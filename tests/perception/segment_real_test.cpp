// The organized segmenter on real and rendered frames made by others
// (../shared/data): one plane per surface, cylinders for curved walls.
// Frames are read with OpenCV and each data set's own formula (real_frames.hpp),
// not through the project's readers, so the two check each other.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include <fmt/format.h>

#include "support/real_frames.hpp"

#include "wpca/perception/perception.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"
#include "wpca/robot/sim/world.hpp"

namespace wpca::perception {
namespace {

std::string data(const std::string& relative) {
  const char* env = std::getenv("WPCA_SHARED_DATA");
  const std::string path = std::string(env && *env ? env : WPCA_SHARED_DATA) + "/" + relative;
  if (!std::filesystem::exists(path)) ADD_FAILURE() << "missing test data " << path << " (../shared/data)";
  return path;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * 180 / M_PI; }

// Planes of one physical surface: normals within 3° and offsets within 3 cm.
bool coplanar(const Plane& a, const Plane& b) {
  const double flip = a.normal.dot(b.normal) < 0 ? -1 : 1;
  return angle_deg(a.normal, flip * b.normal) < 3 && std::abs(a.offset_m - flip * b.offset_m) < 0.03;
}

void print(const std::string& what, const OrganizedResult& r) {
  std::cout << what << ": " << r.planes.size() << " planes, " << r.cylinders.size() << " cylinders, noise " << r.sigma_m(1) * 1000 << " mm at 1 m, "
            << r.sigma_m(3) * 1000 << " mm at 3 m\n";
  for (const auto& p : r.planes)
    std::cout << fmt::format("  plane n ({:+.3f} {:+.3f} {:+.3f}) d {:+.3f} m, {} px, {:.2f} m², rms {:.1f} mm, centroid ({:.2f} {:.2f} {:.2f})\n",
                             p.normal.x(), p.normal.y(), p.normal.z(), p.offset_m, p.support, p.area_m2, p.rms_m * 1000, p.centroid.x(),
                             p.centroid.y(), p.centroid.z());
  for (const auto& c : r.cylinders)
    std::cout << fmt::format("  cylinder r {:.3f} m, axis ({:+.3f} {:+.3f} {:+.3f}) through ({:.2f} {:.2f} {:.2f}), length {:.2f} m, {} px, {:.2f} m², rms {:.1f} mm, {}\n",
                             c.radius_m, c.axis.x(), c.axis.y(), c.axis.z(), c.axis_point.x(), c.axis_point.y(), c.axis_point.z(), c.length_m,
                             c.support, c.area_m2, c.rms_m * 1000, c.convex ? "convex" : "concave");
}

// ICL-NUIM living room, 5 rendered frames with camera-to-world poses; its
// camera has a negative fy (y up).
TEST(SegmentReal, IclNuimRoomSurfacesAgreeAcrossFiveFramesOnePlaneEach) {
    std::ifstream poses(data("iclnuim_livingroom_5/pose.txt"));
  struct Seen {
    Eigen::Vector3d normal;
    double offset;
    int frame;
    std::size_t support;
  };
  std::vector<Seen> seen;
  for (int i = 1; i <= 5; ++i) {
    double tx, ty, tz, qx, qy, qz, qw;
    ASSERT_TRUE(poses >> tx >> ty >> tz >> qx >> qy >> qz >> qw);
    Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
    world_T_camera.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    world_T_camera.translation() = Eigen::Vector3d(tx, ty, tz);
    const Cloud cloud = real::depth_cloud(real::read_depth(data(fmt::format("iclnuim_livingroom_5/depth/{}.png", i))), real::kIclNuim, 1.0 / 5000);
    const auto result = organized_segment(cloud);
    print(fmt::format("ICL-NUIM frame {}", i), result);
    for (const auto& p : result.planes) {
      if (p.support < 10000) continue;  // the room's large surfaces
      const Eigen::Vector3d n = world_T_camera.linear() * p.normal;
      seen.push_back({n, p.offset_m + n.dot(world_T_camera.translation()), i, p.support});
    }
  }
  // Group the large planes by surface in the world.
  std::vector<std::vector<Seen>> surfaces;
  for (const auto& s : seen) {
    bool placed = false;
    for (auto& group : surfaces)
      if (angle_deg(group.front().normal, s.normal) < 5 && std::abs(group.front().offset - s.offset) < 0.05) {
        group.push_back(s);
        placed = true;
        break;
      }
    if (!placed) surfaces.push_back({s});
  }
  int room_surfaces = 0;
  for (const auto& group : surfaces) {
    std::cout << fmt::format("surface n ({:+.3f} {:+.3f} {:+.3f}) d {:+.3f}: seen {} times\n", group.front().normal.x(), group.front().normal.y(),
                             group.front().normal.z(), group.front().offset, group.size());
    // One plane per surface per frame: two planes of one frame on it are a
    // split surface unless they stand apart (the painting hangs 2.2 cm in
    // front of its wall, a surface of its own).
    for (std::size_t a = 0; a < group.size(); ++a)
      for (std::size_t b = a + 1; b < group.size(); ++b)
        if (group[a].frame == group[b].frame) {
          EXPECT_FALSE(angle_deg(group[a].normal, group[b].normal) < 2 && std::abs(group[a].offset - group[b].offset) < 0.015)
              << "a surface split in two in frame " << group[a].frame;
        }
    // The surface as each frame saw it: its largest plane there.
    std::map<int, Seen> by_frame;
    for (const auto& s : group)
      if (!by_frame.count(s.frame) || by_frame.at(s.frame).support < s.support) by_frame[s.frame] = s;
    if (by_frame.size() < 2) continue;
    ++room_surfaces;
    const Seen& first = by_frame.begin()->second;
    for (const auto& [frame, s] : by_frame) {
      EXPECT_LT(angle_deg(s.normal, first.normal), 2.0) << "frame " << frame;
      EXPECT_LT(std::abs(s.offset - first.offset), 0.03) << "frame " << frame;
    }
  }
  EXPECT_GE(room_surfaces, 4);  // two walls, floor, ceiling, each seen in at least two frames
}


// Does a set of planes hold a surface more than once?
int copies_of(const std::vector<Plane>& planes, const Plane& surface) {
  int n = 0;
  for (const auto& p : planes) n += coplanar(p, surface) ? 1 : 0;
  return n;
}

// The floor in a camera frame whose y axis points roughly down: the plane
// facing up (normal within 35° of -y) farthest below the camera.
int camera_floor(const std::vector<Plane>& planes) {
  int best = -1;
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const Plane& p = planes[i];
    if (angle_deg(p.normal, Eigen::Vector3d(0, -1, 0)) > 35 || p.area_m2 < 0.3) continue;
    // n·x = d with n towards the camera: the plane lies at distance -d... d is negative below the camera.
    if (best < 0 || p.offset_m < planes[static_cast<std::size_t>(best)].offset_m) best = static_cast<int>(i);
  }
  return best;
}

// SUN RGB-D office corridor: depth mm = v rotated right by 3 bits; Open3D's intrinsics.
TEST(SegmentReal, SunCorridorGivesManhattanPlanesEachOnce) {
  const auto result = organized_segment(
      real::depth_cloud(real::sun_to_mm(real::read_depth(data("open3d_rgbd_frames/other_formats/SUN_depth.png"))), real::kOpen3dDefault, 0.001));
  print("SUN corridor", result);
  std::vector<const Plane*> large;
  for (const auto& p : result.planes)
    if (p.area_m2 >= 1.0) large.push_back(&p);  // the corridor's walls, floor, ceiling, cabinets (an open door is less)
  ASSERT_GE(large.size(), 4u);
  for (std::size_t a = 0; a < large.size(); ++a) {
    const double range = large[a]->centroid.norm();
    if (range < 4.0) {
      EXPECT_LE(large[a]->rms_m, std::max(0.02, 2 * result.sigma_m(range))) << "plane " << a;
    }
    for (const auto& p : result.planes)
      if (&p != large[a]) {
        EXPECT_FALSE(coplanar(p, *large[a])) << fmt::format("plane ({:+.3f} {:+.3f} {:+.3f}) {:+.3f} m is split: ({:+.3f} {:+.3f} {:+.3f}) {:+.3f} m",
                                                           large[a]->normal.x(), large[a]->normal.y(), large[a]->normal.z(), large[a]->offset_m,
                                                           p.normal.x(), p.normal.y(), p.normal.z(), p.offset_m);
      }
    // Manhattan within 4 m (beyond, SUN's depth is too coarse for 3°).
    for (std::size_t b = a + 1; b < large.size(); ++b) {
      if (range >= 4.0 || large[b]->centroid.norm() >= 4.0) continue;
      const double angle = angle_deg(large[a]->normal, large[b]->normal);
      const double off_manhattan = std::min({angle, std::abs(angle - 90), std::abs(180 - angle)});
      EXPECT_LT(off_manhattan, 3.0) << "planes " << a << " and " << b << " meet at " << angle << "°";
    }
  }
}

// A TUM RGB-D office frame (metres = v / 5000): the floor is one plane.
TEST(SegmentReal, TumOfficeFloorIsOnePlane) {
  const auto result = organized_segment(
      real::depth_cloud(real::read_depth(data("open3d_rgbd_frames/other_formats/TUM_depth.png")), real::kOpen3dDefault, 1.0 / 5000));
  print("TUM office", result);
  const int floor = camera_floor(result.planes);
  ASSERT_GE(floor, 0);
  EXPECT_EQ(copies_of(result.planes, result.planes[static_cast<std::size_t>(floor)]), 1);
  EXPECT_GT(result.planes[static_cast<std::size_t>(floor)].area_m2, 1.0);
}

// PCL's organized office scene: its floor is one plane.
TEST(SegmentReal, PclOfficeFloorIsOnePlane) {
  const auto result = organized_segment(real::load_pcd(data("pcl_test_clouds/office1.pcd")));
  print("PCL office1", result);
  const int floor = camera_floor(result.planes);
  ASSERT_GE(floor, 0);
  EXPECT_EQ(copies_of(result.planes, result.planes[static_cast<std::size_t>(floor)]), 1);
}

// CAPE's tunnel (a raw Kinect v1 IR-camera frame, millimetres): the floor is
// one plane of at least 2 m², the curved wall one cylinder and no planes.
TEST(SegmentReal, CapeTunnelFloorIsOnePlaneAndTheWallOneCylinder) {
  // The IR camera of calib_params.xml, with its distortion (k3 = -1.01: a straight wall bends without it).
  robot::DepthFrame frame;
  frame.camera = {640, 480, 575.92685448804468, 576.40791601093247, 315.15026356388171, 230.58580662101753,
                  -4.5096285298902479e-02, 2.3953450975051985e-01, -9.5873062860576726e-03, -2.9427017385906013e-03, -1.0147872415919272e+00, 0.4, 8.0};
  const cv::Mat raw = real::read_depth(data("cape_tunnel_kinect1/depth_0.png"));
  for (auto it = raw.begin<std::uint16_t>(); it != raw.end<std::uint16_t>(); ++it) frame.depth_m.push_back(*it ? *it * 0.001f : NAN);
  const auto result = organized_segment(back_project(frame, false));
  print("CAPE tunnel", result);
  const int floor = camera_floor(result.planes);
  ASSERT_GE(floor, 0);
  const Plane& f = result.planes[static_cast<std::size_t>(floor)];
  EXPECT_GE(f.area_m2, 2.0);
  EXPECT_EQ(copies_of(result.planes, f), 1);
  ASSERT_GE(result.cylinders.size(), 1u);
  const Cylinder& wall = result.cylinders.front();
  EXPECT_FALSE(wall.convex);  // seen from inside
  EXPECT_GT(wall.area_m2, 2.0);
  // No plane besides the floor is a facet of the wall: none of more than a
  // fiftieth of the wall's pixels lies on the cylinder (2,624 px at the far
  // end, 3 m away, where the wall leaves the fitted circle, still do).
  for (std::size_t i = 0; i < result.planes.size(); ++i) {
    if (static_cast<int>(i) == floor || result.planes[i].support * 50 < wall.support) continue;
    const Eigen::Vector3d c = result.planes[i].centroid - wall.axis_point;
    const double radial = (c - c.dot(wall.axis) * wall.axis).norm();
    EXPECT_GT(std::abs(radial - wall.radius_m), 0.1) << "plane " << i << " is a facet of the wall";
  }
}

// The atrium's pillars, rendered: each pillar well in view is one cylinder
// with its true radius and a vertical axis through its true centre.
TEST(SegmentSim, AtriumPillarsAreCylindersWithTheirTrueRadiusAndAxis) {
  auto world = robot::sim::World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/atrium.wp");
  ASSERT_TRUE(world) << world.error().message;
  const robot::sim::KinectSimulator kinect(*world);
  const std::vector<robot::sim::Pose2> poses{{3.0, 3.2, M_PI}, {6.0, 3.0, M_PI}, {9.0, 3.5, M_PI - 0.3}, {1.5, 3.2, M_PI},
                                             {7.5, 2.6, M_PI + 0.2}, {4.5, 3.4, M_PI}, {10.5, 3.0, M_PI}, {6.0, 2.2, M_PI + 0.5}};
  int checked = 0;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    std::vector<int> labels;
    const auto frame = kinect.render(poses[k].isometry(), 40 + k, 0.0, &labels);
    const auto result = organized_segment(back_project(frame, true));
    print(fmt::format("atrium pose {}", k), result);
    for (std::size_t c = 0; c < world->cylinders().size(); ++c) {
      const int id = static_cast<int>(world->polygons().size() + c);
      // Well in view: many pixels, none on the image's left or right border.
      std::size_t count = 0;
      bool at_border = false;
      for (std::size_t i = 0; i < labels.size(); ++i) {
        if (labels[i] != id) continue;
        ++count;
        const int u = static_cast<int>(i) % frame.camera.width;
        at_border = at_border || u < 2 || u >= frame.camera.width - 2;
      }
      if (count < 5000 || at_border) continue;
      const auto& pillar = world->cylinders()[c];
      const Eigen::Isometry3d robot_T_world = frame.world_T_robot.inverse();
      const Eigen::Vector3d centre = robot_T_world * Eigen::Vector3d(pillar.center.x(), pillar.center.y(), 1.0);
      const Eigen::Vector3d up = robot_T_world.linear() * Eigen::Vector3d::UnitZ();
      int matches = 0;
      for (const auto& cyl : result.cylinders) {
        const Eigen::Vector3d d = cyl.axis_point - centre;
        const double axis_distance = (d - d.dot(up) * up).norm();
        if (axis_distance > 0.2) continue;
        ++matches;
        const double tilt = std::min(angle_deg(cyl.axis, up), angle_deg(-cyl.axis, up));
        std::cout << fmt::format("  {}: {} px, radius {:.3f} m (true {:.3f}), axis off {:.3f} m, tilt {:.2f}°\n", pillar.name, count, cyl.radius_m,
                                 pillar.radius_m, axis_distance, tilt);
        EXPECT_NEAR(cyl.radius_m, pillar.radius_m, 0.02) << pillar.name;
        EXPECT_LT(tilt, 2.0) << pillar.name;
        EXPECT_LT(axis_distance, 0.02) << pillar.name;
        EXPECT_TRUE(cyl.convex) << pillar.name;
      }
      EXPECT_EQ(matches, 1) << pillar.name << " from pose " << k << " (" << count << " px)";
      // And no plane is a facet of it.
      for (const auto& p : result.planes) {
        const Eigen::Vector3d d = p.centroid - centre;
        EXPECT_GT((d - d.dot(up) * up).norm(), pillar.radius_m + 0.1) << "a plane on " << pillar.name;
      }
      ++checked;
    }
  }
  EXPECT_GE(checked, 4);
}

}  // namespace
}  // namespace wpca::perception
