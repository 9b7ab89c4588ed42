// The DDS adapters with the real libraries behind them: bad samples from
// other participants are rejected and leave the store untouched, a late
// joiner receives the current belief set, malformed queries get an error
// reply. Each test uses its own DDS domain id (rule 6).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "convert.hpp"
#include "foreign/foreignPubSubTypes.h"
#include "wpca/beliefs/persistence.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/dds/participant.hpp"
#include "wpca/msg/wpcaPubSubTypes.h"
#include "wpca/nodes/nodes.hpp"
#include "wpca/wplang/compiler.hpp"

namespace {

using namespace std::chrono_literals;
namespace fdds = eprosima::fastdds::dds;

const std::string kRobotFile = std::string(WPCA_SOURCE_DIR) + "/examples/robots/symmbot.wp";

std::unique_ptr<wpca::beliefs::BeliefStore> symmbot_store() {
  auto program = wpca::lang::load_program(kRobotFile);
  EXPECT_TRUE(program) << program.error().message;
  auto store = wpca::beliefs::BeliefStore::from_program("symmbot", *program);
  EXPECT_TRUE(store) << store.error().message;
  return std::make_unique<wpca::beliefs::BeliefStore>(std::move(*store));
}

// The provenance of an adopted belief (fleet sharing, §5.5) on the wire:
// to_wire / from_wire and the CDR encoding of wpca::msg::Belief.
TEST(Convert, ProvenanceOfABeliefRoundTripsThroughTheWire) {
  wpca::beliefs::Belief b;
  b.id = 20;
  b.type = wpca::beliefs::BeliefType::Plane;
  b.set(wpca::beliefs::PlaneValue{{0, 1, 0}, 4, {0, 4, 1}, 4});
  b.set_sigma(wpca::beliefs::PlaneSigma{0.05, 0.01});
  b.wp = "e{at:(0, 4, 1) m} wr R2{u:(0, 0, 1), v:(1, 0, 0)}";
  b.source_robot = "bob";
  b.revision = 2;
  b.observations = 4;
  b.frame = wpca::beliefs::Frame::World;
  b.provenance.source_id = 17;
  b.provenance.source_revision = 3;
  b.provenance.transform = {0, -1, 0, 1, 1, 0, 0, 2, 0, 0, 1, 0, 0, 0, 0, 1};
  b.provenance.transform_sigma_m = 0.05;
  b.provenance.transform_sigma_rad = 0.01;

  const wpca::msg::Belief wire = wpca::nodes::to_wire(b, "alice");
  EXPECT_EQ(wire.source_id(), 17u);
  EXPECT_EQ(wire.source_revision(), 3u);
  EXPECT_EQ(wire.source_transform(), b.provenance.transform);
  EXPECT_EQ(wire.transform_sigma_m(), 0.05);
  EXPECT_EQ(wire.transform_sigma_rad(), 0.01);

  // Through CDR: the fields are in the type, after `removed`.
  wpca::msg::BeliefPubSubType type;
  wpca::msg::Belief copy = wire;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  ASSERT_TRUE(type.serialize(&copy, &payload));
  wpca::msg::Belief decoded;
  ASSERT_TRUE(type.deserialize(&payload, &decoded));
  auto back = wpca::nodes::from_wire(decoded);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->provenance, b.provenance);
  EXPECT_EQ(back->source_robot, "bob");
  EXPECT_EQ(back->flat_value(), b.flat_value());

  // A belief the robot observed itself: no provenance either way.
  wpca::beliefs::Belief own = b;
  own.provenance = {};
  auto own_back = wpca::nodes::from_wire(wpca::nodes::to_wire(own, "alice"));
  ASSERT_TRUE(own_back);
  EXPECT_EQ(own_back->provenance, wpca::beliefs::Provenance{});

