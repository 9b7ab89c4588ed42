// Cylinders O ≀ R in the belief store (the atrium's pillars are landmarks):
// Ψ_O≀R / Γ_O≀R revision, the world frame, validation, shape queries,
// assertion, persistence in SQLite and perception::describe.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "scenes.hpp"
#include "wpca/beliefs/persistence.hpp"
#include "wpca/perception/perception.hpp"
#include "wpca/wplang/frontend.hpp"
#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::beliefs {
namespace {

using namespace test;
namespace fs = std::filesystem;

// A pillar given in the world frame (a vertical axis through (x, y), from
// z0 to z1), as perception reports it from world_T_robot.
wp::Cylinder pillar(double x, double y, double radius_m, double z0 = 0.0, double z1 = 2.0, std::size_t support = 1000,
                            const Eigen::Isometry3d& world_T_robot = Eigen::Isometry3d::Identity(),
                            const Eigen::Vector3d& axis = Eigen::Vector3d::UnitZ()) {
  const Eigen::Isometry3d robot_T_world = world_T_robot.inverse();
  wp::Cylinder c;
  c.axis_point = robot_T_world * Eigen::Vector3d(x, y, 0.5 * (z0 + z1));
  c.axis = robot_T_world.linear() * axis.normalized();
  c.radius_m = radius_m;
  c.length_m = z1 - z0;
  c.rms_m = 0.004;
  c.support = support;
  c.area_m2 = M_PI * radius_m * c.length_m;  // half the mantle seen
  c.convex = true;
  return c;
}

Observation with_cylinders(Observation o, std::vector<wp::Cylinder> cylinders) {
  o.wps.cylinders = std::move(cylinders);
  return o;
}

// A robot-frame observation of cylinders alone (no odometry, no world frame).
Observation cylinders_only(std::uint64_t seq, std::vector<wp::Cylinder> cylinders) {
  return with_cylinders(frame(seq, {}, Eigen::Isometry3d::Identity(), false, false), std::move(cylinders));
}

const Belief& only_cylinder(const BeliefStore& s) {
  const auto ids = s.ids_of(BeliefType::Cylinder);
  if (ids.size() != 1) throw std::runtime_error(std::to_string(ids.size()) + " cylinder beliefs, expected 1");
  return *s.find(ids.front());
}

TEST(Cylinders, TwoViewsOfOnePillarMergeAndAPillarThreeMetresAwayIsAnother) {
  BeliefStore s("r1");
  // The lower half of the pillar, then (5 mm over, 2° tilted, axis the other
  // way round) its upper half with three times the inliers.
  auto r1 = s.revise(cylinders_only(1, {pillar(2.0, 2.0, 0.30, 0.0, 1.0, 1000)}));
  ASSERT_TRUE(r1) << r1.error().message;
  EXPECT_EQ(r1->added, 1u);
  EXPECT_EQ(r1->wps_in, 1u);
  const Eigen::Vector3d tilted = Eigen::AngleAxisd(2.0 * M_PI / 180, Eigen::Vector3d::UnitX()) * -Eigen::Vector3d::UnitZ();
  auto r2 = s.revise(cylinders_only(2, {pillar(2.005, 2.0, 0.32, 1.0, 2.0, 3000, Eigen::Isometry3d::Identity(), tilted),
                                        pillar(5.0, 2.0, 0.30)}));
  ASSERT_TRUE(r2) << r2.error().message;
  EXPECT_EQ(r2->merged, 1u);
  EXPECT_EQ(r2->added, 1u);
  ASSERT_EQ(count(s, BeliefType::Cylinder), 2u);

  const auto ids = s.ids_of(BeliefType::Cylinder);
  const Belief& a = *s.find(ids[0]);
  EXPECT_EQ(a.observations, 2u);
  EXPECT_EQ(a.frame, Frame::Robot);
  ASSERT_EQ(a.flat_value().size(), 9u);
  EXPECT_NEAR(a.as<CylinderValue>().radius_m, (1000 * 0.30 + 3000 * 0.32) / 4000.0, 1e-12);  // support-weighted radius
  EXPECT_EQ(a.as<CylinderValue>().support, 4000.0);                                         // the supports add up
  // The axis: the support-weighted mean of +z and the tilted view turned to agree with it.
  const Eigen::Vector3d want_axis = (0.25 * Eigen::Vector3d::UnitZ() + 0.75 * -tilted).normalized();
  EXPECT_NEAR((a.as<CylinderValue>().axis - want_axis).norm(), 0.0, 1e-12);
  // The extent covers both halves: about 0 .. 2 m (the merged axis is 1.5° off vertical).
  EXPECT_NEAR(a.as<CylinderValue>().length_m, 2.0, 0.02);
  // The axis point: support-weighted, 2.00375 m across (the merged axis lies
  // in the y-z plane, so sliding the point along it to the extent's middle
  // leaves x alone); an unweighted mean would put it at 2.0025 m, 1.25 mm off.
  const double weighted_x = (1000 * 2.0 + 3000 * 2.005) / 4000.0, unweighted_x = (2.0 + 2.005) / 2;
  EXPECT_NEAR(a.as<CylinderValue>().axis_point.x(), weighted_x, 1e-9);
  EXPECT_GT(std::abs(a.as<CylinderValue>().axis_point.x() - unweighted_x), 1e-3) << "the axis point is the unweighted mean of the views";
  EXPECT_NEAR(a.as<CylinderValue>().axis_point.z(), 1.0, 0.02);
  EXPECT_NE(a.wp.find("wr O{radius:0.315 m, axis:("), std::string::npos) << a.wp;
  EXPECT_NE(a.wp.find("frame:robot"), std::string::npos) << a.wp;

  const Belief& b = *s.find(ids[1]);
  EXPECT_EQ(b.observations, 1u);
  EXPECT_NEAR((b.as<CylinderValue>().axis_point - Eigen::Vector3d(5.0, 2.0, 1.0)).norm(), 0.0, 1e-12);
  EXPECT_EQ(b.as<CylinderValue>().radius_m, 0.30);
  EXPECT_EQ(b.wp, "e{at:(5, 2, 1) m, frame:robot} wr O{radius:0.3 m, axis:(0, 0, 1)} wr R{dir:(0, 0, 1), range:[-1, 1 m]}");
}

TEST(Cylinders, PsiNeedsParallelAxesCloseAxisLinesAndEqualRadii) {
  // Each of these is another cylinder: 8° tilted, the axis 0.15 m over, the radius 8 cm larger.
  const Eigen::Vector3d tilted = Eigen::AngleAxisd(8.0 * M_PI / 180, Eigen::Vector3d::UnitX()) * Eigen::Vector3d::UnitZ();
  const std::vector<wp::Cylinder> others{pillar(2.0, 2.0, 0.30, 0.0, 2.0, 1000, Eigen::Isometry3d::Identity(), tilted),
                                                 pillar(2.15, 2.0, 0.30), pillar(2.0, 2.0, 0.38)};
  for (std::size_t i = 0; i < others.size(); ++i) {
    BeliefStore s("r1");
    ASSERT_TRUE(s.revise(cylinders_only(1, {pillar(2.0, 2.0, 0.30)})));
    auto r = s.revise(cylinders_only(2, {others[i]}));
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->added, 1u) << i;
    EXPECT_EQ(count(s, BeliefType::Cylinder), 2u) << i;
  }
  // Within the thresholds (4°, 8 cm, 4 cm): one cylinder.
  BeliefStore s("r1");
  ASSERT_TRUE(s.revise(cylinders_only(1, {pillar(2.0, 2.0, 0.30)})));
  const Eigen::Vector3d near_axis = Eigen::AngleAxisd(4.0 * M_PI / 180, Eigen::Vector3d::UnitY()) * Eigen::Vector3d::UnitZ();
  auto r = s.revise(cylinders_only(2, {pillar(2.08, 2.0, 0.34, 0.0, 2.0, 1000, Eigen::Isometry3d::Identity(), near_axis)}));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->merged, 1u);
  EXPECT_EQ(count(s, BeliefType::Cylinder), 1u);
}

