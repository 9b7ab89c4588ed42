// The simulated Symmbot: ray-cast geometry, determinism, recordings and the
// Table 3.1 / Eq. 3.3 motion model.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <numeric>

#include "wpca/robot/pose_value.hpp"
#include "wpca/robot/recording.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"
#include "wpca/wplang/frontend.hpp"

namespace wpca::robot::sim {
namespace {

const World& lab() {
  static const World world = [] {
    auto w = World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/lab.wp");
    if (!w) throw std::runtime_error(w.error().message);
    return *w;
  }();
  return world;
}

TEST(World, LabHasFloorFourWallsAndFurniture) {
  const World& w = lab();
  EXPECT_EQ(w.outline().size(), 4u);
  EXPECT_EQ(w.structural_planes().size(), 5u);  // floor + 4 walls
  EXPECT_GT(w.polygons().size(), 20u);          // box faces, poster
  // Walls face into the room.
  for (const auto* p : w.structural_planes()) {
    const Eigen::Vector3d centre(2.5, 2.0, 1.0);
    EXPECT_GT(p->normal.dot(centre) - p->offset_m, 0.0) << p->name;
  }
}

TEST(World, AStartOutsideTheRoomIsOutsideTheWorldNotInAWall) {
  // Issue 19: --start 100,100,0 was "inside a wall or an obstacle".
  const World& w = lab();
  EXPECT_TRUE(w.inside({2.5, 2.0}));
  EXPECT_FALSE(w.inside({100, 100}));
  EXPECT_FALSE(w.inside({std::nan(""), 1.0}));
  const double r = 0.17;
  EXPECT_TRUE(check_start(w, {1.6, 2.6, 0.1}, r));
  auto outside = check_start(w, {100, 100, 0}, r);
  ASSERT_FALSE(outside);
  EXPECT_NE(outside.error().message.find("is outside the world 'lab'"), std::string::npos) << outside.error().message;
  EXPECT_EQ(outside.error().message.find("inside a wall"), std::string::npos) << outside.error().message;
  auto wall = check_start(w, {0.05, 2.0, 0}, r);  // in the room, touching the west wall
  ASSERT_FALSE(wall);
  EXPECT_NE(wall.error().message.find("is inside a wall or an obstacle of world 'lab'"), std::string::npos) << wall.error().message;
  auto nan = check_start(w, {1.0, 1.0, std::numeric_limits<double>::infinity()}, r);
  ASSERT_FALSE(nan);
  EXPECT_NE(nan.error().message.find("must be finite"), std::string::npos) << nan.error().message;
}

TEST(World, AtriumHasPillarsAndCorridors) {
  auto w = World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/atrium.wp");
  ASSERT_TRUE(w) << w.error().message;
  EXPECT_GE(w->outline().size(), 12u);
  EXPECT_GE(w->cylinders().size(), 4u);
  EXPECT_TRUE(w->collides({w->cylinders()[0].center.x(), w->cylinders()[0].center.y()}, 0.17));
}

// Even-odd test against the outline (the world's own is private).
bool inside_outline(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& q) {
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[j];
    if ((a.y() > q.y()) != (b.y() > q.y()) && q.x() < (b.x() - a.x()) * (q.y() - a.y()) / (b.y() - a.y()) + a.x()) inside = !inside;
  }
  return inside;
}

// Every room corner: on the floor and an outline vertex, axes horizontal,
// orthonormal (these rooms have right-angled walls), right-handed and pointing
// into the room.
void expect_room_corners_are_frames(const World& w) {
  for (const auto& c : w.room_corners()) {
    SCOPED_TRACE(::testing::Message() << "corner (" << c.position.x() << ", " << c.position.y() << ")");
    EXPECT_EQ(c.position.z(), 0.0);
    EXPECT_TRUE(std::any_of(w.outline().begin(), w.outline().end(), [&](const Eigen::Vector2d& v) { return (v - c.position.head<2>()).norm() < 1e-12; }));
    EXPECT_NEAR(c.x_axis.norm(), 1.0, 1e-12);
    EXPECT_NEAR(c.y_axis.norm(), 1.0, 1e-12);
    EXPECT_NEAR(c.x_axis.z(), 0.0, 1e-12);
    EXPECT_NEAR(c.y_axis.z(), 0.0, 1e-12);
    EXPECT_NEAR(c.x_axis.dot(c.y_axis), 0.0, 1e-12);
    EXPECT_TRUE(c.x_axis.cross(c.y_axis).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
    const Eigen::Vector3d in = c.position + 0.2 * (c.x_axis + c.y_axis);
    EXPECT_TRUE(inside_outline(w.outline(), in.head<2>()));
  }
}

TEST(World, LabHasFourRoomCorners) {
  const auto corners = lab().room_corners();
  EXPECT_EQ(corners.size(), 4u);
  expect_room_corners_are_frames(lab());
  // The origin corner: x along the west wall's normal (east), y along the south wall's (north).
  const auto origin = std::find_if(corners.begin(), corners.end(), [](const RoomCorner& c) { return c.position.isZero(); });
  ASSERT_NE(origin, corners.end());
  EXPECT_TRUE(origin->x_axis.isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(origin->y_axis.isApprox(Eigen::Vector3d::UnitY()));
}

TEST(World, AtriumHasEightConcaveCornersAndFourReflexOnesExcluded) {
  auto w = World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/atrium.wp");
  ASSERT_TRUE(w) << w.error().message;
  EXPECT_EQ(w->room_corners().size(), 8u);  // 12 outline vertices; the corridors' 4 mouths are reflex
  expect_room_corners_are_frames(*w);
  for (const auto& c : w->room_corners()) EXPECT_FALSE(c.position.y() == 5.0 && c.position.x() > 1.0 && c.position.x() < 11.0);
}

TEST(World, LShapedRoomWrittenClockwiseHasFiveRoomCorners) {
  lang::DiagnosticSink sink;
  const lang::SourceFile file{"l.wp", "world w { room r { corners: [(0,4), (2,4), (2,2), (4,2), (4,0), (0,0)] m; height: 2 m; } }"};
  auto program = lang::parse_program(file, sink);
  ASSERT_TRUE(program.has_value());
  auto w = World::from_program(*program);
  ASSERT_TRUE(w) << w.error().message;
  const auto corners = w->room_corners();
  EXPECT_EQ(corners.size(), 5u);
  for (const auto& c : corners) EXPECT_FALSE(c.position.isApprox(Eigen::Vector3d(2, 2, 0))) << "the reflex corner";
  expect_room_corners_are_frames(*w);
}

TEST(World, UncheckedDeclarationsGiveErrorsNotCrashes) {
  // from_program is public: a program that never went through the checker must not crash it.
  auto build = [](const std::string& text) {
    lang::DiagnosticSink sink;
    const lang::SourceFile file{"w.wp", text};
    auto program = lang::parse_program(file, sink);
    EXPECT_TRUE(program.has_value());
    return World::from_program(*program);
  };
  EXPECT_FALSE(build("world w { room r { corners: [(0,0), (1,0)] m; height: 2 m; } }"));
  EXPECT_FALSE(build("world w { room r { corners: [(0,0), (4,0), (4,4)] m; } plane p { corners: [(1,1)] m; } }"));
  EXPECT_FALSE(build("shape s = e;"));  // no world at all
  // Required properties have no defaults in the schema: an error naming the item and the property.
  auto missing = build("world w { room r { corners: [(0,0), (4,0), (4,4), (0,4)] m; } box b { } cylinder c { } }");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().message, "world 'w': room 'r' needs the property 'height' (a length (m, cm, mm))");
  auto no_size = build("world w { room r { corners: [(0,0), (4,0), (4,4), (0,4)] m; height: 2 m; } box b { at: (1, 1) m; } }");
  ASSERT_FALSE(no_size);
  EXPECT_EQ(no_size.error().message, "world 'w': box 'b' needs the property 'size' (a tuple of lengths like (1.6, 0.8, 0.75) m)");
  EXPECT_EQ(no_size.error().code, ErrorCode::Invalid);
}

TEST(World, RayHitsTheWallAtTheRightDistance) {
  const auto hit = lab().intersect({1.0, 3.0, 1.0}, {-1.0, 0.0, 0.0}, 10.0);  // clear of the poster
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 1.0, 1e-9);  // the west wall is x = 0
  EXPECT_NEAR(hit->normal.x(), 1.0, 1e-9);
}

TEST(Kinect, IdealDepthMatchesTheGeometry) {
  KinectNoise none;
  none.enabled = false;
  const KinectSimulator kinect(lab(), CameraIntrinsics::kinect_v2(), kinect_mount(), none);
  // The camera is tilted down 27.864°: its principal ray meets the floor.
  const Pose2 pose{1.0, 2.5, -M_PI / 2};  // facing east (+X), nothing on the floor ahead
  const DepthFrame f = kinect.render(pose.isometry(), 1);
  EXPECT_EQ(f.camera.width, 512);
  EXPECT_EQ(f.camera.height, 424);
  // The principal ray hits the floor: z = 0.82 / sin(27.864°) along the axis, minus nothing.
  const int u = static_cast<int>(std::lround(f.camera.cx)), v = static_cast<int>(std::lround(f.camera.cy));
  const double expected = 0.82 / std::sin(27.864 * M_PI / 180.0);
  EXPECT_NEAR(f.depth(u, v), expected, 0.01);
  // Nothing closer than 0.5 m or farther than 4.5 m.
  for (float d : f.depth_m)
    if (std::isfinite(d)) {
      EXPECT_GE(d, 0.5f);
      EXPECT_LE(d, 4.5f);
    }
}

TEST(Kinect, SameSeedSameBytesOtherSeedOtherNoise) {
  const KinectSimulator kinect(lab());
  const Pose2 pose{1.2, 1.2, 135.0 * M_PI / 180.0};
  const DepthFrame a = kinect.render(pose.isometry(), 42), b = kinect.render(pose.isometry(), 42), c = kinect.render(pose.isometry(), 43);
  ASSERT_EQ(a.depth_m.size(), b.depth_m.size());
  EXPECT_EQ(std::memcmp(a.depth_m.data(), b.depth_m.data(), a.depth_m.size() * sizeof(float)), 0);
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_NE(std::memcmp(a.depth_m.data(), c.depth_m.data(), a.depth_m.size() * sizeof(float)), 0);
  // Noise and dropout leave NaN holes, but most pixels have depth.
  EXPECT_LT(a.valid_pixels(), a.pixels());
  EXPECT_GT(a.valid_pixels(), a.pixels() * 8 / 10);
}

// The tiled renderer (the default) against the reference: World::intersect
// (the BVH) per pixel with libm's acos and pow in the noise (the same draws).
// The same nearest hit and tie rule; the tiled noise's table-driven acos and
// z sqrt(z) differ from libm by ~1e-16, far below
// every rounding step (whole millimetres, 8-bit colour), so the frames are
// required to be the same bytes: depth, RGB and labels, on poses in the lab and
// the atrium, upright and tilted, near furniture and pillars, inside and outside
// the room, with and without noise, on 1 and 3 threads.
struct FrameDiff {
  std::size_t depth = 0, rgb = 0, labels = 0;
};

FrameDiff compare_renderers(const World& world, const Eigen::Isometry3d& world_T_robot, std::uint64_t seed, bool noise, unsigned threads) {
  KinectNoise model;
  model.enabled = noise;
  KinectSimulator reference(world, CameraIntrinsics::kinect_v2(), kinect_mount(), model), tiled = reference;
  reference.set_options({1, KinectRenderer::PerPixelRay});
  tiled.set_options({threads, KinectRenderer::Tiled});
  std::vector<int> want_labels, got_labels;
  const DepthFrame want = reference.render(world_T_robot, seed, 0.0, &want_labels), got = tiled.render(world_T_robot, seed, 0.0, &got_labels);
  FrameDiff d;
  for (std::size_t i = 0; i < want.depth_m.size(); ++i) {
    d.depth += std::memcmp(&want.depth_m[i], &got.depth_m[i], sizeof(float)) != 0;
    d.labels += want_labels[i] != got_labels[i];
  }
  for (std::size_t i = 0; i < want.rgb.size(); ++i) d.rgb += want.rgb[i] != got.rgb[i];
  return d;
}

Eigen::Isometry3d tilted(double x, double y, double z, double yaw, double pitch, double roll) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  t.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return t;
}

