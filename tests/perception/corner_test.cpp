// Concave and convex corners (thesis §3.6.7): the world frame is the inside
// of a room's corner, never a box's, a pillar's or a corridor mouth's outer
// corner.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>

#include "wpca/perception/perception.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"

namespace wpca::perception {
namespace {

using geom::CornerKind;
using robot::sim::Pose2;
using robot::sim::World;

World load(const std::string& path) {
  auto w = World::load(path);
  if (!w) throw std::runtime_error(w.error().message);
  return std::move(*w);
}

// classify_edge skips image tiles whose points all lie beyond the radius; it
// must count exactly the points a scan of every inlier counts.
TEST(ClassifyEdge, CountsExactlyWhatAFullScanCounts) {
  std::mt19937 rng(20261214);
  std::uniform_real_distribution<float> coord(-1.5f, 1.5f);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Cloud cloud;
  cloud.width = 97;  // not a multiple of the tile size
  cloud.height = 61;
  // An organized cloud: neighbouring pixels are neighbouring points (a wavy
  // surface), so most tiles lie far from a given corner and are skipped.
  for (int v = 0; v < cloud.height; ++v)
    for (int u = 0; u < cloud.width; ++u)
      cloud.points.push_back(unit(rng) < 0.05 ? Eigen::Vector3f(NAN, NAN, NAN)
                                              : Eigen::Vector3f(0.03f * u - 1.5f, 0.03f * v - 0.9f, 0.2f * std::sin(0.15f * u) + 0.01f * coord(rng)));
  Plane i;
  i.normal = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();
  i.offset_m = 0.1;
  i.rms_m = 0.004;
  Plane j;
  for (int px = 0; px < cloud.width * cloud.height; ++px)
    if (unit(rng) < 0.6) j.pixels.push_back(px);
  j.pixels.push_back(3);  // a duplicate counts twice, as before
  j.pixels.push_back(-7);  // out of range: ignored
  PerceptionConfig config;
  config.corner_min_evidence = 1;
  std::size_t counted = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d corner(coord(rng), 0.6 * coord(rng), 0.1 * coord(rng));
    const double radius = 0.1 + 0.5 * unit(rng);
    std::size_t positive = 0, negative = 0;
    const double margin = std::max(config.corner_margin_m, 3.0 * i.rms_m);
    for (int px : j.pixels) {
      if (px < 0 || static_cast<std::size_t>(px) >= cloud.points.size() || !std::isfinite(cloud.points[static_cast<std::size_t>(px)].z())) continue;
      const Eigen::Vector3d x = cloud.points[static_cast<std::size_t>(px)].cast<double>();
      if ((x - corner).squaredNorm() > radius * radius) continue;
      const double d = i.distance(x);
      positive += d > margin;
      negative += d < -margin;
    }
    const EdgeEvidence e = classify_edge(cloud, i, j, corner, radius, config);
    EXPECT_EQ(e.positive, positive) << "trial " << trial;
    EXPECT_EQ(e.negative, negative) << "trial " << trial;
    counted += positive + negative;
  }
  EXPECT_GT(counted, 1000u) << "the trials must find points near their corners";
}

World example(const std::string& name) { return load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/" + name + ".wp"); }

// A world from .wp text, through a file (World::load is the one entry point).
World from_text(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("wpca_corner_test_" + name + ".wp");
  std::ofstream(path) << text;
  World w = load(path.string());
  std::filesystem::remove(path);
  return w;
}

// The point of `set` nearest to `robot_p` (robot frame), or nullptr beyond `max_m`.
const Point* nearest_point(const WpSet& set, const Eigen::Vector3d& robot_p, double max_m) {
  const Point* best = nullptr;
  for (const auto& p : set.points)
    if ((p.position - robot_p).norm() < max_m && (!best || (p.position - robot_p).norm() < (best->position - robot_p).norm())) best = &p;
  return best;
}

Eigen::Vector3d in_robot(const Pose2& pose, const Eigen::Vector3d& world_p) { return pose.isometry().inverse() * world_p; }

// The room's inside corners: outline vertices (counter-clockwise) where the
// outline turns left. Right turns are reflex: corridor mouths, convex corners.
std::vector<Eigen::Vector2d> outline_corners(const World& w, bool inside) {
  std::vector<Eigen::Vector2d> out;
  const auto& o = w.outline();
  for (std::size_t i = 0; i < o.size(); ++i) {
    const Eigen::Vector2d a = o[(i + o.size() - 1) % o.size()], b = o[i], c = o[(i + 1) % o.size()];
    const Eigen::Vector2d e1 = b - a, e2 = c - b;
    const double cross = e1.x() * e2.y() - e1.y() * e2.x();
    if ((cross > 0) == inside) out.push_back(b);
  }
  return out;
}

class Corners : public ::testing::TestWithParam<std::string> {
 protected:
  PerceptionConfig config() const {
    PerceptionConfig c;
    c.segmenter = GetParam();
    return c;
  }
};

// The lab's (0,0) room corner from (1.2, 1.2), facing it: concave, and the world frame.
TEST_P(Corners, RoomCornerIsConcave) {
  const World lab = example("lab");
  const Pose2 pose{1.2, 1.2, 135.0 * M_PI / 180.0};
  const auto frame = robot::sim::KinectSimulator(lab).render(pose.isometry(), 11);
  const WpSet set = perceive(frame, config());
  const Point* corner = nearest_point(set, in_robot(pose, {0, 0, 0}), 0.05);
  ASSERT_NE(corner, nullptr) << describe(set);
  EXPECT_EQ(corner->corner, CornerKind::Concave) << describe(set);
  ASSERT_TRUE(set.world_frame) << describe(set);
  EXPECT_LT((set.world_frame->robot_T_world.translation() - corner->position).norm(), 0.03);
  EXPECT_NE(describe(set).find("concave"), std::string::npos);
}

// A box on the floor of a large room, its bottom corner in front of the
// robot: the edge between its two faces is convex, so the corner is.
TEST_P(Corners, BoxCornerIsConvexAndNeverTheWorldFrame) {
  const World w = from_text("box", R"(world boxroom {
  room walls { corners: [(0,0), (9,0), (9,9), (0,9)] m; height: 2.5 m; }
  box crate { size: (1.0, 1.0, 0.8) m; at: (3.0, 3.0) m; colour: (0.7, 0.55, 0.35); }
}
)");
  const Pose2 pose{1.5, 1.5, -45.0 * M_PI / 180.0};  // heading 45°: towards the box's (2.5, 2.5) corner
  const auto frame = robot::sim::KinectSimulator(w).render(pose.isometry(), 21);
  const WpSet set = perceive(frame, config());
  ASSERT_GE(set.floor, 0) << describe(set);
  const Point* corner = nearest_point(set, in_robot(pose, {2.5, 2.5, 0}), 0.05);
  ASSERT_NE(corner, nullptr) << describe(set);
  EXPECT_EQ(corner->corner, CornerKind::Convex) << describe(set);
  if (set.world_frame) {
    EXPECT_GT((set.world_frame->robot_T_world.translation() - corner->position).norm(), 0.3) << describe(set);
  }
}

// The atrium's corridor mouths are convex corners of the room outline.
TEST_P(Corners, CorridorMouthIsConvex) {
  const World atrium = example("atrium");
  const Pose2 pose{1.5, 3.0, -45.0 * M_PI / 180.0};  // heading 45°: towards the mouth at (3.5, 5)
  ASSERT_FALSE(atrium.collides({pose.x_m, pose.y_m}, 0.4));
  const auto frame = robot::sim::KinectSimulator(atrium).render(pose.isometry(), 31);
  const WpSet set = perceive(frame, config());
  const Point* corner = nearest_point(set, in_robot(pose, {3.5, 5.0, 0}), 0.08);
  ASSERT_NE(corner, nullptr) << describe(set);
  EXPECT_EQ(corner->corner, CornerKind::Convex) << describe(set);
  if (set.world_frame) {
    EXPECT_GT((set.world_frame->robot_T_world.translation() - corner->position).norm(), 0.3) << describe(set);
  }
}

INSTANTIATE_TEST_SUITE_P(Segmenters, Corners, ::testing::Values("organized", "ransac"));

double distance_to_outline(const World& w, const Eigen::Vector2d& p) {
  double best = INFINITY;
  const auto& o = w.outline();
  for (std::size_t i = 0; i < o.size(); ++i) {
    const Eigen::Vector2d a = o[i], b = o[(i + 1) % o.size()];
    const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * (b - a) - p).norm());
  }
  return best;
}