// ExtendWps (belief 4): two cylinder beliefs that did not match when they
// were made (radii 6 cm apart) match once a third view has moved one.
TEST(Cylinders, ExtendWpsMergesCylinderBeliefsThatMatchNow) {
  BeliefStore s = symmbot_store();
  ASSERT_TRUE(s.revise(cylinders_only(1, {pillar(2.0, 2.0, 0.30, 0.0, 2.0, 1000)})));
  ASSERT_TRUE(s.revise(cylinders_only(2, {pillar(2.0, 2.0, 0.36, 0.0, 2.0, 1000)})));
  ASSERT_EQ(count(s, BeliefType::Cylinder), 2u);
  auto r = s.revise(cylinders_only(3, {pillar(2.0, 2.0, 0.325, 0.0, 2.0, 3000)}));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->merged, 1u);
  const BeliefId first = s.ids_of(BeliefType::Cylinder).front();
  EXPECT_NEAR(s.find(first)->as<CylinderValue>().radius_m, (1000 * 0.30 + 3000 * 0.325) / 4000.0, 1e-12);
  auto e = s.apply(StoreCommand::ExtendWps, 4);
  ASSERT_TRUE(e) << e.error().message;
  ASSERT_EQ(count(s, BeliefType::Cylinder), 1u);
  const Belief& merged = only_cylinder(s);
  EXPECT_EQ(merged.id, first);  // the later belief goes into the earlier one
  EXPECT_EQ(merged.as<CylinderValue>().support, 5000.0);
  EXPECT_NEAR(merged.as<CylinderValue>().radius_m, (4000 * 0.31875 + 1000 * 0.36) / 5000.0, 1e-12);
}