TEST(Kinect, TiledRendererGivesTheReferenceRayCastBytes) {
  auto atrium = World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/atrium.wp");
  ASSERT_TRUE(atrium) << atrium.error().message;
  struct Case {
    const World* world;
    Eigen::Isometry3d pose;
  };
  const std::vector<Case> cases = {
      {&lab(), Pose2{1.2, 1.2, 135.0 * M_PI / 180.0}.isometry()},   // a room corner
      {&lab(), Pose2{2.5, 1.8, -M_PI / 2}.isometry()},             // the table and boxes
      {&lab(), Pose2{3.9, 2.2, -2.6}.isometry()},                  // shelf and desk, close
      {&lab(), Pose2{0.4, 2.0, M_PI / 2}.isometry()},              // the poster, grazing
      {&lab(), tilted(2.0, 2.0, 0.3, 0.7, 0.5, -0.3)},             // tilted, low
      {&lab(), tilted(4.3, 0.4, 0.2, 1.0, 0.2, 0.1)},              // inside box_a
      {&lab(), tilted(-0.5, 2.0, 1.0, -M_PI / 2, 0.0, 0.0)},       // outside the room, behind a wall
      {&*atrium, Pose2{6.0, 2.5, 0.4}.isometry()},                  // the hall
      {&*atrium, Pose2{2.2, 1.2, -1.2}.isometry()},                 // pillars, close
      {&*atrium, Pose2{9.2, 4.4, 0.1}.isometry()},                  // a corridor
      {&*atrium, tilted(4.5, 1.35, 1.5, 3.0, -0.4, 0.2)},           // touching pillar_2
      {&*atrium, tilted(1.5, 1.0, 2.0, 0.0, 0.3, 0.0)},             // inside pillar_1
  };
  std::uint64_t seed = 900;
  for (const auto& c : cases)
    for (const bool noise : {true, false}) {
      const unsigned threads = seed % 2 ? 3 : 1;
      const FrameDiff d = compare_renderers(*c.world, c.pose, seed, noise, threads);
      EXPECT_EQ(d.labels, 0u) << c.world->name() << " seed " << seed;
      EXPECT_EQ(d.depth, 0u) << c.world->name() << " seed " << seed;
      EXPECT_EQ(d.rgb, 0u) << c.world->name() << " seed " << seed;
      ++seed;
    }
}