// The truly convex corners on the floor: the outline's reflex vertices
// (corridor mouths) and boxes' bottom corners, except those within 0.2 m of a
// wall (a box pushed against a wall makes a concave nook there too).
std::vector<Eigen::Vector3d> convex_corners(const World& w) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& c : outline_corners(w, false)) out.emplace_back(c.x(), c.y(), 0);
  for (const auto& p : w.polygons()) {
    if (p.name.find(".side") == std::string::npos) continue;
    for (const auto& v : p.vertices)
      if (std::abs(v.z()) < 1e-9 && distance_to_outline(w, v.head<2>()) > 0.2) out.push_back(v);
  }
  return out;
}

// Seeded poses in both worlds: no world frame at a convex corner, and no
// point there called concave; every world frame is a room corner (not the
// concave nook between a table's end and a wall: is_room_wall).
TEST(Corners, WorldFrameIsNeverAConvexCorner) {
  for (const char* name : {"lab", "atrium"}) {
    const World w = example(name);
    const robot::sim::KinectSimulator kinect(w);
    const auto inside = outline_corners(w, true);
    const auto convex = convex_corners(w);
    ASSERT_FALSE(convex.empty());
    std::mt19937_64 rng(3068);
    Eigen::AlignedBox2d box;
    for (const auto& p : w.outline()) box.extend(p);
    std::uniform_real_distribution<double> ux(box.min().x(), box.max().x()), uy(box.min().y(), box.max().y()), yaw(-M_PI, M_PI);
    int frames = 0, found = 0, at_room_corner = 0, convex_points = 0, convex_seen = 0;
    for (int tries = 0; frames < 25 && tries < 10000; ++tries) {
      const Pose2 pose{ux(rng), uy(rng), yaw(rng)};
      if (w.collides({pose.x_m, pose.y_m}, 0.4)) continue;
      const WpSet set = perceive(kinect.render(pose.isometry(), 300 + static_cast<std::uint64_t>(frames)));
      ++frames;
      for (const auto& p : set.points) {
        const Eigen::Vector3d at = pose.isometry() * p.position;
        for (const auto& c : convex)
          if ((at - c).norm() < 0.1) {
            EXPECT_NE(p.corner, CornerKind::Concave) << name << " convex corner (" << c.transpose() << ") called concave\n" << describe(set);
            ++convex_seen;
            convex_points += p.corner == CornerKind::Convex;
          }
      }
      if (!set.world_frame) continue;
      ++found;
      const Eigen::Vector3d origin = pose.isometry() * set.world_frame->robot_T_world.translation();
      for (const auto& c : convex) EXPECT_GT((origin - c).norm(), 0.1) << name << " world frame at convex corner (" << c.transpose() << ")\n" << describe(set);
      double nearest = INFINITY;
      for (const auto& c : inside) nearest = std::min(nearest, (origin - Eigen::Vector3d(c.x(), c.y(), 0)).norm());
      at_room_corner += nearest < 0.1;
      if (nearest >= 0.1) std::cout << name << ": a world frame at (" << origin.transpose() << "), " << nearest << " m from the nearest room corner\n" << describe(set);
    }
    std::cout << name << ": " << frames << " frames, " << found << " world frames (" << at_room_corner << " at room corners), " << convex_seen
              << " points at convex corners (" << convex_points << " called convex, none concave)\n";
    EXPECT_EQ(frames, 25);
    EXPECT_GT(convex_points, 0) << name;
    EXPECT_GT(found, 0) << name;
    EXPECT_EQ(at_room_corner, found) << name << ": world frames away from the room's corners";
  }
}