  // Bad provenance from a peer is rejected, naming the field.
  wpca::msg::Belief bad = wire;
  bad.source_transform({1, 2, 3});
  auto r = wpca::nodes::from_wire(bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("belief 20: source_transform has 3 numbers"), std::string::npos) << r.error().message;
  bad = wire;
  bad.transform_sigma_rad(std::numeric_limits<double>::quiet_NaN());
  r = wpca::nodes::from_wire(bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("belief 20: transform_sigma_m / transform_sigma_rad"), std::string::npos) << r.error().message;
  bad = wire;
  std::vector<double> t = b.provenance.transform;
  t[3] = std::numeric_limits<double>::infinity();
  bad.source_transform(t);
  r = wpca::nodes::from_wire(bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("belief 20: source_transform has a NaN or infinite entry"), std::string::npos) << r.error().message;
}

// A WP set through CDR and back, as a reader receives it.
std::optional<wpca::msg::WpSet> through_cdr(const wpca::msg::WpSet& wire) {
  wpca::msg::WpSetPubSubType type;
  wpca::msg::WpSet copy = wire;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  wpca::msg::WpSet decoded;
  if (!type.serialize(&copy, &payload) || !type.deserialize(&payload, &decoded)) return std::nullopt;
  return decoded;
}

// Cylinders O ≀ R (the atrium's pillars) in a WP set: to_wire, CDR, from_wire.
TEST(Convert, CylindersOfAWpSetRoundTripThroughTheWire) {
  wpca::wp::WpSet set;
  wpca::wp::Plane floor;
  floor.normal = {0, 0, 1};
  floor.offset_m = 0;
  floor.support = 5000;
  set.planes.push_back(floor);
  set.floor = 0;
  wpca::wp::Cylinder pillar;
  pillar.axis_point = {3.0, 1.5, 1.2};
  pillar.axis = {0, 0, 1};
  pillar.radius_m = 0.3;
  pillar.length_m = 2.4;
  pillar.rms_m = 0.004;
  pillar.support = 1234;
  pillar.area_m2 = 2.1;
  pillar.convex = true;
  pillar.pixels = {1, 2, 3};  // pixels stay in perception
  wpca::wp::Cylinder tunnel = pillar;
  tunnel.axis_point = {0, 8, 2};
  tunnel.axis = {0, 1, 0};
  tunnel.radius_m = 2.5;
  tunnel.convex = false;
  set.cylinders = {pillar, tunnel};

  const wpca::msg::WpSet wire = wpca::nodes::to_wire(set, "symmbot", 7, 1.5, false, Eigen::Isometry3d::Identity());
  ASSERT_EQ(wire.cylinders().size(), 2u);
  const auto decoded = through_cdr(wire);
  ASSERT_TRUE(decoded);
  auto back = wpca::nodes::from_wire(*decoded);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->cylinders.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& want = set.cylinders[i];
    const auto& got = back->cylinders[i];
    EXPECT_EQ(got.axis_point, want.axis_point) << i;
    EXPECT_EQ(got.axis, want.axis) << i;
    EXPECT_EQ(got.radius_m, want.radius_m) << i;
    EXPECT_EQ(got.length_m, want.length_m) << i;
    EXPECT_EQ(got.rms_m, want.rms_m) << i;
    EXPECT_EQ(got.support, want.support) << i;
    EXPECT_EQ(got.area_m2, want.area_m2) << i;
    EXPECT_EQ(got.convex, want.convex) << i;
    EXPECT_TRUE(got.pixels.empty()) << i;
  }
  ASSERT_EQ(back->planes.size(), 1u);  // the fields before the cylinders are where they were
  EXPECT_EQ(back->floor, 0);

  // A NaN or infinite parameter is rejected, naming the cylinder.
  for (int field = 0; field < 4; ++field) {
    wpca::msg::WpSet bad = wire;
    auto& c = bad.cylinders()[1];
    if (field == 0) c.axis_point_m()[2] = std::nan("");
    if (field == 1) c.axis()[0] = std::nan("");
    if (field == 2) c.radius_m(std::numeric_limits<double>::infinity());
    if (field == 3) c.length_m(std::nan(""));
    auto r = wpca::nodes::from_wire(bad);
    ASSERT_FALSE(r) << field;
    EXPECT_NE(r.error().message.find("cylinders[1] has a NaN or infinite parameter"), std::string::npos) << r.error().message;
  }
}