// The tiled renderer's shortcuts (per-tile coverage of non-convex polygons
// such as the atrium's floor and ceiling, the bricks' mortar without fmod,
// whole millimetres by table, the staged noise) against the reference at
// seeded random poses anywhere on each world's floor, facing anywhere, with
// and without noise: the same bytes.
TEST(Kinect, TiledRendererGivesTheReferenceBytesAtRandomPoses) {
  auto atrium = World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/atrium.wp");
  ASSERT_TRUE(atrium) << atrium.error().message;
  std::uint64_t draw = 0;
  const auto uniform = [&draw] { return unit(mix(0xC0FFEEull ^ draw++)); };
  std::uint64_t seed = 7000;
  for (const World* world : std::vector<const World*>{&lab(), &*atrium}) {
    Eigen::AlignedBox2d box;
    for (const Eigen::Vector2d& p : world->outline()) box.extend(p);
    for (int k = 0; k < 6;) {
      const Eigen::Vector2d xy(box.min().x() + uniform() * box.sizes().x(), box.min().y() + uniform() * box.sizes().y());
      const double yaw = 2.0 * M_PI * uniform();
      if (!world->inside(xy) || world->collides(xy, 0.2)) continue;
      ++k;
      for (const bool noise : {true, false}) {
        const FrameDiff d = compare_renderers(*world, Pose2{xy.x(), xy.y(), yaw}.isometry(), seed, noise, 1);
        EXPECT_EQ(d.labels, 0u) << world->name() << " seed " << seed;
        EXPECT_EQ(d.depth, 0u) << world->name() << " seed " << seed;
        EXPECT_EQ(d.rgb, 0u) << world->name() << " seed " << seed;
        ++seed;
      }
    }
  }
}