TEST(Cylinders, OdometryFrameCylindersGoToTheWorldFrameOnceItIsKnown) {
  BeliefStore s = symmbot_store();
  // Before the world frame: the pillar at (3, 2.5) seen from T1, placed in
  // the odometry frame (here the room's: the scenes' odometry is exact).
  const auto T1 = robot_at(2, 2, 1.0);
  ASSERT_TRUE(s.revise(with_cylinders(frame(1, {floor_plane()}, T1), {pillar(3.0, 2.5, 0.25, 0.0, 2.0, 1000, T1)})));
  const BeliefId odometry_frame_id = only_cylinder(s).id;
  EXPECT_EQ(only_cylinder(s).frame, Frame::Robot);

  // The corner found: the belief is re-expressed in the world frame (its id
  // kept, nothing removed) and the pillar seen from T merges into it.
  const auto T = robot_at(1.2, 1.2, 135.0 * M_PI / 180);
  auto r2 = s.revise(with_cylinders(frame(2, {floor_plane(), west_wall(), south_wall()}, T, true), {pillar(3.0, 2.5, 0.25, 0.0, 2.0, 1000, T)}));
  ASSERT_TRUE(r2) << r2.error().message;
  EXPECT_EQ(r2->removed, 0u);
  const Belief& c = only_cylinder(s);
  EXPECT_EQ(c.id, odometry_frame_id);
  EXPECT_EQ(c.observations, 2u);
  EXPECT_EQ(c.frame, Frame::World);
  EXPECT_NEAR((c.as<CylinderValue>().axis_point - Eigen::Vector3d(3.0, 2.5, 1.0)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(std::abs(c.as<CylinderValue>().axis.z()), 1.0, 1e-9);
  EXPECT_EQ(c.wp.find("frame:robot"), std::string::npos) << c.wp;

  // From elsewhere, placed by odometry: the same pillar, merged (support-weighted radius).
  const auto T3 = robot_at(4.0, 1.0, 100.0 * M_PI / 180);
  auto r3 = s.revise(with_cylinders(frame(3, {floor_plane()}, T3), {pillar(3.0, 2.5, 0.27, 0.5, 2.5, 1000, T3)}));
  ASSERT_TRUE(r3) << r3.error().message;
  const Belief& merged = only_cylinder(s);
  EXPECT_EQ(merged.observations, 3u);
  EXPECT_NEAR(merged.as<CylinderValue>().radius_m, (2000 * 0.25 + 1000 * 0.27) / 3000.0, 1e-12);
  EXPECT_NEAR(merged.as<CylinderValue>().length_m, 2.5, 1e-9);  // 0 .. 2.5 m
  EXPECT_NEAR((merged.as<CylinderValue>().axis_point - Eigen::Vector3d(3.0, 2.5, 1.25)).norm(), 0.0, 1e-9);

  // ForgetNonFloor drops robot-frame WPs only: the world-frame pillar stays.
  ASSERT_TRUE(s.apply(StoreCommand::ForgetNonFloor, 4));
  EXPECT_EQ(count(s, BeliefType::Cylinder), 1u);
}

TEST(Cylinders, ValidationRejectsABadCylinderNamingTheFieldAndLeavesTheStoreUntouched) {
  BeliefStore s = symmbot_store();
  ASSERT_TRUE(s.revise(with_cylinders(frame(1, {floor_plane()}, robot_at(1, 1, 0)), {pillar(2, 2, 0.3)})));
  const auto before = s.all();
  const auto state = s.state();
  auto expect_rejected = [&](wp::Cylinder c, const std::string& message) {
    auto r = s.revise(with_cylinders(frame(2, {floor_plane()}, robot_at(1, 1, 0)), {pillar(5, 5, 0.3), c}));
    ASSERT_FALSE(r) << message;
    EXPECT_NE(r.error().message.find(message), std::string::npos) << r.error().message;
    EXPECT_EQ(s.all(), before);
    EXPECT_EQ(s.state(), state);
  };
  wp::Cylinder c = pillar(2, 2, 0.3);
  c.axis_point.x() = std::nan("");
  expect_rejected(c, "cylinders[1].axis_point is not finite");
  c = pillar(2, 2, 0.3);
  c.axis = Eigen::Vector3d::Zero();
  expect_rejected(c, "cylinders[1].axis is not unit length (|n| = 0)");
  c = pillar(2, 2, 0.3);
  c.axis *= 2.0;
  expect_rejected(c, "cylinders[1].axis is not unit length (|n| = 2)");
  c = pillar(2, 2, -0.3);
  expect_rejected(c, "cylinders[1].radius_m = -0.3 is not a cylinder radius (0 < r < 50 m)");
  c = pillar(2, 2, 0.0);
  expect_rejected(c, "cylinders[1].radius_m = 0 is not a cylinder radius");
  c = pillar(2, 2, 60.0);
  expect_rejected(c, "cylinders[1].radius_m = 60 is not a cylinder radius");
  c = pillar(2, 2, 0.3);
  c.radius_m = std::numeric_limits<double>::infinity();
  expect_rejected(c, "cylinders[1].radius_m is not finite");
  c = pillar(2, 2, 0.3);
  c.length_m = -1;
  expect_rejected(c, "cylinders[1].length_m is negative");
  c = pillar(2, 2, 0.3);
  c.rms_m = std::nan("");
  expect_rejected(c, "cylinders[1].rms_m is not finite");
  Observation many = with_cylinders(frame(2, {floor_plane()}, robot_at(1, 1, 0)), std::vector<wp::Cylinder>(65, pillar(2, 2, 0.3)));
  auto r = s.revise(many);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("cylinders: 65 cylinders, more than max_cylinders (64)"), std::string::npos) << r.error().message;
  EXPECT_EQ(s.all(), before);
}

TEST(Cylinders, ShapeQueriesReturnThem) {
  BeliefStore s = symmbot_store();
  const auto T = robot_at(1.2, 1.2, 135.0 * M_PI / 180);
  ASSERT_TRUE(s.revise(with_cylinders(frame(1, {floor_plane(), west_wall(), south_wall()}, T, true),
                                      {pillar(3.0, 2.5, 0.25, 0.0, 2.0, 1000, T), pillar(4.0, 1.0, 0.60, 0.0, 3.0, 1000, T)})));
  ASSERT_EQ(count(s, BeliefType::Cylinder), 2u);
  for (const char* q : {"O ≀ R", "O wr R", "O ≀ ℜ", "e wr O wr R", "e{at:(0, 0, 0) m} ≀ O{radius:1 m} ≀ ℜ{dir:(0, 0, 1)}"}) {
    auto r = s.query(q);
    ASSERT_TRUE(r) << q << ": " << r.error().message;
    EXPECT_EQ(r->total_matches, 2u) << q;
    for (const auto& b : r->matches) EXPECT_EQ(b.type, BeliefType::Cylinder) << q;
  }
  auto planes = s.query("e wr R2");
  ASSERT_TRUE(planes);
  for (const auto& b : planes->matches) EXPECT_EQ(b.type, BeliefType::Plane);
  auto everything = s.query("*");
  ASSERT_TRUE(everything);
  EXPECT_EQ(everything->total_matches, s.size());

  auto thick = s.query("O wr R where radius > 0.5 m");
  ASSERT_TRUE(thick) << thick.error().message;
  ASSERT_EQ(thick->total_matches, 1u);
  EXPECT_NEAR(thick->matches[0].as<CylinderValue>().radius_m, 0.60, 1e-12);
  auto vertical = s.query("O wr R where axis parallel gravity and length >= 2 m");
  ASSERT_TRUE(vertical) << vertical.error().message;
  EXPECT_EQ(vertical->total_matches, 2u);
  auto here = s.query("O wr R where position == (3, 2.5, 1) m");
  ASSERT_TRUE(here) << here.error().message;
  ASSERT_EQ(here->total_matches, 1u);
  EXPECT_NEAR(here->matches[0].as<CylinderValue>().radius_m, 0.25, 1e-12);
  auto near = s.query("O wr R where distance < 4 m");  // the axis line's distance from the world origin
  ASSERT_TRUE(near);
  EXPECT_EQ(near->total_matches, 1u);  // (3, 2.5): 3.9 m; (4, 1): 4.1 m
}

TEST(Cylinders, AnAssertedCylinderMergesAndABadOneIsRejected) {
  BeliefStore s = symmbot_store();
  const auto T = robot_at(1.2, 1.2, 135.0 * M_PI / 180);
  ASSERT_TRUE(s.revise(with_cylinders(frame(1, {floor_plane(), west_wall(), south_wall()}, T, true), {pillar(3.0, 2.5, 0.25, 0.0, 2.0, 1000, T)})));
  Belief p;
  p.type = BeliefType::Cylinder;
  p.set(CylinderValue{{3.01, 2.5, 2.0}, {0, 0, 1}, 0.27, 1.0, 1000});
  p.set_sigma(CylinderSigma{0.004, 0.004});
  p.wp = "e{at:(3.01, 2.5, 2) m} wr O{radius:0.27 m, axis:(0, 0, 1)} wr R{dir:(0, 0, 1), range:[-0.5, 0.5 m]}";
  p.frame = Frame::World;
  auto r = s.assert_belief(p, "r1");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->merged, 1u);
  EXPECT_NEAR(only_cylinder(s).as<CylinderValue>().radius_m, 0.26, 1e-12);
  EXPECT_NEAR(only_cylinder(s).as<CylinderValue>().length_m, 2.5, 1e-9);  // 0 .. 2 and 1.5 .. 2.5

  auto rejected = [&](Belief b, const std::string& message) {
    const auto before = s.all();
    auto e = s.assert_belief(b, "r1");
    ASSERT_FALSE(e) << message;
    EXPECT_NE(e.error().message.find(message), std::string::npos) << e.error().message;
    EXPECT_EQ(s.all(), before);
  };
  // p with its flat value changed: the malformed numbers a peer could send.
  const auto with_flat = [&p](auto change) {
    Belief spoilt = p;
    std::vector<double> v = p.flat_value();
    change(v);
    spoilt.set_flat_value(std::move(v));
    return spoilt;
  };
  Belief b = with_flat([](std::vector<double>& v) { v.pop_back(); });
  rejected(b, "value has 8 numbers; a CYLINDER has 9");
  b = with_flat([](std::vector<double>& v) { v[5] = 0; });
  rejected(b, "value[3..5] (the cylinder's axis) is not unit length");
  b = with_flat([](std::vector<double>& v) { v[6] = -0.2; });
  rejected(b, "value[6] (the cylinder's radius_m) = -0.2 is not a cylinder radius");
  b = p;
  b.wp = "e wr R";
  rejected(b, "has the structure 'R'; a CYLINDER is 'O wr R'");
  b = p;
  b.frame = Frame::Robot;
  rejected(b, "frame is robot");
}