// A plane's in-plane extent crosses the wire: localization tells a wall from
// a pillar's narrow facet by it.
TEST(Convert, PlaneExtentsRoundTripThroughTheWire) {
  wpca::wp::WpSet set;
  wpca::wp::Plane wall;
  wall.normal = {0, -1, 0};
  wall.offset_m = 2.0;
  wall.support = 4000;
  wall.area_m2 = 2.4 * 1.5;
  wall.extent_m = {2.4, 1.5};
  wall.extent_axis = {0, 0, 1};
  set.planes.push_back(wall);
  const wpca::msg::WpSet wire = wpca::nodes::to_wire(set, "symmbot", 3, 0.5, false, Eigen::Isometry3d::Identity());
  const auto decoded = through_cdr(wire);
  ASSERT_TRUE(decoded);
  auto back = wpca::nodes::from_wire(*decoded);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->planes.size(), 1u);
  EXPECT_EQ(back->planes[0].extent_m, wall.extent_m);
  EXPECT_EQ(back->planes[0].extent_axis, wall.extent_axis);

  wpca::msg::WpSet bad = wire;
  bad.planes()[0].extent_m()[1] = std::nan("");
  auto r = wpca::nodes::from_wire(bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("planes[0] has a NaN or infinite parameter"), std::string::npos) << r.error().message;
}