TEST(Kinect, ThreadCountDoesNotChangeTheFrame) {
  KinectSimulator kinect(lab());
  const Pose2 pose{2.0, 1.0, 2.0};
  kinect.set_options({1, KinectRenderer::Tiled});
  const DepthFrame one = kinect.render(pose.isometry(), 5);
  kinect.set_options({4, KinectRenderer::Tiled});
  const DepthFrame four = kinect.render(pose.isometry(), 5);
  EXPECT_EQ(std::memcmp(one.depth_m.data(), four.depth_m.data(), one.depth_m.size() * sizeof(float)), 0);
  EXPECT_EQ(one.rgb, four.rgb);
}

// The noise against its documented model (KinectNoise, Fankhauser et al.):
// a flat wall seen square-on and obliquely from 0.3-4 m. Each pixel's true
// depth and angle of incidence follow from the geometry (its ray meets the
// plane x = 50), so each depth error (whole millimetres) can be compared with
// the model's sigma_z(z, theta), plus the rounding's 1/12 mm^2. Checked per
// band of incidence: the errors' mean ~0 and their standard deviation within
// 3 % of the model's; the dropout fraction; no depth beyond the incidence
// cut-off. With lateral jitter on an oblique wall the depth also moves by
// dz/dx * lateral_px / fx (and in y): that variance is checked too.
struct NoiseStats {
  // Per band of incidence (degrees): sum of e / s, of (e / s)^2 and the count,
  // with e the depth error and s the model's standard deviation (mm).
  static constexpr std::array<double, 7> kBands = {0, 20, 40, 55, 65, 72, 79.5};
  std::array<double, 6> sum{}, sum2{};
  std::array<std::size_t, 6> count{};
  std::size_t eligible = 0, dropped = 0;   // in range, incidence < 79.5 deg: returns, and how many NaN
  std::size_t grazing = 0, grazing_depth = 0;  // in range, incidence > 80.5 deg, and how many have depth
};

