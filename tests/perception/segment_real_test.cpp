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
// camera has a negative fy (y up). Every large plane of every frame (10,000
// pixels or more) is one of the room's named surfaces; each surface is one
// plane in every frame that sees it (counted from the depth pixels on it,
// not from the segmenter), and the planes of one surface agree across the
// frames within 1° and 2 cm.
//
// Why 2 cm and not 1: the depth is noise-free (the walls fit with 0.3-0.5 mm
// rms, and in each frame walls, floor and ceiling meet at 90° to within
// 0.1°), but pose.txt is not exact: the left wall, four clean fits, lies at
// x = -1.1025, -1.1245, -1.1183, -1.0963 m in frames 1, 2, 4, 5 (±1.4 cm
// about its mean), each frame's whole room turned by up to 0.6° about y.
// A plane off by 5 cm, or split, or missing in a frame that sees its surface
// fails.
namespace icl {

// A named surface n·x = d of the room in the world of pose.txt (y up): the
// nominal planes, to the centimetre (the room stands 1.4° about y from the
// frame's axes). Planes are named within 10° / 15 cm of one.
struct Surface {
  const char* name;
  Eigen::Vector3d normal;
  double offset_m;
};
const std::vector<Surface>& surfaces() {
  static const std::vector<Surface> all = [] {
    std::vector<Surface> s{{"left wall", {1, 0, 0.024}, -1.11},      {"back wall (the painting's)", {0.024, 0, -1}, -1.12},
                           {"right wall (the door's)", {-1, 0, -0.024}, -3.84}, {"ceiling", {0, -1, 0}, -1.12},
                           {"floor", {0, 1, 0}, -1.38},                {"sofa seat", {0, 1, 0}, -0.86},
                           {"sofa front", {0.024, 0, -1}, -0.06}};
    for (auto& x : s) x.normal.normalize();
    return s;
  }();
  return all;
}
constexpr double kNameAngleDeg = 10, kNameOffsetM = 0.15;
constexpr double kAgreeAngleDeg = 1.0, kAgreeOffsetM = 0.02;
constexpr std::size_t kLarge = 10000;  // pixels: the room's large surfaces

int name_of(const Eigen::Vector3d& n, double d) {
  int best = -1;
  double best_score = 1e9;
  for (std::size_t k = 0; k < surfaces().size(); ++k) {
    const Surface& s = surfaces()[k];
    const double angle = angle_deg(n, s.normal), off = std::abs(d - s.offset_m);
    if (angle >= kNameAngleDeg || off >= kNameOffsetM) continue;
    const double score = angle / kNameAngleDeg + off / kNameOffsetM;
    if (score < best_score) best = static_cast<int>(k), best_score = score;
  }
  return best;
}

// The pixels of a frame on a surface: within 3 cm of its nominal plane (the
// poses are good to 2 cm) where the depth's own normal (from the pixels 3
// apart around it) is within 10° of the surface's.
std::size_t pixels_on(const Cloud& cloud, const Eigen::Isometry3d& world_T_camera, const Surface& s) {
  std::size_t n = 0;
  const int w = static_cast<int>(cloud.width), h = static_cast<int>(cloud.height), k = 3;
  const auto at = [&](int u, int v) { return world_T_camera * cloud.points[static_cast<std::size_t>(v * w + u)].cast<double>(); };
  for (int v = k; v < h - k; ++v)
    for (int u = k; u < w - k; ++u) {
      const Eigen::Vector3f& p = cloud.points[static_cast<std::size_t>(v * w + u)];
      if (!p.allFinite()) continue;
      const Eigen::Vector3d x = world_T_camera * p.cast<double>();
      if (std::abs(s.normal.dot(x) - s.offset_m) > 0.03) continue;
      const Eigen::Vector3d du = at(u + k, v) - at(u - k, v), dv = at(u, v + k) - at(u, v - k);
      if (!du.allFinite() || !dv.allFinite()) continue;
      const Eigen::Vector3d normal = du.cross(dv).normalized();
      if (std::abs(normal.dot(s.normal)) > std::cos(10 * M_PI / 180)) ++n;
    }
  return n;
}

}  // namespace icl

TEST(SegmentReal, IclNuimRoomSurfacesAgreeAcrossFiveFramesOnePlaneEach) {
  std::ifstream poses(data("iclnuim_livingroom_5/pose.txt"));
  struct Seen {
    Eigen::Vector3d normal;
    double offset;
    int frame;
    std::size_t support;
  };
  const auto& named = icl::surfaces();
  std::vector<std::map<int, Seen>> by_surface(named.size());  // surface -> frame -> its plane there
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
      if (p.support < icl::kLarge) continue;
      const Eigen::Vector3d n = world_T_camera.linear() * p.normal;
      const Seen s{n, p.offset_m + n.dot(world_T_camera.translation()), i, p.support};
      const int k = icl::name_of(s.normal, s.offset);
      const std::string where = fmt::format("frame {}: plane n ({:+.4f} {:+.4f} {:+.4f}) d {:+.4f} m in the world, {} px", i, n.x(), n.y(), n.z(),
                                            s.offset, p.support);
      if (k < 0) {
        ADD_FAILURE() << where << " is none of the room's surfaces";
        continue;
      }
      std::cout << "  " << where << ": " << named[static_cast<std::size_t>(k)].name << "\n";
      auto& frames = by_surface[static_cast<std::size_t>(k)];
      EXPECT_FALSE(frames.count(i)) << where << ": a second plane on the " << named[static_cast<std::size_t>(k)].name << " (a split surface)";
      if (!frames.count(i) || frames.at(i).support < s.support) frames[i] = s;
    }
    // Every surface the frame sees (20,000 of its pixels on it) is a plane of it.
    for (std::size_t k = 0; k < named.size(); ++k) {
      const std::size_t on = icl::pixels_on(cloud, world_T_camera, named[k]);
      std::cout << fmt::format("  frame {}: {} px on the {}{}\n", i, on, named[k].name, by_surface[k].count(i) ? "" : " (no large plane)");
      if (on >= 2 * icl::kLarge) {
        EXPECT_TRUE(by_surface[k].count(i)) << "frame " << i << " sees the " << named[k].name << " (" << on << " px) but has no plane of it";
      }
    }
  }
  // The planes of one surface agree: within 1° and 2 cm of their mean.
  int across_frames = 0;
  for (std::size_t k = 0; k < named.size(); ++k) {
    const auto& frames = by_surface[k];
    if (frames.empty()) continue;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    double offset = 0;
    for (const auto& [frame, s] : frames) normal += s.normal, offset += s.offset;
    normal.normalize();
    offset /= static_cast<double>(frames.size());
    std::cout << fmt::format("{}: n ({:+.4f} {:+.4f} {:+.4f}) d {:+.4f} m, in {} frame(s)\n", named[k].name, normal.x(), normal.y(), normal.z(), offset,
                             frames.size());
    if (frames.size() >= 2) ++across_frames;
    for (const auto& [frame, s] : frames) {
      EXPECT_LT(angle_deg(s.normal, normal), icl::kAgreeAngleDeg) << named[k].name << " in frame " << frame;
      EXPECT_LT(std::abs(s.offset - offset), icl::kAgreeOffsetM) << named[k].name << " in frame " << frame;
    }
  }
  EXPECT_GE(across_frames, 6);  // both walls, floor, ceiling, the sofa's seat and front, each in two frames or more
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