// Collects what the node reports, thread-safely.
struct Reports {
  std::mutex mutex;
  std::vector<wpca::nodes::BeliefsProgress> all;
  auto callback() {
    return [this](const wpca::nodes::BeliefsProgress& p) {
      std::scoped_lock lock(mutex);
      all.push_back(p);
    };
  }
  std::size_t count() {
    std::scoped_lock lock(mutex);
    return all.size();
  }
  std::vector<wpca::nodes::BeliefsProgress> copy() {
    std::scoped_lock lock(mutex);
    return all;
  }
  bool wait_for(std::size_t n, std::chrono::milliseconds timeout = 10s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (count() < n && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(10ms);
    return count() >= n;
  }
};

std::array<double, 16> identity16() {
  return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
}

// A frame with the floor and one wall, in the robot frame.
wpca::msg::WpSet floor_and_wall(std::uint64_t seq, const std::string& robot = "symmbot") {
  wpca::msg::WpSet s;
  s.robot(robot);
  s.seq(seq);
  s.status("ok");
  s.has_odometry(true);
  s.odom_T_robot(identity16());
  wpca::msg::PlaneWp floor;
  floor.normal({0, 0, 1});
  floor.offset_m(0);
  floor.rms_m(0.005);
  floor.support(20000);
  floor.centroid_m({0, 2, 0});
  floor.area_m2(4);
  wpca::msg::PlaneWp wall;
  wall.normal({0, -1, 0});
  wall.offset_m(-3);
  wall.rms_m(0.006);
  wall.support(15000);
  wall.centroid_m({0, 3, 1});
  wall.area_m2(5);
  s.planes({floor, wall});
  s.floor(0);
  return s;
}

std::size_t belief_count(wpca::nodes::QueryClient& client) {
  auto reply = client.query("*", "symmbot", 10s);
  EXPECT_TRUE(reply) << reply.error().message;
  return reply ? reply->total_matches : 0;
}

TEST(BeliefsNode, BadSamplesFromOtherParticipantsAreRejectedAndTheStoreIsUntouched) {
  constexpr int kDomain = 131;
  const auto db_path = std::filesystem::temp_directory_path() / "wpca_nodes_bad_samples.sqlite";
  std::filesystem::remove(db_path);
  auto db = wpca::beliefs::BeliefDb::open(db_path.string(), "symmbot");
  ASSERT_TRUE(db) << db.error().message;
  Reports reports;
  auto node = wpca::nodes::BeliefsNode::start({kDomain, "symmbot"}, symmbot_store(),
                                              std::make_unique<wpca::beliefs::BeliefDb>(std::move(*db)), reports.callback());
  ASSERT_TRUE(node) << node.error().message;
  auto client = wpca::nodes::QueryClient::create(kDomain);
  ASSERT_TRUE(client);
  const std::size_t innate = belief_count(**client);
  ASSERT_EQ(innate, 12u);
  const auto before = (*node)->snapshot();

  auto intruder = wpca::dds::Participant::create(kDomain, "intruder", {"symmbot"});
  ASSERT_TRUE(intruder);
  auto wp_writer = (*intruder)->writer<wpca::msg::WpSetPubSubType>(wpca::dds::kWpSets);
  auto proposal_writer = (*intruder)->writer<wpca::msg::BeliefPubSubType>(wpca::dds::kBeliefProposals);
  ASSERT_TRUE(wp_writer && proposal_writer);
  ASSERT_TRUE(wpca::dds::wait_matched(*wp_writer, 1, 5s));
  ASSERT_TRUE(wpca::dds::wait_matched(*proposal_writer, 1, 5s));

  std::vector<wpca::msg::WpSet> bad;
  auto nan_normal = floor_and_wall(1);
  nan_normal.planes()[1].normal()[0] = std::nan("");
  bad.push_back(nan_normal);
  auto inf_offset = floor_and_wall(2);
  inf_offset.planes()[1].offset_m(std::numeric_limits<double>::infinity());
  bad.push_back(inf_offset);
  auto short_normal = floor_and_wall(3);
  short_normal.planes()[1].normal({0, -0.5, 0});
  bad.push_back(short_normal);
  bad.push_back(floor_and_wall(4, "intruder"));
  auto dangling = floor_and_wall(5);
  wpca::msg::LineWp line;
  line.direction({1, 0, 0});
  line.plane_a(0);
  line.plane_b(9);
  dangling.lines({line});
  bad.push_back(dangling);
  // Frames are keep-last 1 per robot (the lockstep cycle): one at a time.
  for (std::size_t i = 0; i < bad.size(); ++i) {
    ASSERT_TRUE((*wp_writer)->write(&bad[i]));
    ASSERT_TRUE(reports.wait_for(i + 1)) << "no report for bad set " << i;
  }

  wpca::msg::Belief garbage_wp;
  garbage_wp.robot("symmbot");
  garbage_wp.id(500);
  garbage_wp.type(wpca::msg::BELIEF_PLANE);
  garbage_wp.name("wall");
  garbage_wp.value({0, -1, 0, -3, 0, 3, 1, 5});
  garbage_wp.uncertainty({0.01, 0.01});
  garbage_wp.wp("e wr R2 wr (((");
  ASSERT_TRUE((*proposal_writer)->write(&garbage_wp));

  ASSERT_TRUE(reports.wait_for(6)) << reports.count() << " reports";
  std::set<std::string> reasons;
  for (const auto& r : reports.copy()) {
    EXPECT_FALSE(r.rejected.empty()) << "frame " << r.seq << " was accepted";
    reasons.insert(r.rejected);
  }
  const std::string all = [&] {
    std::string s;
    for (const auto& r : reasons) s += r + "\n";
    return s;
  }();
  EXPECT_NE(all.find("NaN"), std::string::npos) << all;
  EXPECT_NE(all.find("unit"), std::string::npos) << all;
  EXPECT_NE(all.find("intruder"), std::string::npos) << all;
  EXPECT_NE(all.find("plane"), std::string::npos) << all;

  EXPECT_EQ(belief_count(**client), innate);
  EXPECT_EQ((*node)->snapshot(), before) << "a rejected sample changed the store";

  // The node still works: a valid frame is revised and committed.
  auto good = floor_and_wall(7);
  ASSERT_TRUE((*wp_writer)->write(&good));
  ASSERT_TRUE(reports.wait_for(7));
  EXPECT_TRUE(reports.copy().back().rejected.empty()) << reports.copy().back().rejected;
  EXPECT_GT(belief_count(**client), innate);
  node->reset();
  auto reopened = wpca::beliefs::BeliefDb::open(db_path.string(), "symmbot");
  ASSERT_TRUE(reopened);
  auto frames = reopened->frames();
  ASSERT_TRUE(frames);
  ASSERT_FALSE(frames->empty());
  EXPECT_EQ(frames->back().seq, 7u) << "only the good frame was committed";
  std::filesystem::remove(db_path);
}

// Issue 23 §1: the floor map is in the store file; a node started on it
// (`wpca run --resume`, `wpca service beliefs --store`) has it, and a node
// started on a file whose map blob is damaged refuses, naming the file.
TEST(BeliefsNode, ResumesWithTheSavedFloorMapAndRefusesADamagedOne) {
  constexpr int kDomain = 215;
  const auto db_path = std::filesystem::temp_directory_path() / "wpca_nodes_floor_map.sqlite";
  const auto remove_all = [&] {
    for (const char* tail : {"", "-wal", "-shm"}) std::filesystem::remove(db_path.string() + tail);
  };
  remove_all();
  wpca::mapping::FloorMap map(0.05);
  {
    wpca::wp::FloorScan scan;
    for (float x = -0.5f; x < 0.5f; x += 0.05f)
      for (float y = 0.4f; y < 1.8f; y += 0.05f) scan.floor_xy.emplace_back(x, y);
    Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
    at.translation() = Eigen::Vector3d(1.0, 1.5, 0.0);
    ASSERT_TRUE(map.integrate(at, scan));
    ASSERT_GT(map.count(wpca::mapping::Occupancy::Free), 300u);
  }
  {
    auto db = wpca::beliefs::BeliefDb::open(db_path.string(), "symmbot");
    ASSERT_TRUE(db) << db.error().message;
    auto store = symmbot_store();
    wpca::beliefs::StoreState state = store->state();
    state.has_last_seq = true;
    state.last_seq = 3;
    state.floor_map = map;
    ASSERT_TRUE(db->commit(store->all(), {}, state, wpca::beliefs::FrameRecord{3, 0, 0, 0, 0, 12, 0}));
  }
  {
    auto db = wpca::beliefs::BeliefDb::open(db_path.string(), "symmbot");
    ASSERT_TRUE(db) << db.error().message;
    auto node = wpca::nodes::BeliefsNode::start({kDomain, "symmbot"}, symmbot_store(), std::make_unique<wpca::beliefs::BeliefDb>(std::move(*db)));
    ASSERT_TRUE(node) << node.error().message;
    EXPECT_TRUE((*node)->floor_map() == map);
    EXPECT_EQ((*node)->floor_map().free_area_m2(), map.free_area_m2());
  }
  // One byte of the blob's "WPFM" changed in the file (it closed checkpointed: no WAL).
  {
    std::fstream f(db_path, std::ios::in | std::ios::out | std::ios::binary);
    ASSERT_TRUE(f);
    const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    const std::size_t at = bytes.find("WPFM");
    ASSERT_NE(at, std::string::npos);
    EXPECT_EQ(bytes.find("WPFM", at + 1), std::string::npos) << "one map blob";
    f.seekp(static_cast<std::streamoff>(at));
    f.put('X');
  }
  auto db = wpca::beliefs::BeliefDb::open(db_path.string(), "symmbot");
  ASSERT_TRUE(db) << db.error().message;
  auto node = wpca::nodes::BeliefsNode::start({kDomain, "symmbot"}, symmbot_store(), std::make_unique<wpca::beliefs::BeliefDb>(std::move(*db)));
  ASSERT_FALSE(node);
  EXPECT_NE(node.error().message.find(db_path.string()), std::string::npos) << node.error().message;
  EXPECT_NE(node.error().message.find("damaged floor map"), std::string::npos) << node.error().message;
  EXPECT_NE(node.error().message.find("WPFM"), std::string::npos) << node.error().message;
  remove_all();
}

TEST(BeliefsNode, OversizedSequenceFromAForeignTypeIsRejectedAndTheNodeGoesOn) {
  constexpr int kDomain = 132;
  Reports reports;
  auto node = wpca::nodes::BeliefsNode::start({kDomain, "symmbot"}, symmbot_store(), nullptr, reports.callback());
  ASSERT_TRUE(node) << node.error().message;
  auto foreign_side = wpca::dds::Participant::create(kDomain, "foreign", {"symmbot"});
  ASSERT_TRUE(foreign_side);
  // The foreign type under WPCA's type name, on WPCA's topic.
  auto writer = (*foreign_side)->writer<foreign::WpSetPubSubType>(wpca::dds::kWpSets);
  ASSERT_TRUE(writer) << writer.error().message;
  ASSERT_TRUE(wpca::dds::wait_matched(*writer, 1, 5s));
  foreign::WpSet huge;
  huge.robot("symmbot");
  huge.seq(1);
  huge.status("ok");
  huge.odom_T_robot(identity16());
  foreign::PlaneWp p;
  p.normal({0, 0, 1});
  huge.planes(std::vector<foreign::PlaneWp>(300, p));
  huge.floor(-1);
  ASSERT_TRUE((*writer)->write(&huge));
  // fastddsgen 2.3 does not check sequence bounds when reading, so the set
  // arrives; the store's validation refuses it (more than max_planes).
  ASSERT_TRUE(reports.wait_for(1));
  EXPECT_NE(reports.copy()[0].rejected.find("max_planes"), std::string::npos) << reports.copy()[0].rejected;
  auto client = wpca::nodes::QueryClient::create(kDomain);
  ASSERT_TRUE(client);
  EXPECT_EQ(belief_count(**client), 12u);
  for (const auto& r : reports.copy()) EXPECT_FALSE(r.rejected.empty()) << "the oversized set was accepted";

  // A valid set afterwards is revised: the reader was not wedged by the bad sample.
  auto ours = wpca::dds::Participant::create(kDomain, "ours", {"symmbot"});
  ASSERT_TRUE(ours);
  auto good_writer = (*ours)->writer<wpca::msg::WpSetPubSubType>(wpca::dds::kWpSets);
  ASSERT_TRUE(good_writer);
  ASSERT_TRUE(wpca::dds::wait_matched(*good_writer, 1, 5s));
  auto good = floor_and_wall(2);
  ASSERT_TRUE((*good_writer)->write(&good));
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  bool accepted = false;
  while (!accepted && std::chrono::steady_clock::now() < deadline) {
    for (const auto& r : reports.copy()) accepted = accepted || (r.seq == 2 && r.rejected.empty());
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(accepted);
}

// End to end over DDS: a pillar in a WpSet becomes a CYLINDER belief, a
// second view merges into it, and a shape query `O ≀ R` returns it; a bad
// cylinder is rejected, naming the field, and changes nothing.
TEST(BeliefsNode, APillarInAWpSetIsACylinderBeliefThatAShapeQueryReturns) {
  constexpr int kDomain = 137;
  Reports reports;
  auto node = wpca::nodes::BeliefsNode::start({kDomain, "symmbot"}, symmbot_store(), nullptr, reports.callback());
  ASSERT_TRUE(node) << node.error().message;
  auto side = wpca::dds::Participant::create(kDomain, "frames", {"symmbot"});
  ASSERT_TRUE(side);
  auto writer = (*side)->writer<wpca::msg::WpSetPubSubType>(wpca::dds::kWpSets);
  ASSERT_TRUE(writer);
  ASSERT_TRUE(wpca::dds::wait_matched(*writer, 1, 5s));
  auto with_pillar = [](std::uint64_t seq, double radius_m, double x) {
    auto s = floor_and_wall(seq);
    wpca::msg::CylinderWp c;
    c.axis_point_m({x, 2.0, 1.0});
    c.axis({0, 0, 1});
    c.radius_m(radius_m);
    c.length_m(2.0);
    c.rms_m(0.004);
    c.support(3000);
    c.area_m2(1.5);
    c.convex(true);
    s.cylinders({c});
    return s;
  };
  auto bad = with_pillar(1, -0.3, 1.0);
  ASSERT_TRUE((*writer)->write(&bad));
  ASSERT_TRUE(reports.wait_for(1));
  EXPECT_NE(reports.copy()[0].rejected.find("cylinders[0].radius_m = -0.3 is not a cylinder radius"), std::string::npos)
      << reports.copy()[0].rejected;
  for (std::uint64_t seq = 2; seq <= 3; ++seq) {
    auto good = with_pillar(seq, seq == 2 ? 0.30 : 0.32, 1.0 + 0.01 * static_cast<double>(seq));
    ASSERT_TRUE((*writer)->write(&good));
    ASSERT_TRUE(reports.wait_for(seq)) << "no report for frame " << seq;
    EXPECT_TRUE(reports.copy().back().rejected.empty()) << reports.copy().back().rejected;
  }
  auto client = wpca::nodes::QueryClient::create(kDomain);
  ASSERT_TRUE(client);
  for (const char* query : {"O ≀ R", "e wr O wr R where radius > 0.2 m"}) {
    auto reply = (*client)->query(query, "symmbot", 10s);
    ASSERT_TRUE(reply) << reply.error().message;
    EXPECT_EQ(reply->error_name, "QUERY_OK") << reply->error_message;
    ASSERT_EQ(reply->total_matches, 1u) << query;
    const auto& b = reply->matches.at(0);
    EXPECT_EQ(b.type, wpca::beliefs::BeliefType::Cylinder);
    EXPECT_EQ(b.observations, 2u);
    ASSERT_EQ(b.flat_value().size(), 9u);
    EXPECT_NEAR(b.as<wpca::beliefs::CylinderValue>().radius_m, 0.31, 1e-9);  // equal supports: the mean radius
    EXPECT_NE(b.wp.find("wr O{radius:0.31 m"), std::string::npos) << b.wp;
  }
}

TEST(BeliefsNode, LateJoinerReceivesTheCurrentBeliefSet) {
  constexpr int kDomain = 133;
  Reports reports;
  auto node = wpca::nodes::BeliefsNode::start({kDomain, "symmbot"}, symmbot_store(), nullptr, reports.callback());
  ASSERT_TRUE(node);
  auto writer_side = wpca::dds::Participant::create(kDomain, "frames", {"symmbot"});
  auto w = (*writer_side)->writer<wpca::msg::WpSetPubSubType>(wpca::dds::kWpSets);
  ASSERT_TRUE(w);
  ASSERT_TRUE(wpca::dds::wait_matched(*w, 1, 5s));
  auto frame = floor_and_wall(1);
  ASSERT_TRUE((*w)->write(&frame));
  ASSERT_TRUE(reports.wait_for(1));
  const auto expected = (*node)->snapshot();
  ASSERT_GT(expected.size(), 12u);

  // Joins after everything was published: a fleet reader (every robot's partition).
  auto late = wpca::dds::Participant::create(kDomain, "late");
  auto r = (*late)->fleet_reader<wpca::msg::BeliefPubSubType>(wpca::dds::kBeliefs);
  ASSERT_TRUE(r);
  std::map<std::uint32_t, std::uint32_t> revisions;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (revisions.size() < expected.size() && std::chrono::steady_clock::now() < deadline) {
    if (!(*r)->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 100'000'000))) continue;
    wpca::msg::Belief b;
    fdds::SampleInfo info;
    while ((*r)->take_next_sample(&b, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) revisions[b.id()] = b.revision();
  }
  ASSERT_EQ(revisions.size(), expected.size());
  for (const auto& b : expected) EXPECT_EQ(revisions[b.id], b.revision) << "belief " << b.id;
}

TEST(BeliefsNode, QueriesGetRepliesAndMalformedOnesAnError) {
  constexpr int kDomain = 134;
  auto node = wpca::nodes::BeliefsNode::start({kDomain, "symmbot"}, symmbot_store(), nullptr);
  ASSERT_TRUE(node);
  auto client = wpca::nodes::QueryClient::create(kDomain);
  ASSERT_TRUE(client);
  auto syntax = (*client)->query("e wr R2 wr (((", "", 10s);
  ASSERT_TRUE(syntax) << syntax.error().message;
  EXPECT_EQ(syntax->error_name, "QUERY_SYNTAX");
  EXPECT_NE(syntax->error_message.find("error:"), std::string::npos) << syntax->error_message;
  auto unknown = (*client)->query("no_such_query", "", 10s);
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->error_name, "QUERY_UNKNOWN_NAME") << unknown->error_message;
  auto named = (*client)->query("walls", "", 10s);
  ASSERT_TRUE(named);
  EXPECT_EQ(named->error_name, "QUERY_OK") << named->error_message;
  auto everything = (*client)->query("*", "symmbot", 10s, 5);
  ASSERT_TRUE(everything);
  EXPECT_EQ(everything->total_matches, 12u);
  EXPECT_EQ(everything->matches.size(), 5u) << "max_results";
  auto other = (*client)->query("*", "someone_else", 3s);
  ASSERT_FALSE(other);
  EXPECT_NE(other.error().message.find("stores seen: symmbot"), std::string::npos) << other.error().message;
}

}  // namespace