void wall_noise(double distance_m, double yaw_deg, const KinectNoise& noise, std::uint64_t seed, NoiseStats& stats) {
  static const World flat = [] {
    lang::DiagnosticSink sink;
    const lang::SourceFile file{"flat.wp", "world flat { room r { corners: [(-50,-50), (50,-50), (50,50), (-50,50)] m; height: 40 m; } }"};
    auto program = lang::parse_program(file, sink);
    if (!program) throw std::runtime_error("flat.wp does not parse");
    auto w = World::from_program(*program);
    if (!w) throw std::runtime_error(w.error().message);
    return *w;
  }();
  // The camera level, 20 m up, looking along the robot's x (camera x right, y down, z forward).
  Eigen::Isometry3d robot_T_camera = Eigen::Isometry3d::Identity();
  robot_T_camera.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  robot_T_camera.translation() = Eigen::Vector3d(0, 0, 20);
  const CameraIntrinsics camera = CameraIntrinsics::kinect_v2();
  const KinectSimulator kinect(flat, camera, robot_T_camera, noise);
  // distance_m from the wall x = 50, turned by yaw_deg from facing it square-on.
  const Eigen::Isometry3d world_T_robot = Pose2{50.0 - distance_m, 0.0, yaw_deg * M_PI / 180.0}.isometry();
  const DepthFrame f = kinect.render(world_T_robot, seed);
  const Eigen::Isometry3d world_T_camera = world_T_robot * robot_T_camera;
  const Eigen::Matrix3d r = world_T_camera.linear();
  const Eigen::Vector3d n_camera = r.transpose() * Eigen::Vector3d::UnitX();
  const double offset = 50.0 - world_T_camera.translation().x();  // the plane in camera coordinates: n_camera . p = offset
  const std::vector<Eigen::Vector2f> rays = camera.pixel_rays();
  const double lateral_x = noise.lateral_px / camera.fx, lateral_y = noise.lateral_px / camera.fy;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const Eigen::Vector3d ray(rays[i].x(), rays[i].y(), 1.0);
    const double along = n_camera.dot(ray);
    if (along <= 0) continue;  // away from the wall
    const double z = offset / along;  // the depth: the ray's camera z is 1
    const double theta = std::acos(along / ray.norm()) * 180.0 / M_PI;
    // Lateral jitter moves the ray by (dx, dy): dz = -z^2 / offset * (n_x dx + n_y dy).
    const double dz_dx = -z * z / offset * n_camera.x(), dz_dy = -z * z / offset * n_camera.y();
    const double lateral_m2 = dz_dx * dz_dx * lateral_x * lateral_x + dz_dy * dz_dy * lateral_y * lateral_y;
    const double margin = 1e-3 + 5.0 * std::sqrt(lateral_m2);
    if (z < 0.5 + margin || z > 4.5 - margin) continue;  // clear of the range's edges
    const bool has_depth = std::isfinite(f.depth_m[i]);
    if (theta > 80.5) {
      ++stats.grazing;
      stats.grazing_depth += has_depth;
      continue;
    }
    if (theta >= 79.5) continue;
    ++stats.eligible;
    if (!has_depth) {
      ++stats.dropped;
      continue;
    }
    const double t = theta * M_PI / 180.0;
    const double sigma_mm = 1.5 - 0.5 * z + 0.3 * z * z + 0.1 * std::pow(z, 1.5) * t * t / ((M_PI / 2 - t) * (M_PI / 2 - t));
    const double s = std::sqrt(sigma_mm * sigma_mm + 1e6 * lateral_m2 + 1.0 / 12.0);
    const double e = (static_cast<double>(f.depth_m[i]) - z) * 1000.0;
    std::size_t band = 0;
    while (theta >= NoiseStats::kBands[band + 1]) ++band;
    stats.sum[band] += e / s;
    stats.sum2[band] += (e / s) * (e / s);
    ++stats.count[band];
  }
}