// Issue 19: a world frame is two bounded walls and the floor that meet
// within their extents. A partition standing 15 cm off the south wall: its
// plane and the wall's intersect on the floor at (3, 0), where no corner is;
// the candidate is rejected with the reason, and the room's true corner at
// (0, 0) in the same view is still found.
TEST(Corners, PlanesThatDoNotMeetWithinTheirExtentsAreNoWorldFrame) {
  const World w = from_text("partition", R"(world partition {
  room walls { corners: [(0,0), (9,0), (9,9), (0,9)] m; height: 2.5 m; }
  wall partition { from: (3, 0.15) m; to: (3, 4) m; height: 2.5 m; }
}
)");
  for (const double yaw_deg : {-150.0, -160.0, -170.0}) {
    SCOPED_TRACE(yaw_deg);
    const Pose2 pose{1.8, 2.2, yaw_deg * M_PI / 180.0};  // (3, 0) ahead on the left
    const WpSet set = perceive(robot::sim::KinectSimulator(w).render(pose.isometry(), 41));
    ASSERT_GE(set.floor, 0) << describe(set);
    const Eigen::Vector3d fake = in_robot(pose, {3, 0, 0});
    bool rejected = false;
    for (const auto& r : set.rejected_corners)
      if ((r.position - fake).norm() < 0.1) {
        rejected = true;
        std::cout << "rejected at (3, 0): " << r.reason << "\n";
        EXPECT_TRUE(r.reason.find("do not meet") != std::string::npos || r.reason.find("T-junction") != std::string::npos) << r.reason;
      }
    EXPECT_TRUE(rejected) << "no candidate at (3, 0) was considered\n" << describe(set);
    if (set.world_frame) {
      const Eigen::Vector3d origin = pose.isometry() * set.world_frame->robot_T_world.translation();
      EXPECT_LT(origin.head<2>().norm(), 0.05) << "world frame at (" << origin.transpose() << ")\n" << describe(set);
    }
    EXPECT_NE(describe(set).find("rejected:"), std::string::npos);
  }
}

