// Fleet belief-set exchange (thesis §5.5; issue 10 §2, §4): chunking,
// reassembly, the credit window, validation of foreign beliefs, and adoption
// of a peer's set into a store and a BeliefDb (Algorithm 4, §3.6.4).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>

#include "fleet.hpp"
#include "wpca/beliefs/persistence.hpp"
#include "wpca/sharing/transfer.hpp"

namespace wpca::sharing {
namespace {

namespace fs = std::filesystem;
using namespace test;
using beliefs::AdoptedRecord;
using beliefs::Adoption;
using beliefs::AdoptReport;
using beliefs::BeliefDb;
using beliefs::Change;
using beliefs::Provenance;
using Clock = std::chrono::steady_clock;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::vector<Belief> numbered(std::size_t n, BeliefId first = 13) {
  std::vector<Belief> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(foreign_point(first + static_cast<BeliefId>(i), {double(i), 0, 0}));
  return out;
}

// A belief's flat value or uncertainty changed as a peer's malformed message
// could bring it (the validation of foreign numbers).
void spoil_value(Belief& b, const std::function<void(std::vector<double>&)>& change) {
  std::vector<double> v = b.flat_value();
  change(v);
  b.set_flat_value(std::move(v));
}
void spoil_sigma(Belief& b, const std::function<void(std::vector<double>&)>& change) {
  std::vector<double> u = b.flat_sigma();
  change(u);
  b.set_flat_sigma(std::move(u));
}

Belief image_belief(BeliefId id, int w, int h) {
  Belief b;
  b.id = id;
  b.type = BeliefType::Image2;
  b.name = "world_frame_image";
  b.set(beliefs::Image2Value{.width = double(w), .height = double(h), .camera = std::nullopt});
  b.set_sigma(beliefs::DeclaredSigma{{0}});
  b.image.resize(static_cast<std::size_t>(w * h * 3));
  for (std::size_t i = 0; i < b.image.size(); ++i) b.image[i] = static_cast<std::uint8_t>(i * 7);
  b.source_robot = "bob";
  b.revision = 2;
  return b;
}

// ---- chunking ----------------------------------------------------------------------------

TEST(Split, BoundsTheBeliefsPerChunkAndKeepsTheOrder) {
  const auto set = numbered(10);
  const auto chunks = split(set, 3, 1 << 20);
  ASSERT_EQ(chunks.size(), 4u);
  std::vector<Belief> joined;
  for (std::size_t i = 0; i < chunks.size(); ++i) {
    EXPECT_EQ(chunks[i].index, i);
    EXPECT_EQ(chunks[i].count, 4u);
    EXPECT_EQ(chunks[i].total_beliefs, 10u);
    EXPECT_EQ(chunks[i].beliefs.size(), i < 3 ? 3u : 1u);
    joined.insert(joined.end(), chunks[i].beliefs.begin(), chunks[i].beliefs.end());
  }
  EXPECT_EQ(joined, set);
}

TEST(Split, BoundsTheBytesAndCountsAnImagesPixels) {
  auto set = numbered(6);
  const std::size_t one = encoded_size(set[0]);
  // Two points fit in 2.5 points' bytes, three do not.
  const auto chunks = split(set, 100, one * 5 / 2);
  ASSERT_EQ(chunks.size(), 3u);
  for (const auto& c : chunks) {
    std::size_t bytes = 0;
    for (const auto& b : c.beliefs) bytes += encoded_size(b);
    EXPECT_LE(bytes, one * 5 / 2);
    EXPECT_EQ(c.beliefs.size(), 2u);
  }
  // An image belief counts its pixels: 64 x 48 RGB is 9216 bytes, larger than
  // the 4 KiB bound: a chunk of its own, between the points.
  const Belief image = image_belief(11, 64, 48);
  EXPECT_GE(encoded_size(image), image.image.size());
  set.insert(set.begin() + 3, image);
  const auto with_image = split(set, 100, 4096);
  ASSERT_EQ(with_image.size(), 3u);
  EXPECT_EQ(with_image[0].beliefs.size(), 3u);
  ASSERT_EQ(with_image[1].beliefs.size(), 1u);
  EXPECT_EQ(with_image[1].beliefs[0].type, BeliefType::Image2);
  EXPECT_EQ(with_image[2].beliefs.size(), 3u);
  for (const auto& c : with_image) EXPECT_EQ(c.total_beliefs, 7u);
}

TEST(Split, AnEmptySetIsOneEmptyChunkThatCompletesATransfer) {
  const auto chunks = split({}, 10, 1000);
  ASSERT_EQ(chunks.size(), 1u);
  EXPECT_EQ(chunks[0].count, 1u);
  EXPECT_EQ(chunks[0].total_beliefs, 0u);
  Assembler a("bob");
  ASSERT_TRUE(a.add(chunks[0]));
  EXPECT_TRUE(a.complete());
  auto taken = a.take();
  ASSERT_TRUE(taken) << taken.error().message;
  EXPECT_TRUE(taken->empty());
}

// ---- the assembler -------------------------------------------------------------------------

TEST(Assembler, ReassemblesOutOfOrderAndRedeliveriesAreIdempotent) {
  const auto set = numbered(7);
  const auto chunks = split(set, 3, 1 << 20);  // 3 + 3 + 1
  ASSERT_EQ(chunks.size(), 3u);
  const auto t0 = Clock::time_point{};
  Assembler a("bob", {}, t0);
  EXPECT_TRUE(a.missing().empty());  // count unknown yet
  ASSERT_TRUE(a.add(chunks[2], t0));
  EXPECT_EQ(a.missing(), (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(a.next_expected(), 0u);
  ASSERT_TRUE(a.add(chunks[0], t0));
  EXPECT_EQ(a.next_expected(), 1u);
  ASSERT_TRUE(a.add(chunks[2], t0));  // again: accepted, nothing changes
  EXPECT_EQ(a.received(), 2u);
  EXPECT_EQ(a.received_beliefs(), 4u);
  EXPECT_FALSE(a.complete());
  ASSERT_TRUE(a.add(chunks[1], t0));
  EXPECT_TRUE(a.complete());
  EXPECT_EQ(a.next_expected(), 3u);
  auto taken = a.take();
  ASSERT_TRUE(taken) << taken.error().message;
  EXPECT_EQ(*taken, set);
  EXPECT_FALSE(a.take());  // taken once
  EXPECT_FALSE(a.add(chunks[0], t0));
}

TEST(Assembler, RejectsBadChunksAndStaysAsItWas) {
  const auto chunks = split(numbered(6), 2, 1 << 20);  // 3 chunks of 2
  Assembler a("bob");
  ASSERT_TRUE(a.add(chunks[0]));
  auto expect_rejected = [&](Chunk c, const std::string& part) {
    auto r = a.add(c);
    ASSERT_FALSE(r) << "accepted: " << part;
    EXPECT_TRUE(contains(r.error().message, part)) << r.error().message;
    EXPECT_TRUE(contains(r.error().message, "transfer from 'bob': chunk ")) << r.error().message;
    EXPECT_EQ(a.received(), 1u);
    EXPECT_EQ(a.received_beliefs(), 2u);
  };
  Chunk c = chunks[1];
  c.index = 3;
  expect_rejected(c, "index 3 is out of range (count 3)");
  c = chunks[1];
  c.count = 4;
  expect_rejected(c, "count 4 does not match the transfer's count 3");
  c = chunks[1];
  c.total_beliefs = 7;
  expect_rejected(c, "total_beliefs 7 does not match the transfer's total_beliefs 6");
  c = chunks[0];
  {
    beliefs::PointValue moved = c.beliefs[0].as<beliefs::PointValue>();
    moved.position.x() = 42;
    c.beliefs[0].set(moved);
  }
  expect_rejected(c, "arrived again with other beliefs");
  c = chunks[1];
  c.beliefs = numbered(5);
  expect_rejected(c, "more than its total_beliefs 6");
  c = chunks[1];
  c.count = 0;
  expect_rejected(c, "count is 0");
  // The last chunk must bring exactly the rest.
  ASSERT_TRUE(a.add(chunks[1]));
  c = chunks[2];
  c.beliefs.pop_back();
  auto short_last = a.add(c);
  ASSERT_FALSE(short_last);
  EXPECT_TRUE(contains(short_last.error().message, "the chunks hold 5 beliefs, the transfer announced total_beliefs 6")) << short_last.error().message;
  ASSERT_TRUE(a.add(chunks[2]));
  EXPECT_TRUE(a.complete());
}

TEST(Assembler, AGapKeepsItIncomplete) {
  const auto chunks = split(numbered(9), 3, 1 << 20);
  Assembler a("bob");
  ASSERT_TRUE(a.add(chunks[0]));
  ASSERT_TRUE(a.add(chunks[2]));
  EXPECT_FALSE(a.complete());
  EXPECT_EQ(a.missing(), std::vector<std::size_t>{1});
  EXPECT_EQ(a.next_expected(), 1u);
  auto early = a.take();
  ASSERT_FALSE(early);
  EXPECT_TRUE(contains(early.error().message, "not complete (2 of 3 chunks, 6 of 9 beliefs; missing chunks 1)")) << early.error().message;
}

TEST(Assembler, APeerThatStopsMidTransferIsRolledBackWithALogLine) {
  const auto chunks = split(numbered(9), 3, 1 << 20);
  const auto t0 = Clock::time_point{} + std::chrono::hours(1);
  AssemblerLimits limits;
  limits.timeout = std::chrono::seconds(5);
  Assembler a("bob", limits, t0);
  EXPECT_FALSE(a.expired(t0 + std::chrono::seconds(4)));
  ASSERT_TRUE(a.add(chunks[0], t0 + std::chrono::seconds(4)));
  EXPECT_FALSE(a.expired(t0 + std::chrono::seconds(8)));  // the chunk restarted the clock
  EXPECT_TRUE(a.expired(t0 + std::chrono::seconds(9)));
  const std::string line = a.abort("peer silent for 5 s");
  EXPECT_EQ(line, "transfer from 'bob' rolled back (peer silent for 5 s): 1 of 3 chunks, 3 of 9 beliefs; missing chunks 1, 2; nothing adopted");
  EXPECT_TRUE(a.aborted());
  EXPECT_EQ(a.received(), 0u);
  EXPECT_FALSE(a.complete());
  EXPECT_FALSE(a.expired(t0 + std::chrono::hours(1)));  // rolled back: nothing left to expire
  EXPECT_FALSE(a.add(chunks[1], t0));
  auto taken = a.take();
  ASSERT_FALSE(taken);
  EXPECT_TRUE(contains(taken.error().message, "rolled back")) << taken.error().message;
}

// ---- the send window --------------------------------------------------------------------------

TEST(SendWindow, AtMostWindowChunksAreUnacknowledged) {
  SendWindow w(5, 2);
  EXPECT_EQ(w.ready(), (std::vector<std::size_t>{0, 1}));
  EXPECT_TRUE(w.ready().empty());  // no credit left
  EXPECT_EQ(w.in_flight(), 2u);
  ASSERT_TRUE(w.acked(1));
  EXPECT_EQ(w.ready(), std::vector<std::size_t>{2});
  ASSERT_TRUE(w.acked(3));
  EXPECT_EQ(w.ready(), (std::vector<std::size_t>{3, 4}));
  ASSERT_TRUE(w.acked(2));  // stale: reordered acknowledgement
  EXPECT_EQ(w.next_expected(), 3u);
  EXPECT_EQ(w.in_flight(), 2u);
  auto beyond = w.acked(6);
  ASSERT_FALSE(beyond);
  EXPECT_TRUE(contains(beyond.error().message, "acknowledgement of 6 chunks, but only 5 were sent")) << beyond.error().message;
  EXPECT_FALSE(w.done());
  ASSERT_TRUE(w.acked(5));
  EXPECT_TRUE(w.done());
  EXPECT_TRUE(w.ready().empty());
}

TEST(SendWindow, RewindSendsTheUnacknowledgedAgain) {
  SendWindow w(4, 3);
  EXPECT_EQ(w.ready(), (std::vector<std::size_t>{0, 1, 2}));
  ASSERT_TRUE(w.acked(1));
  EXPECT_EQ(w.ready(), std::vector<std::size_t>{3});
  w.rewind();  // acknowledgement timed out
  EXPECT_EQ(w.in_flight(), 0u);
  EXPECT_EQ(w.ready(), (std::vector<std::size_t>{1, 2, 3}));
  SendWindow zero(2, 0);  // window 0 counts as 1
  EXPECT_EQ(zero.ready(), std::vector<std::size_t>{0});
}

TEST(SendWindow, DrivesAnAssemblerToCompletion) {
  const auto set = numbered(20);
  const auto chunks = split(set, 3, 1 << 20);
  SendWindow w(chunks.size(), 2);
  Assembler a("bob");
  int rounds = 0;
  while (!w.done() && rounds++ < 100) {
    const auto now = w.ready();
    EXPECT_LE(w.in_flight(), 2u);
    for (std::size_t i : now) ASSERT_TRUE(a.add(chunks[i]));
    ASSERT_TRUE(w.acked(a.next_expected()));
  }
  EXPECT_TRUE(w.done());
  ASSERT_TRUE(a.complete());
  EXPECT_EQ(*a.take(), set);
}

// ---- validation of foreign beliefs -------------------------------------------------------------

Belief good_plane() { return foreign_plane(17, {1, 0, 0}, 2.0, {2, 1, 1}, 4.0); }

struct Spoilt {
  const char* what;
  std::function<void(Belief&)> spoil;
  std::string message;  // the part of the message naming the field
};

TEST(ValidateForeign, RejectsEveryBadFieldWithAMessageNamingIt) {
  ASSERT_TRUE(validate_foreign(good_plane(), "bob")) << validate_foreign(good_plane(), "bob").error().message;
  const std::vector<Spoilt> cases{
      {"NaN value", [](Belief& b) { spoil_value(b, [](std::vector<double>& v) { v[1] = kNaN; }); }, "belief 17: value[1] is not finite (nan)"},
      {"inf value", [](Belief& b) { spoil_value(b, [](std::vector<double>& v) { v[0] = kInf; }); }, "belief 17: value[0] is not finite (inf)"},
      {"NaN uncertainty", [](Belief& b) { spoil_sigma(b, [](std::vector<double>& u) { u[0] = kNaN; }); }, "belief 17: uncertainty[0] is NaN"},
      {"inf uncertainty", [](Belief& b) { spoil_sigma(b, [](std::vector<double>& u) { u[1] = kInf; }); }, "belief 17: uncertainty[1] is not finite (inf)"},
      {"negative uncertainty", [](Belief& b) { spoil_sigma(b, [](std::vector<double>& u) { u[0] = -1; }); }, "belief 17: uncertainty[0] is negative"},
      {"value size", [](Belief& b) { spoil_value(b, [](std::vector<double>& v) { v.pop_back(); }); }, "belief 17: value has 7 numbers; a PLANE has 8"},
      {"unknown type", [](Belief& b) { b.type = static_cast<BeliefType>(42); }, "belief 17: type 42 is not a belief type"},
      {"oversized value", [](Belief& b) { spoil_value(b, [](std::vector<double>& v) { v.resize(33); }); }, "belief 17: value has 33 numbers, more than 32"},
      {"oversized uncertainty", [](Belief& b) { spoil_sigma(b, [](std::vector<double>& u) { u.resize(10); }); }, "belief 17: uncertainty has 10 numbers, more than 9"},
      {"oversized children", [](Belief& b) { b.children.resize(33, 13); }, "belief 17: children has 33 ids, more than 32"},
      {"oversized wp", [](Belief& b) { b.wp = std::string(1025, 'R'); }, "belief 17: wp has 1025 characters, more than 1024"},
      {"oversized name", [](Belief& b) { b.name = std::string(65, 'n'); }, "belief 17: name has 65 characters, more than 64"},
      {"unparsable wp", [](Belief& b) { b.wp = "e wr [R x"; }, "belief 17: wp 'e wr [R x' does not parse"},
      {"wrong signature", [](Belief& b) { b.wp = "e{at:(0, 0, 0) m} wr R{dir:(1, 0, 0)}"; },
       "belief 17: wp 'e{at:(0, 0, 0) m} wr R{dir:(1, 0, 0)}' has the structure 'R'; a PLANE is 'R2'"},
      {"partition mismatch", [](Belief& b) { b.source_robot = "carol"; },
       "belief 17: source_robot 'carol' does not match the partition 'bob' it arrived in"},
      {"no source robot", [](Belief& b) { b.source_robot.clear(); }, "belief 17: source_robot is empty"},
      {"normal not unit", [](Belief& b) { spoil_value(b, [](std::vector<double>& v) { v[0] = 2; }); }, "belief 17: value[0..2] (the plane's normal) is not unit length"},
      {"image on a plane", [](Belief& b) { b.image.resize(3); }, "belief 17: image: a PLANE carries no image"},
      {"bad frame", [](Belief& b) { b.frame = static_cast<beliefs::Frame>(7); }, "belief 17: frame 7 is neither robot"},
      {"provenance transform size", [](Belief& b) { b.provenance.transform = {1, 0, 0}; }, "belief 17: provenance.transform has 3 numbers"},
      {"provenance transform NaN",
       [](Belief& b) {
         b.provenance.source_id = 3;
         b.provenance.transform = beliefs::pose_value(Eigen::Isometry3d::Identity());
         b.provenance.transform[5] = kNaN;
       },
       "belief 17: provenance.transform[5] is not finite"},
      {"provenance sigma inf", [](Belief& b) { b.provenance.transform_sigma_m = kInf; }, "belief 17: provenance.transform_sigma_m is not a finite"},
  };
  for (const auto& c : cases) {
    Belief b = good_plane();
    c.spoil(b);
    auto r = validate_foreign(b, "bob");
    ASSERT_FALSE(r) << c.what << ": accepted";
    EXPECT_TRUE(contains(r.error().message, c.message)) << c.what << ": " << r.error().message;
    EXPECT_EQ(r.error().message.rfind("belief 17: ", 0), 0u) << c.what << ": " << r.error().message;
  }
}

TEST(ValidateForeign, ChecksAnImagesBytesAndSize) {
  ASSERT_TRUE(validate_foreign(image_belief(11, 4, 3), "bob"));
  Belief b = image_belief(11, 4, 3);
  b.image.pop_back();
  auto r = validate_foreign(b, "bob");
  ASSERT_FALSE(r);
  EXPECT_TRUE(contains(r.error().message, "belief 11: image has 35 bytes; 4 x 3 RGB needs 36")) << r.error().message;
  b = image_belief(11, 0, 0);
  b.set(beliefs::Image2Value{.width = 2048, .height = 1025, .camera = std::nullopt});  // 6 297 600 bytes
  r = validate_foreign(b, "bob");
  ASSERT_FALSE(r);
  EXPECT_TRUE(contains(r.error().message, "belief 11: image: 2048 x 1025 RGB is 6297600 bytes, more than 6291456 (6 MiB)")) << r.error().message;
  b = image_belief(11, 0, 0);
  b.image.resize(beliefs::kMaxImageBytes + 1);
  r = validate_foreign(b, "bob");
  ASSERT_FALSE(r);
  EXPECT_TRUE(contains(r.error().message, "belief 11: image has 6291457 bytes, more than 6291456")) << r.error().message;
  b = image_belief(11, 4, 3);
  b.set_flat_value({4.5, 3});
  r = validate_foreign(b, "bob");
  ASSERT_FALSE(r);
  EXPECT_TRUE(contains(r.error().message, "belief 11: value (4.5 x 3) is not an image size")) << r.error().message;
}

TEST(ValidateForeign, InfiniteUncertaintyIsUnknownOnlyForInnateKinds) {
  // A peer's innate robot_pose is "unknown" (uncertainty inf, Appendix A): fine.
  const BeliefStore bob = scenes::symmbot_store("bob");
  for (const auto& b : bob.all()) EXPECT_TRUE(validate_foreign(b, "bob")) << validate_foreign(b, "bob").error().message;
}

TEST(ValidateSet, RejectsDuplicateIdsAndAcceptsRelayedBeliefs) {
  auto set = numbered(3);
  ASSERT_TRUE(validate_set(set, "bob"));
  set.push_back(set[1]);
  auto dup = validate_set(set, "bob");
  ASSERT_FALSE(dup);
  EXPECT_TRUE(contains(dup.error().message, "set from 'bob': set[3]: belief 14: the id appears twice in the set")) << dup.error().message;
  // bob adopted this one from carol: its source robot names its origin.
  Belief relayed = foreign_point(40, {1, 1, 1});
  relayed.source_robot = "carol";
  relayed.provenance.source_id = 99;
  EXPECT_TRUE(validate_set({relayed}, "bob"));
  auto too_many = validate_set(numbered(3), "bob", 2);
  ASSERT_FALSE(too_many);
  EXPECT_TRUE(contains(too_many.error().message, "3 beliefs, more than 2")) << too_many.error().message;
}

// ---- adoption into a store -------------------------------------------------------------------------

Adoption from_bob(const Eigen::Isometry3d& T = alice_T_bob(), double sigma_m = 0.05, double sigma_rad = 0.01) {
  Adoption how;
  how.source_robot = "bob";
  how.own_world_T_source_world = T;
  how.transform_sigma_m = sigma_m;
  how.transform_sigma_rad = sigma_rad;
  return how;
}

struct Snapshot {
  std::vector<Belief> beliefs;
  beliefs::StoreState state;
  std::vector<AdoptedRecord> adopted;
  std::string json;
  explicit Snapshot(const BeliefStore& s) : beliefs(s.snapshot()), state(s.state()), adopted(s.adopted()), json(s.to_json().dump()) {}
  bool operator==(const Snapshot&) const = default;
};

TEST(Adopt, APlaneMovedByAKnownTransformLandsWhereExpectedWithTheTransformsUncertainty) {
  BeliefStore alice = localized_store("alice");
  const auto before = alice.size();
  const Eigen::Isometry3d T = planar(1.0, 2.0, 90.0);
  const std::vector<Belief> set{foreign_plane(20, {1, 0, 0}, 2.0, {2, 1, 1}, 4.0, 0.01, 0.005), foreign_line(21, {0, 3, 0}, {0, 0, 1}, 0.02),
                                foreign_point(22, {3, 0, 2}, 0.03)};
  auto report = alice.adopt(set, from_bob(T, 0.05, 0.01));
  ASSERT_TRUE(report) << report.error().message;
  EXPECT_EQ(report->added, 3u);
  EXPECT_EQ(report->merged, 0u);
  EXPECT_EQ(alice.size(), before + 3);
  ASSERT_EQ(report->changes.changes.size(), 3u);

  // The plane x = 2 of bob's world, turned 90° and moved by (1, 2): y = 4.
  const Belief& plane = *alice.find(report->changes.changes[0].id);
  ASSERT_EQ(plane.type, BeliefType::Plane);
  EXPECT_NEAR(plane.as<beliefs::PlaneValue>().normal.x(), 0.0, 1e-12);
  EXPECT_NEAR(plane.as<beliefs::PlaneValue>().normal.y(), 1.0, 1e-12);
  EXPECT_NEAR(plane.as<beliefs::PlaneValue>().offset_m, 4.0, 1e-12);  // offset
  EXPECT_NEAR(plane.as<beliefs::PlaneValue>().centroid.x(), 0.0, 1e-12);  // centroid (0, 4, 1)
  EXPECT_NEAR(plane.as<beliefs::PlaneValue>().centroid.y(), 4.0, 1e-12);
  EXPECT_NEAR(plane.as<beliefs::PlaneValue>().centroid.z(), 1.0, 1e-12);
  EXPECT_NEAR(plane.as<beliefs::PlaneValue>().area_m2, 4.0, 1e-12);
  // Variances add: 0.01² + 0.05² + (|c| 0.01)² with |c| = sqrt(6); normal 0.005² + 0.01².
  ASSERT_EQ(plane.flat_sigma().size(), 2u);
  EXPECT_NEAR(plane.sigma<beliefs::PlaneSigma>().offset_m, std::sqrt(0.0001 + 0.0025 + 6 * 0.0001), 1e-12);
  EXPECT_NEAR(plane.sigma<beliefs::PlaneSigma>().normal_rad, std::sqrt(0.000025 + 0.0001), 1e-12);
  EXPECT_GT(plane.sigma<beliefs::PlaneSigma>().offset_m, 0.05);
  // Full provenance.
  EXPECT_EQ(plane.source_robot, "bob");
  EXPECT_EQ(plane.provenance.source_id, 20u);
  EXPECT_EQ(plane.provenance.source_revision, 3u);
  EXPECT_EQ(plane.provenance.transform, beliefs::pose_value(T));
  EXPECT_EQ(plane.provenance.transform_sigma_m, 0.05);
  EXPECT_EQ(plane.provenance.transform_sigma_rad, 0.01);
  EXPECT_EQ(plane.observations, 4u);  // bob's observations come along
  EXPECT_TRUE(contains(plane.wp, "e{at:(0, 4, 1) m} wr R2")) << plane.wp;

  const Belief& line = *alice.find(report->changes.changes[1].id);
  ASSERT_EQ(line.type, BeliefType::Line);
  EXPECT_NEAR((line.as<beliefs::LineValue>().point - Eigen::Vector3d(-2, 2, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((line.as<beliefs::LineValue>().direction - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(line.sigma<beliefs::PositionSigma>().position_m, std::sqrt(0.0004 + 0.0025 + 9 * 0.0001), 1e-12);
  EXPECT_EQ(line.provenance.source_id, 21u);

  const Belief& point = *alice.find(report->changes.changes[2].id);
  ASSERT_EQ(point.type, BeliefType::Point);
  EXPECT_NEAR((point.as<beliefs::PointValue>().position - Eigen::Vector3d(1, 5, 2)).norm(), 0.0, 1e-12);
  EXPECT_EQ(point.as<beliefs::PointValue>().kind, 1.0);  // the corner kind stays
  EXPECT_NEAR(point.sigma<beliefs::PositionSigma>().position_m, std::sqrt(0.0009 + 0.0025 + 13 * 0.0001), 1e-12);
  EXPECT_EQ(point.provenance.source_id, 22u);
  EXPECT_EQ(point.provenance.source_revision, 2u);

  // The ledger.
  EXPECT_EQ(alice.adopted().size(), 3u);
  EXPECT_EQ(report->adopted, alice.adopted());
}

TEST(Adopt, AMatchMergesIntoTheOwnBeliefAndTheRestIsAdded) {
  BeliefStore alice = alice_store();
  const BeliefStore bob = bob_store();
  const auto own_planes = alice.ids_of(BeliefType::Plane);
  ASSERT_EQ(own_planes.size(), 3u);
  std::map<BeliefId, Belief> own_before;
  for (BeliefId id : own_planes) own_before[id] = *alice.find(id);

  auto report = alice.adopt(bob.snapshot(), from_bob(alice_T_bob(), 0.02, 0.005));
  ASSERT_TRUE(report) << report.error().message;
  EXPECT_EQ(report->merged, 3u);  // floor, west, south: alice sees them too
  EXPECT_EQ(report->added, 2u);   // east, north: new to alice
  EXPECT_EQ(report->received, bob.size());
  // Everything else was skipped with a reason: innate (12), combined, the world frame.
  EXPECT_EQ(report->skipped.size(), bob.size() - 5);
  std::size_t innate = 0, combined = 0, world_frame = 0;
  for (const auto& s : report->skipped) {
    innate += contains(s.reason, "innate") ? 1 : 0;
    combined += contains(s.reason, "combined WP: re-derived here") ? 1 : 0;
    world_frame += contains(s.reason, "world frame") && !contains(s.reason, "innate") ? 1 : 0;
  }
  EXPECT_EQ(innate, 12u);
  EXPECT_EQ(world_frame, 1u);
  EXPECT_EQ(combined, bob.size() - 5 - 12 - 1);

  // Merged: the own belief keeps its id, its source robot and its (empty) provenance; a peer contributed.
  for (BeliefId id : own_planes) {
    const Belief& b = *alice.find(id);
    EXPECT_EQ(b.source_robot, "alice");
    EXPECT_EQ(b.provenance, Provenance{});
    EXPECT_EQ(b.observations, own_before[id].observations + 1);
    EXPECT_GT(b.revision, own_before[id].revision);
    EXPECT_LT(b.sigma<beliefs::PlaneSigma>().offset_m, own_before[id].sigma<beliefs::PlaneSigma>().offset_m);  // Γ: two observations are surer than one
    EXPECT_NEAR((b.as<beliefs::PlaneValue>().normal - own_before[id].as<beliefs::PlaneValue>().normal).norm(), 0.0, 1e-9);  // the same plane
  }
  // Added: bob's east wall (x = 5, normal -x in bob's world) in alice's world: normal R(-1,0,0) = (0,-1,0).
  const auto planes = alice.ids_of(BeliefType::Plane);
  ASSERT_EQ(planes.size(), 5u);
  const scenes::WorldPlane east = moved(scenes::east_wall(), alice_T_bob());
  bool found_east = false;
  for (BeliefId id : planes) {
    const Belief& b = *alice.find(id);
    if (own_before.contains(id)) continue;
    EXPECT_EQ(b.source_robot, "bob");
    EXPECT_NE(b.provenance.source_id, 0u);
    EXPECT_EQ(b.provenance.transform, beliefs::pose_value(alice_T_bob()));
    if ((b.as<beliefs::PlaneValue>().normal - east.normal).norm() < 1e-9) {
      found_east = true;
      EXPECT_NEAR(b.as<beliefs::PlaneValue>().offset_m, east.offset_m, 1e-9);
      EXPECT_EQ(b.provenance.source_id, bob.ids_of(BeliefType::Plane)[3]);  // bob's fourth plane is the east wall
    }
  }
  EXPECT_TRUE(found_east);
  // Alice combined the new walls with her own (§3.2.5): she now has the west-east and south-north pairs.
  EXPECT_GE(alice.ids_of(BeliefType::PlanePair).size(), 2u);
  // The change list reports every merged and added id.
  std::size_t merged = 0, added_planes = 0;
  for (const auto& c : report->changes.changes) {
    if (c.kind == Change::Kind::Merged) ++merged;
    if (c.kind == Change::Kind::Added && alice.find(c.id)->type == BeliefType::Plane) ++added_planes;
  }
  EXPECT_EQ(merged, 3u);
  EXPECT_EQ(added_planes, 2u);
}

TEST(Adopt, TheSameSetTwiceChangesNothingTheSecondTime) {
  BeliefStore alice = alice_store();
  BeliefStore bob = bob_store();
  auto first = alice.adopt(bob.snapshot(), from_bob());
  ASSERT_TRUE(first) << first.error().message;
  ASSERT_EQ(first->added + first->merged, 5u);
  const Snapshot after_first(alice);
  auto second = alice.adopt(bob.snapshot(), from_bob());
  ASSERT_TRUE(second) << second.error().message;
  EXPECT_EQ(second->added, 0u);
  EXPECT_EQ(second->merged, 0u);
  EXPECT_TRUE(second->changes.changes.empty());
  EXPECT_EQ(second->skipped.size(), bob.size());
  std::size_t already = 0;
  for (const auto& s : second->skipped) already += contains(s.reason, "already adopted at revision") ? 1 : 0;
  EXPECT_EQ(already, 5u);
  EXPECT_TRUE(Snapshot(alice) == after_first) << "a second adoption of the same set changed the store";

  // A newer revision of one of bob's planes is revised in again; its
  // evidence is bob's, which alice holds already (issue 22 §2): fused by
  // covariance intersection, the same numbers change nothing but the ledger.
  std::vector<Belief> newer = bob.snapshot();
  Belief* east = nullptr;
  for (auto& b : newer)
    if (b.id == bob.ids_of(BeliefType::Plane)[3]) east = &b;
  ASSERT_NE(east, nullptr);
  ++east->revision;
  auto third = alice.adopt(newer, from_bob());
  ASSERT_TRUE(third) << third.error().message;
  EXPECT_EQ(third->merged, 0u);
  EXPECT_EQ(third->added, 0u);
  EXPECT_TRUE(third->changes.changes.empty());
  EXPECT_TRUE(alice.snapshot() == after_first.beliefs) << "bob's evidence, sent again, changed alice's beliefs";
  EXPECT_TRUE(alice.state() == after_first.state);
  std::size_t agreed = 0;
  for (const auto& s : third->skipped) agreed += contains(s.reason, "no new evidence") ? 1 : 0;
  EXPECT_EQ(agreed, 1u);
  EXPECT_EQ(third->adopted.size(), 1u);
  EXPECT_EQ(third->adopted[0].source_revision, east->revision);

  // A newer revision that is surer (bob saw the wall again): taken, but
  // never surer than bob's own, and counted no more than bob counts it.
  const BeliefId into = third->adopted[0].into;
  const Belief had = *alice.find(into);
  ++east->revision;
  east->observations += 3;
  east->set_sigma(beliefs::PlaneSigma{0.5 * east->sigma<beliefs::PlaneSigma>().offset_m, east->sigma<beliefs::PlaneSigma>().normal_rad});
  auto fourth = alice.adopt(newer, from_bob());
  ASSERT_TRUE(fourth) << fourth.error().message;
  EXPECT_EQ(fourth->merged, 1u);
  const Belief& now = *alice.find(into);
  EXPECT_LT(now.sigma<beliefs::PlaneSigma>().offset_m, had.sigma<beliefs::PlaneSigma>().offset_m);
  EXPECT_EQ(now.observations, std::max(had.observations, east->observations));
}

TEST(Adopt, ARejectedSetLeavesTheStoreExactlyAsItWas) {
  BeliefStore alice = alice_store();
  const BeliefStore bob = bob_store();
  const Snapshot before(alice);
  auto set = bob.snapshot();
  Belief bad = good_plane();
  bad.id = 500;
  spoil_value(bad, [](std::vector<double>& v) { v[2] = kNaN; });
  set.push_back(bad);  // the last one: the good ones before it must not have gone in
  auto r = alice.adopt(set, from_bob());
  ASSERT_FALSE(r);
  EXPECT_TRUE(contains(r.error().message, "adopt from 'bob': set[" + std::to_string(set.size() - 1) + "]: belief 500: value[2] is not finite"))
      << r.error().message;
  EXPECT_TRUE(Snapshot(alice) == before);

  // Duplicate ids, a bad transform, its own robot, a store without world frame: refused, untouched.
  auto dup = bob.snapshot();
  dup.push_back(dup.back());
  auto d = alice.adopt(dup, from_bob());
  ASSERT_FALSE(d);
  EXPECT_TRUE(contains(d.error().message, "the id appears twice in the set")) << d.error().message;
  Adoption skewed = from_bob();
  skewed.own_world_T_source_world.matrix()(0, 1) = 0.5;
  auto s = alice.adopt(bob.snapshot(), skewed);
  ASSERT_FALSE(s);
  EXPECT_TRUE(contains(s.error().message, "own_world_T_source_world is not a rigid transform")) << s.error().message;
  Adoption self = from_bob();
  self.source_robot = "alice";
  auto own = alice.adopt(bob.snapshot(), self);
  ASSERT_FALSE(own);
  EXPECT_TRUE(contains(own.error().message, "is this store's own robot")) << own.error().message;
  Adoption nan_sigma = from_bob();
  nan_sigma.transform_sigma_rad = kNaN;
  auto ns = alice.adopt(bob.snapshot(), nan_sigma);
  ASSERT_FALSE(ns);
  EXPECT_TRUE(contains(ns.error().message, "transform_sigma_rad is not a finite number")) << ns.error().message;
  EXPECT_TRUE(Snapshot(alice) == before);

  BeliefStore lost = scenes::symmbot_store("carla");
  const Snapshot lost_before(lost);
  auto nowhere = lost.adopt(bob.snapshot(), from_bob());
  ASSERT_FALSE(nowhere);
  EXPECT_TRUE(contains(nowhere.error().message, "no world frame yet")) << nowhere.error().message;
  EXPECT_TRUE(Snapshot(lost) == lost_before);
}

TEST(Adopt, TheWorldFrameImageIsTakenOnlyWhenAsked) {
  BeliefStore alice = localized_store("alice");
  const Belief image = image_belief(11, 4, 3);
  auto not_asked = alice.adopt({image}, from_bob());
  ASSERT_TRUE(not_asked) << not_asked.error().message;
  EXPECT_EQ(not_asked->updated, 0u);
  ASSERT_EQ(not_asked->skipped.size(), 1u);
  EXPECT_TRUE(contains(not_asked->skipped[0].reason, "innate IMAGE2 of the peer")) << not_asked->skipped[0].reason;
  EXPECT_TRUE(alice.find(11)->image.empty());

  Adoption how = from_bob();
  how.take_world_frame_image = true;
  auto asked = alice.adopt({image}, how);
  ASSERT_TRUE(asked) << asked.error().message;
  EXPECT_EQ(asked->updated, 1u);
  const Belief& own = *alice.find(11);
  EXPECT_EQ(own.image, image.image);
  EXPECT_EQ(own.as<beliefs::Image2Value>().width, image.as<beliefs::Image2Value>().width);
  EXPECT_EQ(own.as<beliefs::Image2Value>().height, image.as<beliefs::Image2Value>().height);
  EXPECT_EQ(own.as<beliefs::Image2Value>().camera.has_value(), image.as<beliefs::Image2Value>().camera.has_value());
  EXPECT_EQ(own.name, "world_frame_image");  // still the robot's own belief 11
  EXPECT_EQ(own.provenance.source_id, 11u);
  ASSERT_EQ(asked->changes.changes.size(), 1u);
  EXPECT_EQ(asked->changes.changes[0], (Change{11, Change::Kind::Updated}));
  auto again = alice.adopt({image}, how);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->updated, 0u);
  EXPECT_TRUE(again->changes.changes.empty());
}

TEST(Adopt, LinesAndPointsMergeRobotFrameBeliefsAreSkippedAndTheSetIsBounded) {
  BeliefStore alice = localized_store("alice");
  const Eigen::Isometry3d T = planar(1.0, 2.0, 90.0);
  auto first = alice.adopt({foreign_line(21, {0, 3, 0}, {0, 0, 1}), foreign_point(22, {3, 0, 2})}, from_bob(T));
  ASSERT_TRUE(first) << first.error().message;
  ASSERT_EQ(first->added, 2u);
  const auto size = alice.size();
  // Another peer saw the same line and point (2 cm off): Ψ_R and Ψ_E match, Γ merges.
  Adoption from_carol = from_bob(T);
  from_carol.source_robot = "carol";
  Belief line = foreign_line(5021, {0.02, 3, 0}, {0, 0, 1});
  Belief point = foreign_point(5022, {3, 0.02, 2});
  Belief robot_frame = foreign_point(5023, {9, 9, 9});
  robot_frame.frame = beliefs::Frame::Robot;
  for (Belief* b : {&line, &point, &robot_frame}) b->source_robot = "carol";
  auto second = alice.adopt({line, point, robot_frame}, from_carol);
  ASSERT_TRUE(second) << second.error().message;
  EXPECT_EQ(second->merged, 2u);
  EXPECT_EQ(second->added, 0u);
  ASSERT_EQ(second->skipped.size(), 1u);
  EXPECT_EQ(second->skipped[0].source_id, 5023u);
  EXPECT_TRUE(contains(second->skipped[0].reason, "robot-frame belief")) << second->skipped[0].reason;
  EXPECT_EQ(alice.size(), size);
  const Belief& merged_line = *alice.find(first->changes.changes[0].id);
  EXPECT_EQ(merged_line.source_robot, "bob");                // the first adopter's provenance stays
  EXPECT_EQ(merged_line.provenance.source_id, 21u);
  EXPECT_EQ(merged_line.observations, 2u);
  EXPECT_EQ(alice.adopted().size(), 4u);                    // bob's two and carol's two

  Adoption small = from_bob(T);
  small.max_beliefs = 2;
  const Snapshot before(alice);
  auto too_many = alice.adopt(numbered(3, 100), small);
  ASSERT_FALSE(too_many);
  EXPECT_TRUE(contains(too_many.error().message, "3 beliefs, more than max_beliefs (2)")) << too_many.error().message;
  EXPECT_TRUE(Snapshot(alice) == before);
}

TEST(ValidateForeign, ACylindersAxisRadiusAndSizeAreChecked) {
  const Belief good = foreign_cylinder(30, {2, 1, 1}, {1, 0, 0}, 0.3, 2.0);
  ASSERT_TRUE(validate_foreign(good, "bob")) << validate_foreign(good, "bob").error().message;
  const std::vector<Spoilt> cases{
      {"value size", [](Belief& b) { spoil_value(b, [](std::vector<double>& v) { v.pop_back(); }); }, "belief 30: value has 8 numbers; a CYLINDER has 9"},
      {"NaN axis", [](Belief& b) { spoil_value(b, [](std::vector<double>& v) { v[4] = kNaN; }); }, "belief 30: value[4] is not finite (nan)"},
      {"zero axis", [](Belief& b) { spoil_value(b, [](std::vector<double>& v) { v[3] = 0; }); }, "belief 30: value[3..5] (the cylinder's axis) is not unit length (|v| = 0)"},
      {"negative radius", [](Belief& b) { spoil_value(b, [](std::vector<double>& v) { v[6] = -0.3; }); }, "belief 30: value[6] (the cylinder's radius_m) = -0.3 is not a radius"},
      {"huge radius", [](Belief& b) { spoil_value(b, [](std::vector<double>& v) { v[6] = 80; }); }, "belief 30: value[6] (the cylinder's radius_m) = 80 is not a radius (0 < r < 50 m)"},
      {"negative length", [](Belief& b) { spoil_value(b, [](std::vector<double>& v) { v[7] = -1; }); }, "belief 30: value[7] (the cylinder's length_m) is negative"},
      {"negative support", [](Belief& b) { spoil_value(b, [](std::vector<double>& v) { v[8] = -5; }); }, "belief 30: value[8] (the cylinder's support) is negative"},
      {"inf uncertainty", [](Belief& b) { spoil_sigma(b, [](std::vector<double>& u) { u[1] = kInf; }); }, "belief 30: uncertainty[1] is not finite (inf)"},
      {"wrong signature", [](Belief& b) { b.wp = "e{at:(2, 1, 1) m} wr R2"; }, "has the structure 'R2'; a CYLINDER is 'O wr R'"},
  };
  for (const auto& c : cases) {
    Belief b = good;
    c.spoil(b);
    auto r = validate_foreign(b, "bob");
    ASSERT_FALSE(r) << c.what << ": accepted";
    EXPECT_TRUE(contains(r.error().message, c.message)) << c.what << ": " << r.error().message;
  }
}

TEST(Adopt, APeersCylinderIsCarriedIntoThisWorldFrameAndAnotherPeersViewMergesIntoIt) {
  BeliefStore alice = localized_store("alice");
  const Eigen::Isometry3d T = planar(1.0, 2.0, 90.0);
  // bob's pillar lies along x through (2, 1, 1) of his world (a fallen one: the transform turns its axis).
  auto first = alice.adopt({foreign_cylinder(30, {2, 1, 1}, {1, 0, 0}, 0.3, 2.0)}, from_bob(T, 0.05, 0.01));
  ASSERT_TRUE(first) << first.error().message;
  ASSERT_EQ(first->added, 1u);
  ASSERT_EQ(alice.ids_of(BeliefType::Cylinder).size(), 1u);
  const BeliefId id = alice.ids_of(BeliefType::Cylinder).front();
  {
    const Belief& c = *alice.find(id);
    EXPECT_EQ(c.frame, beliefs::Frame::World);
    EXPECT_NEAR((c.as<beliefs::CylinderValue>().axis_point - Eigen::Vector3d(0, 4, 1)).norm(), 0.0, 1e-12);  // T (2, 1, 1)
    EXPECT_NEAR((c.as<beliefs::CylinderValue>().axis - Eigen::Vector3d(0, 1, 0)).norm(), 0.0, 1e-12);  // R x
    EXPECT_EQ(c.as<beliefs::CylinderValue>().radius_m, 0.3);
    EXPECT_EQ(c.as<beliefs::CylinderValue>().length_m, 2.0);
    EXPECT_EQ(c.as<beliefs::CylinderValue>().support, 2000.0);
    // Variances add: 0.01² + 0.05² + (|p| 0.01)² with |p| = sqrt(6); the axis 0.005² + 0.01².
    ASSERT_EQ(c.flat_sigma().size(), 2u);
    EXPECT_NEAR(c.sigma<beliefs::CylinderSigma>().radial_m, std::sqrt(0.0001 + 0.0025 + 6 * 0.0001), 1e-12);
    EXPECT_NEAR(c.sigma<beliefs::CylinderSigma>().axis_rad, std::sqrt(0.000025 + 0.0001), 1e-12);
    EXPECT_EQ(c.source_robot, "bob");
    EXPECT_EQ(c.provenance.source_id, 30u);
    EXPECT_EQ(c.provenance.source_revision, 5u);
    EXPECT_EQ(c.provenance.transform, beliefs::pose_value(T));
    EXPECT_EQ(c.observations, 3u);
    EXPECT_TRUE(contains(c.wp, "e{at:(0, 4, 1) m} wr O{radius:0.3 m, axis:(0, 1, 0)} wr R{dir:(0, 1, 0), range:[-1, 1 m]}")) << c.wp;
  }
  // carol saw the same pillar from its other end (3 cm off, radius 0.32, axis the other way, twice the inliers): merged.
  Adoption from_carol = from_bob(T);
  from_carol.source_robot = "carol";
  Belief view = foreign_cylinder(77, {2.5, 1.03, 1}, {-1, 0, 0}, 0.32, 2.0, 4000);
  view.source_robot = "carol";
  auto second = alice.adopt({view}, from_carol);
  ASSERT_TRUE(second) << second.error().message;
  EXPECT_EQ(second->merged, 1u);
  EXPECT_EQ(second->added, 0u);
  ASSERT_EQ(alice.ids_of(BeliefType::Cylinder).size(), 1u);
  const Belief& merged = *alice.find(id);
  EXPECT_NEAR(merged.as<beliefs::CylinderValue>().radius_m, (2000 * 0.30 + 4000 * 0.32) / 6000.0, 1e-12);
  EXPECT_EQ(merged.as<beliefs::CylinderValue>().support, 6000.0);
  EXPECT_NEAR(merged.as<beliefs::CylinderValue>().length_m, 2.5, 1e-9);  // bob's 1 .. 3 and carol's 1.5 .. 3.5 along x of bob's world
  EXPECT_EQ(merged.observations, 3u + 3u);
  EXPECT_EQ(merged.provenance.source_id, 30u);  // the first adopter's provenance stays
  EXPECT_EQ(alice.adopted().size(), 2u);
}

// ---- adoption into a BeliefDb --------------------------------------------------------------------------

class AdoptDb : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "wpca_adopt_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  [[nodiscard]] std::string file() const { return (dir_ / "alice.db").string(); }
  fs::path dir_;
};

beliefs::FrameRecord record_of(const AdoptReport& r) {
  beliefs::FrameRecord f;
  f.seq = r.changes.seq;
  f.wps_in = static_cast<std::uint32_t>(r.received);
  f.added = static_cast<std::uint32_t>(r.changes.added);
  f.merged = static_cast<std::uint32_t>(r.changes.merged);
  f.removed = static_cast<std::uint32_t>(r.changes.removed);
  f.belief_count = static_cast<std::uint32_t>(r.changes.belief_count);
  return f;
}

// What the beliefs node does with a report: the changed beliefs and the ledger, one transaction.
BeliefDb::Result commit(BeliefDb& db, const BeliefStore& store, const AdoptReport& r) {
  std::vector<Belief> upserts;
  std::vector<BeliefId> removed;
  for (const auto& c : r.changes.changes) {
    if (c.kind == Change::Kind::Removed) removed.push_back(c.id);
    else upserts.push_back(*store.find(c.id));
  }
  return db.commit_adoption(upserts, removed, store.state(), r.adopted, record_of(r));
}

TEST_F(AdoptDb, ProvenanceAndTheLedgerRoundTripThroughSqlite) {
  BeliefStore alice = alice_store();
  auto db = BeliefDb::open(file(), "alice");
  ASSERT_TRUE(db) << db.error().message;
  ASSERT_TRUE(db->commit(alice.all(), {}, alice.state(), {}));
  auto report = alice.adopt(bob_store().snapshot(), from_bob());
  ASSERT_TRUE(report) << report.error().message;
  ASSERT_TRUE(commit(*db, alice, *report));

  auto reopened = BeliefDb::open(file(), "alice");
  ASSERT_TRUE(reopened);
  auto loaded = reopened->load();
  ASSERT_TRUE(loaded) << loaded.error().message;
  EXPECT_EQ(loaded->beliefs, alice.snapshot());  // every field, provenance included
  EXPECT_EQ(loaded->adopted, alice.adopted());
  EXPECT_EQ(loaded->state, alice.state());
  std::size_t with_provenance = 0;
  for (const auto& b : loaded->beliefs) with_provenance += b.provenance.adopted() ? 1 : 0;
  EXPECT_EQ(with_provenance, 2u);

  // A restarted store remembers what it adopted: the same set again changes nothing.
  BeliefStore restarted = scenes::symmbot_store("alice");
  ASSERT_TRUE(restarted.restore(loaded->beliefs, loaded->state, loaded->adopted));
  auto again = restarted.adopt(bob_store().snapshot(), from_bob());
  ASSERT_TRUE(again);
  EXPECT_EQ(again->added + again->merged, 0u);
  EXPECT_TRUE(again->changes.changes.empty());
}

TEST_F(AdoptDb, ARejectedSetOrAFailedCommitLeavesTheFileUnchanged) {
  BeliefStore alice = alice_store();
  auto db = BeliefDb::open(file(), "alice");
  ASSERT_TRUE(db) << db.error().message;
  ASSERT_TRUE(db->commit(alice.all(), {}, alice.state(), {}));
  auto before = db->load();
  ASSERT_TRUE(before);
  const auto frames_before = db->frames();

  // Rejected by the store: nothing to commit, the file as it was.
  auto set = bob_store().snapshot();
  set[14].wp = "e wr [R x";
  auto rejected = alice.adopt(set, from_bob());
  ASSERT_FALSE(rejected);
  EXPECT_TRUE(contains(rejected.error().message, "does not parse")) << rejected.error().message;

  // A commit that fails half-way (a ledger entry without a source, after the beliefs were written) rolls back.
  BeliefStore copy = alice;
  auto report = copy.adopt(bob_store().snapshot(), from_bob());
  ASSERT_TRUE(report);
  report->adopted.push_back(AdoptedRecord{"", 0, 0, 0});
  auto failed = commit(*db, copy, *report);
  ASSERT_FALSE(failed);
  EXPECT_TRUE(contains(failed.error().message, "an adoption record has no source")) << failed.error().message;
  EXPECT_TRUE(contains(failed.error().message, "rolled back")) << failed.error().message;

  auto integrity = db->integrity_check();
  ASSERT_TRUE(integrity);
  EXPECT_EQ(*integrity, "ok");
  auto after = db->load();
  ASSERT_TRUE(after);
  EXPECT_EQ(after->beliefs, before->beliefs);
  EXPECT_EQ(after->adopted, before->adopted);
  EXPECT_EQ(after->state, before->state);
  EXPECT_EQ(after->last_frame, before->last_frame);
  EXPECT_EQ(*db->frames(), *frames_before);
}

}  // namespace
}  // namespace wpca::sharing