void expect_documented_noise(const NoiseStats& stats, double dropout, const std::string& what) {
  for (std::size_t b = 0; b < stats.count.size(); ++b) {
    ASSERT_GT(stats.count[b], 5000u) << what << " band " << NoiseStats::kBands[b];
    const double n = static_cast<double>(stats.count[b]);
    const double mean = stats.sum[b] / n, sd = std::sqrt(stats.sum2[b] / n - mean * mean);
    EXPECT_NEAR(mean, 0.0, 0.02) << what << ": incidence " << NoiseStats::kBands[b] << "-" << NoiseStats::kBands[b + 1] << " deg, " << n << " pixels";
    EXPECT_NEAR(sd, 1.0, 0.03) << what << ": incidence " << NoiseStats::kBands[b] << "-" << NoiseStats::kBands[b + 1] << " deg, " << n << " pixels";
  }
  // The dropout: within 5 standard errors (about 5 %) of the rate.
  const double rate = static_cast<double>(stats.dropped) / static_cast<double>(stats.eligible);
  EXPECT_NEAR(rate, dropout, 5.0 * std::sqrt(dropout * (1 - dropout) / static_cast<double>(stats.eligible))) << what << ", " << stats.eligible << " returns";
  EXPECT_GT(stats.grazing, 1000u) << what;
  EXPECT_EQ(stats.grazing_depth, 0u) << what << ": depth beyond the incidence cut-off";
}

TEST(Kinect, NoiseHasTheDocumentedStatistics) {
  // Axial noise and dropout alone (no lateral jitter: each pixel's true depth is known).
  KinectNoise axial;
  axial.lateral_px = 0.0;
  NoiseStats stats;
  std::uint64_t seed = 1;
  for (const double distance : {0.3, 0.8, 1.6, 2.4, 3.2, 4.0})
    for (const double yaw : {0.0, 30.0, 50.0, 62.0, 70.0}) wall_noise(distance, yaw, axial, seed++, stats);
  expect_documented_noise(stats, axial.dropout, "axial");
  // Another dropout rate.
  KinectNoise more_dropout = axial;
  more_dropout.dropout = 0.05;
  NoiseStats stats_dropout;
  for (const double distance : {0.3, 0.8, 1.6, 2.4})
    for (const double yaw : {0.0, 50.0, 62.0, 70.0}) wall_noise(distance, yaw, more_dropout, seed++, stats_dropout);
  expect_documented_noise(stats_dropout, more_dropout.dropout, "dropout 0.05");
  // The default model, lateral jitter included, on oblique walls.
  const KinectNoise model;
  NoiseStats stats_lateral;
  for (const double distance : {0.3, 0.8, 1.2, 1.6, 2.0})
    for (const double yaw : {0.0, 30.0, 45.0, 55.0, 65.0}) wall_noise(distance, yaw, model, seed++, stats_lateral);
  expect_documented_noise(stats_lateral, model.dropout, "lateral 0.5 px");
}

TEST(Recording, WriteThenReadGivesIdenticalFrames) {
  const KinectSimulator kinect(lab());
  std::vector<DepthFrame> frames;
  for (int i = 0; i < 3; ++i) frames.push_back(kinect.render(Pose2{1.0 + 0.5 * i, 1.5, 0.3 * i}.isometry(), 7 + i, i / 30.0));
  const std::string dir = (std::filesystem::temp_directory_path() / "wpca_recording_test").string();
  std::filesystem::remove_all(dir);
  auto written = write_recording(dir, frames);
  ASSERT_TRUE(written) << written.error().message;
  auto read = read_recording(dir);
  ASSERT_TRUE(read) << read.error().message;
  ASSERT_EQ(read->size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto& a = frames[i];
    const auto& b = (*read)[i];
    ASSERT_EQ(a.depth_m.size(), b.depth_m.size());
    for (std::size_t p = 0; p < a.depth_m.size(); ++p) {
      if (std::isnan(a.depth_m[p])) ASSERT_TRUE(std::isnan(b.depth_m[p])) << p;
      else ASSERT_EQ(a.depth_m[p], b.depth_m[p]) << p;  // whole millimetres survive exactly
    }
    EXPECT_EQ(a.rgb, b.rgb);
    EXPECT_DOUBLE_EQ(a.timestamp_s, b.timestamp_s);
    EXPECT_TRUE(a.world_T_robot.isApprox(b.world_T_robot, 1e-12));
    EXPECT_TRUE(a.robot_T_camera.isApprox(b.robot_T_camera, 1e-12));
    EXPECT_EQ(a.camera.fx, b.camera.fx);
    EXPECT_EQ(a.camera.k3, b.camera.k3);
  }
  std::filesystem::remove_all(dir);
}