class CylinderDb : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "wpca_cylinders_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  [[nodiscard]] std::string file() const { return (dir_ / "r1.db").string(); }
  fs::path dir_;
};

TEST_F(CylinderDb, APillarSurvivesClosingAndReopeningTheSqliteStore) {
  BeliefStore s = symmbot_store();
  const auto T = robot_at(1.2, 1.2, 135.0 * M_PI / 180);
  ASSERT_TRUE(s.revise(with_cylinders(frame(1, {floor_plane(), west_wall(), south_wall()}, T, true),
                                      {pillar(3.0, 2.5, 0.25, 0.0, 2.0, 1000, T), pillar(4.0, 1.0, 0.6, 0.0, 3.0, 1000, T)})));
  {
    auto db = BeliefDb::open(file(), "r1");
    ASSERT_TRUE(db) << db.error().message;
    ASSERT_TRUE(db->commit(s.all(), {}, s.state(), FrameRecord{1, 2, 2, 0, 0, static_cast<std::uint32_t>(s.size()), 0}));
  }
  auto db = BeliefDb::open(file(), "r1");
  ASSERT_TRUE(db) << db.error().message;
  auto loaded = db->load();
  ASSERT_TRUE(loaded) << loaded.error().message;
  BeliefStore resumed = symmbot_store();
  ASSERT_TRUE(resumed.restore(loaded->beliefs, loaded->state, loaded->adopted));
  EXPECT_EQ(resumed.all(), s.all());
  ASSERT_EQ(count(resumed, BeliefType::Cylinder), 2u);
  // The index is rebuilt: the next view of a pillar merges as in the store that never stopped.
  const auto T2 = robot_at(4.0, 1.0, 100.0 * M_PI / 180);
  const Observation next = with_cylinders(frame(2, {floor_plane()}, T2), {pillar(3.0, 2.5, 0.27, 0.5, 2.5, 1000, T2)});
  auto a = s.revise(next), b = resumed.revise(next);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(*a, *b);
  EXPECT_EQ(a->merged, 2u);  // the floor and the pillar
  EXPECT_EQ(resumed.all(), s.all());
}