// The classification by hand: two walls and a floor meeting inside, and the
// same planes seen from outside (a box's foot).
TEST(Corners, ClassifyEdgeBySides) {
  Cloud cloud;
  std::vector<Plane> planes(3);
  planes[0].normal = {1, 0, 0};  // x = 0, normal +x
  planes[1].normal = {0, 1, 0};  // y = 0, normal +y
  planes[2].normal = {0, 0, 1};  // z = 0
  auto add = [&](int plane, const Eigen::Vector3f& p) {
    planes[static_cast<std::size_t>(plane)].pixels.push_back(static_cast<int>(cloud.points.size()));
    cloud.points.push_back(p);
  };
  for (int i = 1; i <= 10; ++i)
    for (int k = 1; k <= 10; ++k) {
      const float s = 0.02f * static_cast<float>(i), t = 0.02f * static_cast<float>(k);
      add(0, {0, s, t});  // wall x = 0 in y, z > 0
      add(1, {s, 0, t});  // wall y = 0 in x, z > 0
      add(2, {s, t, 0});  // floor in x, y > 0
    }
  cloud.width = static_cast<int>(cloud.points.size()), cloud.height = 1;
  EXPECT_EQ(classify_corner(cloud, planes, 0, 1, 2, Eigen::Vector3d::Zero(), 0.3), CornerKind::Concave);
  // Flip the walls' normals: the walls' points now lie behind each other (a box's two faces seen from x, y < 0).
  planes[0].normal = {-1, 0, 0};
  planes[1].normal = {0, -1, 0};
  EXPECT_EQ(classify_corner(cloud, planes, 0, 1, 2, Eigen::Vector3d::Zero(), 0.3), CornerKind::Convex);
  const EdgeEvidence e = classify_edge(cloud, planes[0], planes[1], Eigen::Vector3d::Zero(), 0.3);
  EXPECT_EQ(e.kind, CornerKind::Convex);
  EXPECT_GT(e.negative, 50u);
  EXPECT_EQ(e.positive, 0u);
  // Too few points near the corner: no evidence.
  EXPECT_EQ(classify_corner(cloud, planes, 0, 1, 2, Eigen::Vector3d(5, 5, 5), 0.3), CornerKind::Unknown);
  EXPECT_EQ(classify_corner(cloud, planes, 0, 1, 7, Eigen::Vector3d::Zero(), 0.3), CornerKind::Unknown);
}

}  // namespace
}  // namespace wpca::perception