TEST(Recording, BadFoldersGiveClearErrors) {
  EXPECT_FALSE(read_recording("/nonexistent/wpca"));
  const auto dir = std::filesystem::temp_directory_path() / "wpca_bad_recording";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "frames.json") << "{ not json";
  auto r = read_recording(dir.string());
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("not a WPCA recording"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// Table 3.1 of the thesis (§3.6.8.1, "Rotation error compensation"), typed
// here from the thesis text, not taken from the model: command (deg), error
// mean (deg), error variance.
constexpr RotationErrorRow kTable31[] = {
    {10, -3.4, 1.82},    {30, -2.75, 1.125}, {60, -1.65, 1.225}, {90, -1.25, 0.4583}, {180, -9.35, 6.5583},
    {-10, 1.8, 0.4556},  {-30, 3.3, 4.1778}, {-60, 2.1, 0.71},   {-90, 2.95, 0.8583}, {-180, 9.9, 23.3778},
};

TEST(Drive, ModelHasEveryRowOfTable31) {
  const MotionModel model;
  ASSERT_EQ(model.rotation.size(), std::size(kTable31));
  for (const auto& row : kTable31) {
    // At a tabulated command the model gives the row itself (no interpolation).
    const RotationErrorRow e = model.rotation_error(row.command_deg);
    EXPECT_DOUBLE_EQ(e.mean_deg, row.mean_deg) << row.command_deg;
    EXPECT_DOUBLE_EQ(e.variance_deg2, row.variance_deg2) << row.command_deg;
  }
  // Between -90 and -180 the error is interpolated, not clamped to the -90 row (2.95).
  EXPECT_NEAR(model.rotation_error(-135).mean_deg, (2.95 + 9.9) / 2, 1e-12);
  EXPECT_NEAR(model.rotation_error(-135).variance_deg2, (0.8583 + 23.3778) / 2, 1e-12);
}

// For each commanded angle of Table 3.1, 100 rotations; the error's sample
// mean and variance match the table within sampling error.
TEST(Drive, RotationErrorFollowsTable31) {
  DifferentialDrive drive(nullptr, {}, 20161213);
  for (const auto& row : kTable31) {
    std::vector<double> errors;
    for (int i = 0; i < 100; ++i) errors.push_back(drive.rotate(row.command_deg).executed - row.command_deg);
    const double mean = std::accumulate(errors.begin(), errors.end(), 0.0) / 100.0;
    double var = 0;
    for (double e : errors) var += (e - mean) * (e - mean);
    var /= 99.0;
    // Mean: within 4 standard errors. Variance: chi-square(99)/99 lies in [0.6, 1.5] with p > 0.999.
    EXPECT_NEAR(mean, row.mean_deg, 4.0 * std::sqrt(row.variance_deg2 / 100.0)) << row.command_deg;
    EXPECT_GT(var, 0.6 * row.variance_deg2) << row.command_deg;
    EXPECT_LT(var, 1.5 * row.variance_deg2) << row.command_deg;
  }
  // Between rows the error is interpolated: 45° lies between 30° and 60°.
  const auto e45 = MotionModel{}.rotation_error(45);
  EXPECT_NEAR(e45.mean_deg, (-2.75 + -1.65) / 2, 1e-12);
}

// The counter-based generator is splitmix64 (random.hpp): mix(0) is the first
// output of the reference splitmix64 seeded with 0, and the next one follows
// from the golden-ratio increment.
TEST(Random, MixIsTheReferenceSplitmix64) {
  EXPECT_EQ(mix(0), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(mix(0x9E3779B97F4A7C15ull), 0x6E789E6AA1B965F4ull);
  CounterNormal a(5), b(5);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a(), b());
  EXPECT_EQ(a.draws(), 10u);
}

// A seed means the same run everywhere: no std::normal_distribution (its
// algorithm is the standard library's choice). These values were recorded
// from this model; if they change, replays of old seeds change too.
TEST(Drive, SeedPinsTheRun) {
  DifferentialDrive drive(nullptr, {0, 0, 0}, 20161213);
  const double r1 = drive.rotate(90).executed;
  const double r2 = drive.rotate(-180).executed;
  const MotionResult t = drive.translate(1.0);
  EXPECT_NEAR(r1, 88.901238029989429, 1e-9);
  EXPECT_NEAR(r2, -175.51792368212119, 1e-9);
  EXPECT_NEAR(t.executed, 0.97217039962796892, 1e-9);
  // Each value is the model's mean plus sqrt(variance) times the generator's draw.
  CounterNormal normal(20161213);
  EXPECT_NEAR(r1, 90 - 1.25 + std::sqrt(0.4583) * normal(), 1e-12);
  EXPECT_NEAR(r2, -180 + 9.9 + std::sqrt(23.3778) * normal(), 1e-12);
}

TEST(Drive, TranslationFollowsEquation33) {
  const MotionModel model;
  std::vector<double> along, lateral;
  for (int i = 0; i < 100; ++i) {
    DifferentialDrive drive(nullptr, {0, 0, 0}, 1000 + static_cast<std::uint64_t>(i));
    drive.translate(1.0);
    along.push_back(drive.pose().y_m);  // yaw 0: forward is +Y
    lateral.push_back(drive.pose().x_m);
  }
  const double mean_along = std::accumulate(along.begin(), along.end(), 0.0) / 100.0;
  const double mean_lateral = std::accumulate(lateral.begin(), lateral.end(), 0.0) / 100.0;
  EXPECT_NEAR(mean_along, 0.9706, 4.0 * std::sqrt(model.along_variance / 100.0));     // Eq. 3.3
  EXPECT_NEAR(mean_lateral, 0.0176, 4.0 * std::sqrt(model.drift_variance / 100.0));   // drift to +X
}

TEST(Drive, BumpStopsAtTheWall) {
  DifferentialDrive drive(&lab(), {1.0, 2.0, M_PI / 2}, 5);  // facing west (-X)
  const MotionResult r = drive.translate(3.0);
  EXPECT_TRUE(r.bumped);
  EXPECT_LT(r.executed, 1.0);
  EXPECT_GT(drive.pose().x_m, 0.16);  // the bumper stops the body before the wall
  EXPECT_LT(drive.pose().x_m, 0.2);
  const std::string tum = drive.tum_trajectory();
  EXPECT_EQ(std::count(tum.begin(), tum.end(), '\n'), 3);  // header, start, after the move
}

TEST(Drive, SameSeedSameRun) {
  DifferentialDrive a(&lab(), {2, 2, 0}, 9), b(&lab(), {2, 2, 0}, 9);
  for (auto* d : {&a, &b}) {
    d->rotate(30);
    d->translate(0.5);
    d->rotate(-90);
    d->translate(1.0);
  }
  EXPECT_EQ(a.tum_trajectory(), b.tum_trajectory());
}

}  // namespace
}  // namespace wpca::robot::sim