// The belief's WP string is a valid WP of the language (its annotations
// checked by wplang's semantic pass), and wplang's printer spells it O ≀ ℜ.
TEST(Cylinders, TheWpStringIsAValidWpThatThePrinterRendersAsOWreathR) {
  BeliefStore s("r1");
  ASSERT_TRUE(s.revise(cylinders_only(1, {pillar(5.0, 2.0, 0.30)})));
  const std::string wp = only_cylinder(s).wp;
  lang::SourceFile file{"<wp>", wp};
  lang::DiagnosticSink sink;
  auto unit = lang::parse_expression(file, sink);
  ASSERT_TRUE(unit && unit->wp && !sink.has_errors()) << sink.render(file.text);
  lang::check_wp(*unit->wp, sink);
  EXPECT_FALSE(sink.has_errors()) << sink.render(file.text);
  EXPECT_EQ(lang::print(*unit->wp, lang::Spelling::Unicode),
            "e{at: (5, 2, 1) m, frame: robot} ≀ O{radius: 0.3 m, axis: (0, 0, 1)} ≀ ℜ{dir: (0, 0, 1), range: [-1, 1 m]}");
  EXPECT_EQ(*wp_signature(wp), "O wr R");
}

TEST(Cylinders, DescribeListsThemWithTheirWpString) {
  wp::WpSet set;
  set.cylinders.push_back(pillar(3.0, 2.5, 0.3, 0.0, 2.0, 1234));
  const std::string text = perception::describe(set);
  EXPECT_EQ(text,
            "cylinder  0  O ≀ ℜ  radius 0.300 m  axis (0.000, 0.000, 1.000)  through (3.000, 2.500, 1.000)  length 2.00 m  rms 0.0040 m  "
            "support 1234  area 1.88 m²  convex\n");
}