namespace wpca::robot {
namespace {

TEST(Mount, CameraPoseBeliefOfTheSymmbotIsTheThesisTransform) {
  auto pose = load_camera_pose(std::string(WPCA_SOURCE_DIR) + "/examples/robots/symmbot.wp");
  ASSERT_TRUE(pose) << pose.error().message;
  EXPECT_TRUE(pose->isApprox(kinect_mount(), 1e-12));
  // §3.4: R = [[1,0,0],[0,-0.4674,0.8841],[0,-0.8841,-0.4674]], t = (0, 0.2032, 0.820).
  const Eigen::Matrix3d r = pose->linear();
  EXPECT_NEAR(r(1, 1), -0.4674, 1e-4);
  EXPECT_NEAR(r(1, 2), 0.8841, 1e-4);
  EXPECT_NEAR(r(2, 1), -0.8841, 1e-4);
  EXPECT_NEAR(r(2, 2), -0.4674, 1e-4);
  EXPECT_NEAR(pose->translation().y(), 0.2032, 1e-12);
  EXPECT_NEAR(pose->translation().z(), 0.82, 1e-12);
  // The optical axis points forward and down by 27.864°.
  const Eigen::Vector3d axis = r * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(std::atan2(-axis.z(), axis.y()) * 180 / M_PI, 27.864, 1e-9);
}

}  // namespace
}  // namespace wpca::robot