// The floor map (issue 23 §1) goes with the store's state: a store laying
// floor scans in, committed, closed and reopened, has the same cells, and
// goes on mapping as the store that never stopped.
wp::FloorScan floor_ahead(double cell = 0.05) {
  wp::FloorScan f;
  f.cell_m = cell;
  for (double x = -0.6 + cell / 2; x < 0.6; x += cell)
    for (double y = 0.4 + cell / 2; y < 2.0; y += cell) f.floor_xy.emplace_back(static_cast<float>(x), static_cast<float>(y));
  wp::FloorScan::Edge e;
  e.xy = Eigen::Vector2f(0.0f, 2.0f);
  e.range_m = 2.0f;
  e.obstacle = true;
  f.boundary.push_back(e);
  return f;
}

TEST_F(CylinderDb, TheFloorMapSurvivesClosingAndReopeningTheSqliteStore) {
  BeliefStore s = symmbot_store();
  const auto T = robot_at(1.2, 1.2, 135.0 * M_PI / 180);
  ASSERT_TRUE(s.revise(frame(1, {floor_plane(), west_wall(), south_wall()}, T, true)));
  ASSERT_TRUE(s.world_frame_known());
  std::uint64_t seq = 2;
  for (const auto& pose : {robot_at(1.2, 1.2, 0.3), robot_at(2.0, 1.5, 1.2), robot_at(3.0, 2.0, 2.5)}) {
    Observation o = frame(seq++, {floor_plane()}, pose);
    o.wps.floor_scan = floor_ahead();
    ASSERT_TRUE(s.revise(o));
  }
  const mapping::FloorMap& map = s.floor_map();
  ASSERT_GT(map.count(mapping::Occupancy::Free), 1000u) << "three scans laid in";
  ASSERT_GT(map.count(mapping::Occupancy::Occupied), 0u);
  {
    auto db = BeliefDb::open(file(), "r1");
    ASSERT_TRUE(db) << db.error().message;
    ASSERT_TRUE(db->commit(s.all(), {}, s.state(), FrameRecord{seq - 1, 2, 2, 0, 0, static_cast<std::uint32_t>(s.size()), 0}));
  }
  auto db = BeliefDb::open(file(), "r1");
  ASSERT_TRUE(db) << db.error().message;
  auto loaded = db->load();
  ASSERT_TRUE(loaded) << loaded.error().message;
  ASSERT_FALSE(loaded->floor_map_error);
  BeliefStore resumed = symmbot_store();
  ASSERT_TRUE(resumed.restore(loaded->beliefs, loaded->state, loaded->adopted));
  EXPECT_TRUE(resumed.floor_map() == map);
  for (double x = -1.0; x < 5.0; x += 0.05)
    for (double y = -1.0; y < 5.0; y += 0.05) ASSERT_EQ(resumed.floor_map().log_odds({x, y}), map.log_odds({x, y})) << x << ", " << y;
  EXPECT_EQ(resumed.floor_map().free_area_m2(), map.free_area_m2());
  EXPECT_EQ(resumed.state(), s.state());
  // The next scan grows both maps alike.
  Observation next = frame(seq, {floor_plane()}, robot_at(3.5, 3.0, -2.0));
  next.wps.floor_scan = floor_ahead();
  auto a = s.revise(next), b = resumed.revise(next);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(*a, *b);
  EXPECT_GT(a->floor_free_m2, map.free_area_m2() - 1e-9);
  EXPECT_TRUE(resumed.floor_map() == s.floor_map());
}

}  // namespace
}  // namespace wpca::beliefs
