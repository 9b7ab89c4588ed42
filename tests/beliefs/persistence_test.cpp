// wpca::belief_db (persistence.hpp) on its own: round trips, reopening,
// rollback, refusal of foreign files, crash safety under SIGKILL, a 100k
// store and the JSON export.
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "wpca/beliefs/persistence.hpp"

namespace {

namespace fs = std::filesystem;
using namespace wpca;
using namespace wpca::beliefs;

constexpr double kInf = std::numeric_limits<double>::infinity();

class BeliefDbTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "wpca_belief_db_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  [[nodiscard]] std::string file(const std::string& name = "beliefs.db") const { return (dir_ / name).string(); }

  fs::path dir_;
};

BeliefDb open_ok(const std::string& path, const std::string& robot = "r1", const DbOptions& options = {}) {
  auto db = BeliefDb::open(path, robot, options);
  if (!db) ADD_FAILURE() << db.error().message;
  return std::move(*db);
}

Belief plane(BeliefId id, std::uint64_t seq) {
  Belief b;
  b.id = id;
  b.type = BeliefType::Plane;
  b.name = "plane_" + std::to_string(id);
  b.set(PlaneValue{{0.0, 0.0, 1.0}, 0.25 * id, {1.0, 2.0, 0.0}, 3.5});
  b.set_sigma(PlaneSigma{0.01, 0.002});
  b.wp = "e wr R2{normal:(0, 0, 1)}";
  b.source_robot = "r1";
  b.revision = 1;
  b.observations = 1;
  b.first_seq = b.last_seq = seq;
  return b;
}

FrameRecord frame_of(std::uint64_t seq, std::uint32_t added = 0, std::uint32_t count = 0) {
  FrameRecord f;
  f.seq = seq;
  f.wps_in = added + 3;
  f.added = added;
  f.merged = 2;
  f.removed = 1;
  f.belief_count = count;
  f.committed_at_ms = 1'700'000'000'000 + static_cast<std::int64_t>(seq);
  return f;
}

StoreState state_at(std::uint64_t seq, BeliefId next_id) {
  StoreState s;
  s.next_id = next_id;
  s.has_last_seq = true;
  s.last_seq = seq;
  return s;
}

// Bitwise equality of double vectors: NaN payloads and -0.0 count.
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}
void expect_same(const Belief& got, const Belief& want) {
  EXPECT_EQ(got.id, want.id);
  EXPECT_EQ(got.type, want.type);
  EXPECT_EQ(got.name, want.name);
  EXPECT_TRUE(same_bits(got.flat_value(), want.flat_value())) << "belief " << want.id;
  EXPECT_TRUE(same_bits(got.flat_sigma(), want.flat_sigma())) << "belief " << want.id;
  EXPECT_EQ(got.parent, want.parent);
  EXPECT_EQ(got.children, want.children);
  EXPECT_EQ(got.wp, want.wp);
  EXPECT_EQ(got.source_robot, want.source_robot);
  EXPECT_EQ(got.revision, want.revision);
  EXPECT_EQ(got.observations, want.observations);
  EXPECT_EQ(got.frame, want.frame);
  EXPECT_EQ(got.first_seq, want.first_seq);
  EXPECT_EQ(got.last_seq, want.last_seq);
  EXPECT_EQ(got.image, want.image);
}
void expect_same_state(const StoreState& got, const StoreState& want) {
  EXPECT_EQ(got.next_id, want.next_id);
  EXPECT_EQ(got.has_last_seq, want.has_last_seq);
  EXPECT_EQ(got.last_seq, want.last_seq);
  EXPECT_EQ(got.world_frame_known, want.world_frame_known);
  EXPECT_EQ(std::memcmp(got.world_T_odom.matrix().data(), want.world_T_odom.matrix().data(), 16 * sizeof(double)), 0);
}

// Runs SQL on a closed store behind the library's back (tampering).
void raw_sql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  EXPECT_EQ(rc, SQLITE_OK) << (err != nullptr ? err : "");
  sqlite3_free(err);
  sqlite3_close(db);
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// ---- round trips ------------------------------------------------------------

TEST_F(BeliefDbTest, RoundTripsEveryFieldBitExact) {
  const double nan_payload = std::bit_cast<double>(std::uint64_t{0x7ff8'dead'beef'0001});
  const double neg_nan = -std::numeric_limits<double>::quiet_NaN();
  std::vector<Belief> beliefs;
  {
    Belief pose;
    pose.id = 1;
    pose.type = BeliefType::Pose;
    pose.name = "Robot Pose";
    pose.set_flat_value({1, 0, 0, 0.1, 0, 1, 0, -0.2, 0, 0, 1, 0, 0, 0, 0, 1});
    pose.set_flat_sigma({kInf, kInf, kInf});
    pose.frame = Frame::World;
    beliefs.push_back(pose);
  }
  {
    Belief odd;
    odd.id = 7;
    odd.type = BeliefType::Corner;
    odd.name = std::string("wall \xE2\x89\x80 corner\0with nul", 25);  // UTF-8 and an embedded NUL
    odd.set_flat_value({-0.0, std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::max(), -kInf, 0.1 + 0.2, 2.0});
    odd.set_flat_sigma({nan_payload, neg_nan, kInf, -kInf, 1e-300});
    odd.parent = 4294967295u;
    odd.children = {3, 4, 5, 4294967295u};
    odd.wp = "e wr [R x R] wr Z3{center:(1, 2, 0) m}";
    odd.source_robot = "r2";
    odd.revision = 4294967295u;
    odd.observations = 123456;
    odd.frame = Frame::Robot;
    odd.first_seq = 0;
    odd.last_seq = std::numeric_limits<std::uint64_t>::max();  // above int64's range: stored as the same bits
    beliefs.push_back(odd);
  }
  {
    Belief image;
    image.id = 9;
    image.type = BeliefType::Image2;
    image.name = "wall texture";
    image.set_flat_value({4, 3});
    image.image.resize(4 * 3 * 3);
    for (std::size_t i = 0; i < image.image.size(); ++i) image.image[i] = static_cast<std::uint8_t>(i * 37 + 1);
    image.image[5] = 0;  // zero bytes inside the blob
    beliefs.push_back(image);
  }
  {
    Belief empty;  // every vector empty, every string empty
    empty.id = 12;
    empty.type = BeliefType::WorldFrame;
    beliefs.push_back(empty);
  }
  beliefs.push_back(plane(13, 42));

  StoreState state;
  state.next_id = 14;
  state.has_last_seq = true;
  state.last_seq = (std::uint64_t{1} << 63) + 5;
  state.world_frame_known = true;
  state.world_T_odom = Eigen::Translation3d(1.5, -2.25, 0.0) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
  const FrameRecord frame = frame_of(42, 5, 5);

  BeliefDb db = open_ok(":memory:");
  ASSERT_TRUE(db.commit(beliefs, {}, state, frame)) << "commit failed";
  auto loaded = db.load();
  ASSERT_TRUE(loaded) << loaded.error().message;
  EXPECT_EQ(loaded->robot, "r1");
  ASSERT_EQ(loaded->beliefs.size(), beliefs.size());
  for (std::size_t i = 0; i < beliefs.size(); ++i) expect_same(loaded->beliefs[i], beliefs[i]);
  expect_same_state(loaded->state, state);
  ASSERT_TRUE(loaded->last_frame.has_value());
  EXPECT_EQ(*loaded->last_frame, frame);
}

TEST_F(BeliefDbTest, NewStoreIsEmpty) {
  BeliefDb db = open_ok(file());
  auto loaded = db.load();
  ASSERT_TRUE(loaded) << loaded.error().message;
  EXPECT_TRUE(loaded->beliefs.empty());
  EXPECT_FALSE(loaded->last_frame.has_value());
  expect_same_state(loaded->state, StoreState{});
  EXPECT_EQ(db.path(), file());
  EXPECT_EQ(db.robot_id(), "r1");
}

TEST_F(BeliefDbTest, UpsertReplacesAndLoadIsOrderedById) {
  BeliefDb db = open_ok(":memory:");
  ASSERT_TRUE(db.commit({plane(30, 1), plane(20, 1), plane(25, 1)}, {}, state_at(1, 31), frame_of(1)));
  Belief changed = plane(20, 2);
  changed.first_seq = 1;
  changed.revision = 2;
  changed.observations = 2;
  {
    PlaneValue v = changed.as<PlaneValue>();
    v.offset_m = 9.5;
    changed.set(v);
  }
  changed.children = {25, 30};
  ASSERT_TRUE(db.commit({changed}, {30}, state_at(2, 31), frame_of(2)));
  auto loaded = db.load();
  ASSERT_TRUE(loaded) << loaded.error().message;
  ASSERT_EQ(loaded->beliefs.size(), 2u);
  expect_same(loaded->beliefs[0], changed);
  expect_same(loaded->beliefs[1], plane(25, 1));
}

// ---- reopening ------------------------------------------------------------------

TEST_F(BeliefDbTest, ReopenResumesEveryCommittedBelief) {
  std::map<BeliefId, Belief> want;
  StoreState state;
  {
    BeliefDb db = open_ok(file());
    for (std::uint64_t seq = 1; seq <= 5; ++seq) {
      std::vector<Belief> up;
      for (BeliefId k = 0; k < 4; ++k) up.push_back(plane(static_cast<BeliefId>(seq * 10 + k), seq));
      Belief pose = plane(1, seq);
      pose.revision = static_cast<std::uint32_t>(seq);
      up.push_back(pose);
      std::vector<BeliefId> removed;
      if (seq > 1) removed.push_back(static_cast<BeliefId>((seq - 1) * 10));  // drop one of the last frame's
      for (const auto& b : up) want[b.id] = b;
      for (const BeliefId id : removed) want.erase(id);
      state = state_at(seq, static_cast<BeliefId>(seq * 10 + 4));
      state.world_frame_known = seq >= 3;
      state.world_T_odom.translation() = Eigen::Vector3d(0.1 * static_cast<double>(seq), 0, 0);
      ASSERT_TRUE(db.commit(up, removed, state, frame_of(seq, 4, static_cast<std::uint32_t>(want.size()))));
    }
  }  // closed
  BeliefDb db = open_ok(file());
  auto loaded = db.load();
  ASSERT_TRUE(loaded) << loaded.error().message;
  ASSERT_EQ(loaded->beliefs.size(), want.size());
  std::size_t i = 0;
  for (const auto& [id, b] : want) expect_same(loaded->beliefs[i++], b);
  expect_same_state(loaded->state, state);
  ASSERT_TRUE(loaded->last_frame);
  EXPECT_EQ(*loaded->last_frame, frame_of(5, 4, static_cast<std::uint32_t>(want.size())));
  auto log = db.frames();
  ASSERT_TRUE(log) << log.error().message;
  ASSERT_EQ(log->size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ((*log)[k].seq, k + 1);
  auto tail = db.frames(4);
  ASSERT_TRUE(tail);
  EXPECT_EQ(tail->size(), 2u);
  EXPECT_TRUE(db.commit({plane(99, 6)}, {}, state_at(6, 100), frame_of(6)));
  EXPECT_EQ(*db.integrity_check(), "ok");
}

TEST_F(BeliefDbTest, MovedStoreKeepsWorkingAndMovedFromOneRefuses) {
  BeliefDb a = open_ok(file());
  BeliefDb b = std::move(a);
  EXPECT_TRUE(b.commit({plane(13, 1)}, {}, state_at(1, 14), frame_of(1)));
  auto from_a = a.load();  // NOLINT(bugprone-use-after-move): the point of the test
  ASSERT_FALSE(from_a);
  EXPECT_EQ(from_a.error().code, ErrorCode::Internal);
  BeliefDb c = open_ok(":memory:", "r1");
  c = std::move(b);
  auto loaded = c.load();
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->beliefs.size(), 1u);
}

TEST_F(BeliefDbTest, PowerLossDurabilityCommitsToo) {
  {
    BeliefDb db = open_ok(file(), "r1", DbOptions{Durability::PowerLoss, true});
    ASSERT_TRUE(db.commit({plane(13, 1)}, {}, state_at(1, 14), frame_of(1)));
  }
  BeliefDb db = open_ok(file());
  EXPECT_EQ(db.load()->beliefs.size(), 1u);
}

TEST_F(BeliefDbTest, CheckpointEmptiesTheWal) {
  DbOptions manual;
  manual.autocheckpoint_pages = 0;
  BeliefDb db = open_ok(file(), "r1", manual);
  for (std::uint64_t seq = 1; seq <= 20; ++seq) ASSERT_TRUE(db.commit({plane(13, seq)}, {}, state_at(seq, 14), frame_of(seq)));
  EXPECT_GT(fs::file_size(file() + "-wal"), 0u);
  ASSERT_TRUE(db.checkpoint());
  EXPECT_EQ(fs::file_size(file() + "-wal"), 0u);
  EXPECT_EQ(db.load()->last_frame->seq, 20u);
}

TEST_F(BeliefDbTest, SecondConnectionReadsCommittedFrames) {
  BeliefDb writer = open_ok(file());
  BeliefDb reader = open_ok(file());
  ASSERT_TRUE(writer.commit({plane(13, 1), plane(14, 1)}, {}, state_at(1, 15), frame_of(1)));
  auto seen = reader.load();
  ASSERT_TRUE(seen) << seen.error().message;
  EXPECT_EQ(seen->beliefs.size(), 2u);
}

// ---- rollback ---------------------------------------------------------------------

TEST_F(BeliefDbTest, FailedCommitRollsBackEverything) {
  BeliefDb db = open_ok(file());
  std::vector<Belief> first;
  for (BeliefId id = 1; id <= 5; ++id) first.push_back(plane(id, 1));
  const StoreState s1 = state_at(1, 6);
  ASSERT_TRUE(db.commit(first, {}, s1, frame_of(1, 5, 5)));
  auto before = db.load();
  ASSERT_TRUE(before);

  // Frame 2 removes belief 2, changes 1, adds 6 — then a belief whose type
  // violates the table's CHECK constraint fails the transaction at its end.
  Belief changed = plane(1, 2);
  {
    PlaneValue v = changed.as<PlaneValue>();
    v.offset_m = -7.0;
    changed.set(v);
  }
  Belief bad = plane(8, 2);
  bad.type = static_cast<BeliefType>(200);
  StoreState s2 = state_at(2, 9);
  s2.world_frame_known = true;
  auto failed = db.commit({changed, plane(6, 2), bad}, {2}, s2, frame_of(2, 2, 5));
  ASSERT_FALSE(failed);
  EXPECT_EQ(failed.error().code, ErrorCode::Invalid);
  EXPECT_NE(failed.error().message.find("belief 8"), std::string::npos) << failed.error().message;
  EXPECT_NE(failed.error().message.find("rolled back"), std::string::npos) << failed.error().message;
  EXPECT_NE(failed.error().message.find("CHECK constraint failed"), std::string::npos) << failed.error().message;
  EXPECT_NE(failed.error().message.find(file()), std::string::npos) << failed.error().message;

  auto after = db.load();
  ASSERT_TRUE(after) << after.error().message;
  ASSERT_EQ(after->beliefs.size(), before->beliefs.size());
  for (std::size_t i = 0; i < before->beliefs.size(); ++i) expect_same(after->beliefs[i], before->beliefs[i]);
  expect_same_state(after->state, s1);
  EXPECT_EQ(*after->last_frame, frame_of(1, 5, 5));
  EXPECT_EQ(db.frames()->size(), 1u);

  // Id 0 ("none") is refused the same way; the store still takes good frames.
  Belief none = plane(0, 2);
  EXPECT_FALSE(db.commit({plane(6, 2), none}, {}, s2, frame_of(2)));
  EXPECT_EQ(db.load()->beliefs.size(), 5u);
  ASSERT_TRUE(db.commit({changed, plane(6, 2)}, {2}, s2, frame_of(2, 1, 5)));
  EXPECT_EQ(db.load()->beliefs.size(), 5u);
  EXPECT_EQ(db.frames()->size(), 2u);
  EXPECT_EQ(*db.integrity_check(), "ok");
}

TEST_F(BeliefDbTest, UpsertAndRemoveOfOneIdIsRefused) {
  BeliefDb db = open_ok(":memory:");
  ASSERT_TRUE(db.commit({plane(13, 1)}, {}, state_at(1, 14), frame_of(1)));
  auto both = db.commit({plane(13, 2)}, {13}, state_at(2, 14), frame_of(2));
  ASSERT_FALSE(both);
  EXPECT_NE(both.error().message.find("both upserted and removed"), std::string::npos) << both.error().message;
  EXPECT_EQ(db.load()->last_frame->seq, 1u);
  EXPECT_TRUE(db.commit({}, {555}, state_at(2, 14), frame_of(2)));  // removing an unknown id is fine
}

// ---- foreign files ------------------------------------------------------------------

TEST_F(BeliefDbTest, RefusesAStoreOfAnotherRobot) {
  { BeliefDb db = open_ok(file(), "symmbot_1"); }
  auto other = BeliefDb::open(file(), "symmbot_2");
  ASSERT_FALSE(other);
  EXPECT_EQ(other.error().code, ErrorCode::Invalid);
  EXPECT_NE(other.error().message.find("belongs to robot 'symmbot_1', not to robot 'symmbot_2'"), std::string::npos)
      << other.error().message;
  EXPECT_NE(other.error().message.find(file()), std::string::npos);
  EXPECT_FALSE(BeliefDb::open(file(), ""));
}

// ---- schema versions and provenance (fleet sharing, §5.5) -----------------------------

TEST_F(BeliefDbTest, ProvenanceOfAnAdoptedBeliefRoundTrips) {
  BeliefDb db = open_ok(file());
  Belief adopted = plane(13, 1);
  adopted.source_robot = "bob";
  adopted.provenance.source_id = 42;
  adopted.provenance.source_revision = 7;
  adopted.provenance.transform = {0, -1, 0, 1, 1, 0, 0, 2, 0, 0, 1, 0, 0, 0, 0, 1};
  adopted.provenance.transform_sigma_m = 0.05;
  adopted.provenance.transform_sigma_rad = 0.01;
  const Belief own = plane(14, 1);
  const std::vector<AdoptedRecord> ledger{{"bob", 42, 7, 13}, {"bob", 43, 2, 14}};
  ASSERT_TRUE(db.commit_adoption({adopted, own}, {}, state_at(1, 15), ledger, frame_of(1)));
  auto loaded = db.load();
  ASSERT_TRUE(loaded) << loaded.error().message;
  ASSERT_EQ(loaded->beliefs.size(), 2u);
  EXPECT_EQ(loaded->beliefs[0], adopted);
  EXPECT_EQ(loaded->beliefs[1], own);
  EXPECT_EQ(loaded->beliefs[1].provenance, Provenance{});
  EXPECT_EQ(loaded->adopted, ledger);
  // A newer revision of the same source belief replaces its ledger entry.
  ASSERT_TRUE(db.commit_adoption({}, {}, state_at(2, 15), {{"bob", 42, 9, 13}}, frame_of(2)));
  EXPECT_EQ(db.load()->adopted, (std::vector<AdoptedRecord>{{"bob", 42, 9, 13}, {"bob", 43, 2, 14}}));
  // A transform that is neither empty nor 4x4 is refused, and nothing of the commit stays.
  Belief bad = plane(15, 3);
  bad.provenance.transform = {1, 2, 3};
  auto refused = db.commit_adoption({plane(16, 3), bad}, {}, state_at(3, 17), {}, frame_of(3));
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("belief 15: provenance.transform has 3 numbers"), std::string::npos) << refused.error().message;
  EXPECT_EQ(db.load()->beliefs.size(), 2u);
  EXPECT_EQ(db.load()->last_frame->seq, 2u);
}

// A file written by schema 1 (before provenance), byte for byte as that
// version created it: opened, migrated to 2, read, and written again.
TEST_F(BeliefDbTest, MigratesASchemaVersion1Store) {
  raw_sql(file(), R"sql(
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE state(
  one INTEGER PRIMARY KEY CHECK(one = 1),
  next_id INTEGER NOT NULL CHECK(next_id BETWEEN 0 AND 4294967295),
  has_last_seq INTEGER NOT NULL CHECK(has_last_seq IN (0, 1)),
  last_seq INTEGER NOT NULL,
  world_frame_known INTEGER NOT NULL CHECK(world_frame_known IN (0, 1)),
  world_T_odom BLOB NOT NULL CHECK(length(world_T_odom) = 128));
CREATE TABLE beliefs(
  id INTEGER PRIMARY KEY CHECK(id BETWEEN 1 AND 4294967295),
  robot TEXT NOT NULL,
  type INTEGER NOT NULL CHECK(type BETWEEN 0 AND 11),
  name TEXT NOT NULL,
  value BLOB NOT NULL CHECK(length(value) % 8 = 0),
  uncertainty BLOB NOT NULL CHECK(length(uncertainty) % 8 = 0),
  parent INTEGER NOT NULL CHECK(parent BETWEEN 0 AND 4294967295),
  children BLOB NOT NULL CHECK(length(children) % 4 = 0),
  wp TEXT NOT NULL,
  source_robot TEXT NOT NULL,
  revision INTEGER NOT NULL CHECK(revision BETWEEN 0 AND 4294967295),
  observations INTEGER NOT NULL CHECK(observations BETWEEN 0 AND 4294967295),
  frame INTEGER NOT NULL CHECK(frame IN (0, 1)),
  first_seq INTEGER NOT NULL,
  last_seq INTEGER NOT NULL,
  image BLOB NOT NULL);
CREATE TABLE frames(
  n INTEGER PRIMARY KEY,
  seq INTEGER NOT NULL,
  wps_in INTEGER NOT NULL,
  added INTEGER NOT NULL,
  merged INTEGER NOT NULL,
  removed INTEGER NOT NULL,
  belief_count INTEGER NOT NULL,
  committed_at INTEGER NOT NULL);
CREATE INDEX frames_seq ON frames(seq);
PRAGMA application_id = 1464877890;
PRAGMA user_version = 1;
INSERT INTO meta(key, value) VALUES('format', 'wpca-beliefs'), ('robot', 'r1'), ('created_by', 'wpca belief_db schema 1');
INSERT INTO state VALUES(1, 14, 1, 7, 1, zeroblob(128));
INSERT INTO beliefs VALUES(13, 'r1', 5, 'wall', zeroblob(64), zeroblob(16), 0, x'', 'e wr R2', 'r1', 3, 2, 1, 5, 7, x'');
INSERT INTO frames(seq, wps_in, added, merged, removed, belief_count, committed_at) VALUES(7, 4, 1, 0, 0, 1, 1700000000000);
)sql");
  {
    BeliefDb db = open_ok(file());
    auto loaded = db.load();
    ASSERT_TRUE(loaded) << loaded.error().message;
    ASSERT_EQ(loaded->beliefs.size(), 1u);
    const Belief& b = loaded->beliefs[0];
    EXPECT_EQ(b.id, 13u);
    EXPECT_EQ(b.name, "wall");
    EXPECT_EQ(b.type, BeliefType::Plane);
    EXPECT_EQ(b.flat_value(), std::vector<double>(8, 0.0));
    EXPECT_EQ(b.revision, 3u);
    EXPECT_EQ(b.last_seq, 7u);
    EXPECT_EQ(b.provenance, Provenance{});  // the defaults: observed by the robot itself
    EXPECT_TRUE(loaded->adopted.empty());
    EXPECT_EQ(loaded->state.next_id, 14u);
    ASSERT_TRUE(loaded->last_frame);
    EXPECT_EQ(loaded->last_frame->seq, 7u);
    EXPECT_EQ(*db.integrity_check(), "ok");
    Belief adopted = plane(14, 8);
    adopted.provenance.source_id = 5;
    adopted.provenance.source_revision = 1;
    ASSERT_TRUE(db.commit_adoption({adopted}, {}, state_at(8, 15), {{"bob", 5, 1, 14}}, frame_of(8)));
  }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(file().c_str(), &raw), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(raw, "PRAGMA user_version", -1, &s, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(s, 0), BeliefDb::kSchemaVersion);
  EXPECT_EQ(BeliefDb::kSchemaVersion, 7);  // 7: the floor map (issue 23)
  sqlite3_finalize(s);
  sqlite3_close(raw);
  BeliefDb again = open_ok(file());
  auto loaded = again.load();
  ASSERT_TRUE(loaded);
  ASSERT_EQ(loaded->beliefs.size(), 2u);
  EXPECT_EQ(loaded->beliefs[1].provenance.source_id, 5u);
  EXPECT_EQ(loaded->adopted, (std::vector<AdoptedRecord>{{"bob", 5, 1, 14}}));
}

Belief cylinder(BeliefId id, std::uint64_t seq) {
  Belief b;
  b.id = id;
  b.type = BeliefType::Cylinder;
  b.set(CylinderValue{{3.0, 2.5, 1.0}, {0.0, 0.0, 1.0}, 0.3, 2.0, 4000});  // axis_point, axis, radius_m, length_m, support
  b.set_sigma(CylinderSigma{0.004, 0.002});
  b.wp = "e{at:(3, 2.5, 1) m} wr O{radius:0.3 m, axis:(0, 0, 1)} wr R{dir:(0, 0, 1), range:[-1, 1 m]}";
  b.source_robot = "r1";
  b.revision = 2;
  b.observations = 2;
  b.first_seq = 1;
  b.last_seq = seq;
  return b;
}

TEST_F(BeliefDbTest, ACylinderBeliefSurvivesClosingAndReopening) {
  const Belief pillar = cylinder(13, 4);
  {
    BeliefDb db = open_ok(file());
    ASSERT_TRUE(db.commit({pillar, plane(14, 4)}, {}, state_at(4, 15), frame_of(4)));
  }
  BeliefDb db = open_ok(file());
  auto loaded = db.load();
  ASSERT_TRUE(loaded) << loaded.error().message;
  ASSERT_EQ(loaded->beliefs.size(), 2u);
  EXPECT_EQ(loaded->beliefs[0], pillar);
  EXPECT_EQ(loaded->beliefs[0].type, BeliefType::Cylinder);
  std::ostringstream json;
  ASSERT_TRUE(BeliefDb::export_json(*loaded, json));
  EXPECT_NE(json.str().find("\"BELIEF_CYLINDER\""), std::string::npos) << json.str();
}

// A file written by schema 2 (before CYLINDER: its type CHECK stops at 11),
// as that version created it: opened, migrated to 3 (the beliefs table
// rebuilt, every row and the ledger kept), and then it takes a cylinder.
TEST_F(BeliefDbTest, MigratesASchemaVersion2StoreSoThatItTakesCylinders) {
  raw_sql(file(), R"sql(
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE state(
  one INTEGER PRIMARY KEY CHECK(one = 1),
  next_id INTEGER NOT NULL CHECK(next_id BETWEEN 0 AND 4294967295),
  has_last_seq INTEGER NOT NULL CHECK(has_last_seq IN (0, 1)),
  last_seq INTEGER NOT NULL,
  world_frame_known INTEGER NOT NULL CHECK(world_frame_known IN (0, 1)),
  world_T_odom BLOB NOT NULL CHECK(length(world_T_odom) = 128));
CREATE TABLE beliefs(
  id INTEGER PRIMARY KEY CHECK(id BETWEEN 1 AND 4294967295),
  robot TEXT NOT NULL,
  type INTEGER NOT NULL CHECK(type BETWEEN 0 AND 11),
  name TEXT NOT NULL,
  value BLOB NOT NULL CHECK(length(value) % 8 = 0),
  uncertainty BLOB NOT NULL CHECK(length(uncertainty) % 8 = 0),
  parent INTEGER NOT NULL CHECK(parent BETWEEN 0 AND 4294967295),
  children BLOB NOT NULL CHECK(length(children) % 4 = 0),
  wp TEXT NOT NULL,
  source_robot TEXT NOT NULL,
  revision INTEGER NOT NULL CHECK(revision BETWEEN 0 AND 4294967295),
  observations INTEGER NOT NULL CHECK(observations BETWEEN 0 AND 4294967295),
  frame INTEGER NOT NULL CHECK(frame IN (0, 1)),
  first_seq INTEGER NOT NULL,
  last_seq INTEGER NOT NULL,
  image BLOB NOT NULL,
  source_id INTEGER NOT NULL DEFAULT 0 CHECK(source_id BETWEEN 0 AND 4294967295),
  source_revision INTEGER NOT NULL DEFAULT 0 CHECK(source_revision BETWEEN 0 AND 4294967295),
  source_transform BLOB NOT NULL DEFAULT x'' CHECK(length(source_transform) IN (0, 128)),
  transform_sigma_m REAL NOT NULL DEFAULT 0,
  transform_sigma_rad REAL NOT NULL DEFAULT 0);
CREATE TABLE adopted(
  source_robot TEXT NOT NULL,
  source_id INTEGER NOT NULL CHECK(source_id BETWEEN 1 AND 4294967295),
  source_revision INTEGER NOT NULL CHECK(source_revision BETWEEN 0 AND 4294967295),
  into_id INTEGER NOT NULL CHECK(into_id BETWEEN 0 AND 4294967295),
  PRIMARY KEY(source_robot, source_id)) WITHOUT ROWID;
CREATE TABLE frames(
  n INTEGER PRIMARY KEY,
  seq INTEGER NOT NULL,
  wps_in INTEGER NOT NULL,
  added INTEGER NOT NULL,
  merged INTEGER NOT NULL,
  removed INTEGER NOT NULL,
  belief_count INTEGER NOT NULL,
  committed_at INTEGER NOT NULL);
CREATE INDEX frames_seq ON frames(seq);
PRAGMA application_id = 1464877890;
PRAGMA user_version = 2;
INSERT INTO meta(key, value) VALUES('format', 'wpca-beliefs'), ('robot', 'r1'), ('created_by', 'wpca belief_db schema 2');
INSERT INTO state VALUES(1, 15, 1, 7, 1, zeroblob(128));
INSERT INTO beliefs VALUES(13, 'r1', 5, 'wall', zeroblob(64), zeroblob(16), 0, x'', 'e wr R2', 'r1', 3, 2, 1, 5, 7, x'', 0, 0, x'', 0, 0);
INSERT INTO beliefs VALUES(14, 'r1', 6, '', zeroblob(48), zeroblob(8), 0, x'', 'e wr R', 'bob', 1, 1, 1, 6, 6, x'', 9, 4, zeroblob(128), 0.05, 0.01);
INSERT INTO adopted VALUES('bob', 9, 4, 14);
INSERT INTO frames(seq, wps_in, added, merged, removed, belief_count, committed_at) VALUES(7, 4, 1, 0, 0, 2, 1700000000000);
)sql");
  {
    BeliefDb db = open_ok(file());
    auto loaded = db.load();
    ASSERT_TRUE(loaded) << loaded.error().message;
    ASSERT_EQ(loaded->beliefs.size(), 2u);
    EXPECT_EQ(loaded->beliefs[0].name, "wall");
    EXPECT_EQ(loaded->beliefs[0].type, BeliefType::Plane);
    EXPECT_EQ(loaded->beliefs[0].flat_value(), std::vector<double>(8, 0.0));
    EXPECT_EQ(loaded->beliefs[1].type, BeliefType::Line);
    EXPECT_EQ(loaded->beliefs[1].provenance.source_id, 9u);
    EXPECT_EQ(loaded->beliefs[1].provenance.transform, std::vector<double>(16, 0.0));
    EXPECT_EQ(loaded->beliefs[1].provenance.transform_sigma_m, 0.05);
    EXPECT_EQ(loaded->adopted, (std::vector<AdoptedRecord>{{"bob", 9, 4, 14}}));
    EXPECT_EQ(loaded->state.next_id, 15u);
    ASSERT_TRUE(loaded->last_frame);
    EXPECT_EQ(loaded->last_frame->seq, 7u);
    EXPECT_EQ(*db.integrity_check(), "ok");
    ASSERT_TRUE(db.commit({cylinder(15, 8)}, {}, state_at(8, 16), frame_of(8)));
  }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(file().c_str(), &raw), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(raw, "PRAGMA user_version", -1, &s, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(s, 0), BeliefDb::kSchemaVersion);  // 3, then on to the current version
  sqlite3_finalize(s);
  // The old table is gone; the type CHECK still refuses what is not a belief type.
  ASSERT_EQ(sqlite3_prepare_v2(raw, "SELECT count(*) FROM sqlite_schema WHERE name LIKE 'beliefs%'", -1, &s, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(s, 0), 1);
  sqlite3_finalize(s);
  EXPECT_NE(sqlite3_exec(raw, "UPDATE beliefs SET type = 13 WHERE id = 15", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(raw);
  BeliefDb again = open_ok(file());
  auto loaded = again.load();
  ASSERT_TRUE(loaded) << loaded.error().message;
  ASSERT_EQ(loaded->beliefs.size(), 3u);
  EXPECT_EQ(loaded->beliefs[2], cylinder(15, 8));
  EXPECT_EQ(loaded->adopted.size(), 1u);
}

// ---- the floor map (schema 7; issue 23 §1) ----------------------------------

// Floor cells filling [x0, x1) x [y0, y1) of the robot frame, and a wall edge.
wp::FloorScan floor_square(double x0, double y0, double x1, double y1, double cell = 0.05) {
  wp::FloorScan s;
  s.cell_m = cell;
  for (double x = x0 + cell / 2; x < x1; x += cell)
    for (double y = y0 + cell / 2; y < y1; y += cell) s.floor_xy.emplace_back(static_cast<float>(x), static_cast<float>(y));
  wp::FloorScan::Edge e;
  e.xy = Eigen::Vector2f(static_cast<float>(0.5 * (x0 + x1)), static_cast<float>(y1 + cell / 2));
  e.range_m = e.xy.norm();
  e.obstacle = true;
  s.boundary.push_back(e);
  return s;
}
Eigen::Isometry3d floor_pose(double x, double y, double yaw_rad) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(x, y, 0);
  return t;
}
// A map of three scans at three poses: free floor and a few wall cells.
wpca::mapping::FloorMap three_scans() {
  wpca::mapping::FloorMap map(0.05);
  EXPECT_TRUE(map.integrate(floor_pose(1.0, 1.0, 0.0), floor_square(-0.5, 0.2, 0.5, 1.5)));
  EXPECT_TRUE(map.integrate(floor_pose(1.5, 2.0, 0.4), floor_square(-0.6, 0.2, 0.6, 2.0)));
  EXPECT_TRUE(map.integrate(floor_pose(3.0, 1.0, -1.2), floor_square(-0.4, 0.3, 0.4, 1.0)));
  EXPECT_GT(map.count(wpca::mapping::Occupancy::Free), 500u);
  EXPECT_GT(map.count(wpca::mapping::Occupancy::Occupied), 0u);
  return map;
}
// Every cell's log-odds over the union of both maps' bounds, compared one by one.
void expect_same_cells(const wpca::mapping::FloorMap& got, const wpca::mapping::FloorMap& want) {
  EXPECT_EQ(got.cell_m(), want.cell_m());
  Eigen::AlignedBox2d box = want.bounds();
  box.extend(got.bounds());
  ASSERT_FALSE(box.isEmpty());
  std::size_t cells = 0;
  for (double x = box.min().x() + want.cell_m() / 2; x < box.max().x(); x += want.cell_m())
    for (double y = box.min().y() + want.cell_m() / 2; y < box.max().y(); y += want.cell_m()) {
      ASSERT_EQ(got.log_odds({x, y}), want.log_odds({x, y})) << "cell at (" << x << ", " << y << ")";
      ++cells;
    }
  EXPECT_GT(cells, 1000u);
  for (const auto o : {wpca::mapping::Occupancy::Free, wpca::mapping::Occupancy::Occupied, wpca::mapping::Occupancy::Unknown})
    EXPECT_EQ(got.count(o), want.count(o)) << wpca::mapping::occupancy_name(o);
}

TEST_F(BeliefDbTest, TheFloorMapSurvivesClosingAndReopening) {
  const wpca::mapping::FloorMap map = three_scans();
  StoreState s = state_at(3, 6);
  s.world_frame_known = true;
  s.floor_map = map;
  {
    BeliefDb db = open_ok(file());
    std::vector<Belief> beliefs;
    for (BeliefId id = 1; id <= 5; ++id) beliefs.push_back(plane(id, 3));
    ASSERT_TRUE(db.commit(beliefs, {}, s, frame_of(3, 5, 5)));
  }
  BeliefDb db = open_ok(file());
  auto loaded = db.load();
  ASSERT_TRUE(loaded) << loaded.error().message;
  EXPECT_FALSE(loaded->floor_map_error);
  EXPECT_EQ(loaded->beliefs.size(), 5u);
  expect_same_cells(loaded->state.floor_map, map);
  EXPECT_TRUE(loaded->state.floor_map == map);
  EXPECT_EQ(loaded->state, s);

  // A frame that leaves the map as it was keeps it; one that grows it saves the growth.
  StoreState unchanged = s;
  unchanged.last_seq = 5;
  ASSERT_TRUE(db.commit({plane(2, 5)}, {}, unchanged, frame_of(5)));
  expect_same_cells(db.load()->state.floor_map, map);
  StoreState grown = unchanged;
  grown.last_seq = 6;
  ASSERT_TRUE(grown.floor_map.integrate(floor_pose(4.0, 3.0, 2.0), floor_square(-0.5, 0.2, 0.5, 1.0)));
  ASSERT_NE(grown.floor_map.count(wpca::mapping::Occupancy::Free), map.count(wpca::mapping::Occupancy::Free));
  ASSERT_TRUE(db.commit({plane(3, 6)}, {}, grown, frame_of(6)));
  {
    BeliefDb other = open_ok(file());  // another connection reads what is on disk
    expect_same_cells(other.load()->state.floor_map, grown.floor_map);
  }

  // A rolled-back map is not on disk, and the next commit that has it writes it.
  StoreState wider = grown;
  wider.last_seq = 7;
  ASSERT_TRUE(wider.floor_map.integrate(floor_pose(0.5, 3.0, 1.0), floor_square(-0.5, 0.2, 0.5, 1.0)));
  auto failed = db.commit_adoption({plane(4, 7)}, {}, wider, {AdoptedRecord{"", 0, 0, 4}}, frame_of(7));  // no source: refused after the map is written
  ASSERT_FALSE(failed);
  expect_same_cells(db.load()->state.floor_map, grown.floor_map);
  ASSERT_TRUE(db.commit({plane(4, 7)}, {}, wider, frame_of(7)));
  BeliefDb reopened = open_ok(file());
  expect_same_cells(reopened.load()->state.floor_map, wider.floor_map);
}

TEST_F(BeliefDbTest, MigratesASchemaVersion6StoreKeepingEveryBelief) {
  // A store of schema 6, as this release's code path writes it less what 7
  // added (the floor_map table): beliefs, an adoption, the localization state.
  std::vector<Belief> beliefs;
  for (BeliefId id = 1; id <= 12; ++id) beliefs.push_back(plane(id, 2));
  beliefs.push_back(cylinder(13, 2));
  StoreState s = state_at(2, 14);
  s.world_frame_known = true;
  s.odom_covariance = Eigen::Vector3d(0.01, 0.02, 0.003).asDiagonal();
  s.unmatched_frames = 2;
  s.unmatched_since_seq = 1;
  {
    BeliefDb db = open_ok(file());
    ASSERT_TRUE(db.commit_adoption(beliefs, {}, s, {{"bob", 7, 2, 13}}, frame_of(2, 13, 13)));
  }
  raw_sql(file(), "DROP TABLE floor_map; PRAGMA user_version = 6;");
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(file().c_str(), &raw), SQLITE_OK);
    sqlite3_stmt* q = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(raw, "SELECT count(*) FROM sqlite_schema WHERE name = 'floor_map'", -1, &q, nullptr), SQLITE_OK);
    ASSERT_EQ(sqlite3_step(q), SQLITE_ROW);
    EXPECT_EQ(sqlite3_column_int(q, 0), 0) << "the fixture is a schema-6 file";
    sqlite3_finalize(q);
    sqlite3_close(raw);
  }
  {
    BeliefDb db = open_ok(file());
    auto loaded = db.load();
    ASSERT_TRUE(loaded) << loaded.error().message;
    EXPECT_FALSE(loaded->floor_map_error);
    ASSERT_EQ(loaded->beliefs.size(), beliefs.size());
    for (std::size_t i = 0; i < beliefs.size(); ++i) expect_same(loaded->beliefs[i], beliefs[i]);
    EXPECT_EQ(loaded->state, s);  // the localization too; the floor map empty, as it never was saved
    EXPECT_EQ(loaded->state.floor_map.count(wpca::mapping::Occupancy::Free), 0u);
    EXPECT_EQ(loaded->adopted, (std::vector<AdoptedRecord>{{"bob", 7, 2, 13}}));
    EXPECT_EQ(*db.integrity_check(), "ok");
    // The migrated store keeps a floor map from now on.
    StoreState mapped = loaded->state;
    mapped.last_seq = 3;
    mapped.floor_map = three_scans();
    ASSERT_TRUE(db.commit({}, {}, mapped, frame_of(3)));
  }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(file().c_str(), &raw), SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(raw, "PRAGMA user_version", -1, &q, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(q), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(q, 0), 7);
  sqlite3_finalize(q);
  sqlite3_close(raw);
  BeliefDb again = open_ok(file());
  auto loaded = again.load();
  ASSERT_TRUE(loaded) << loaded.error().message;
  EXPECT_EQ(loaded->beliefs.size(), beliefs.size());
  expect_same_cells(loaded->state.floor_map, three_scans());
}

TEST_F(BeliefDbTest, ADamagedFloorMapIsNamedAndTheBeliefsStillLoad) {
  StoreState s = state_at(3, 6);
  s.floor_map = three_scans();
  std::vector<Belief> beliefs;
  for (BeliefId id = 1; id <= 5; ++id) beliefs.push_back(plane(id, 3));
  { ASSERT_TRUE(open_ok(file()).commit(beliefs, {}, s, frame_of(3, 5, 5))); }
  const auto hex_of = [](const std::vector<std::uint8_t>& bytes) {
    std::string hex;
    for (const auto b : bytes) {
      char two[3];
      std::snprintf(two, sizeof two, "%02x", static_cast<unsigned>(b));
      hex += two;
    }
    return hex;
  };
  const std::string good = hex_of(s.floor_map.serialise());
  // Each case damages the sound blob.
  const auto damaged = [&](const std::string& sql, const std::string& words) {
    raw_sql(file(), "UPDATE floor_map SET map = x'" + good + "'; " + sql);
    BeliefDb db = open_ok(file());  // the file itself is sound: it opens
    auto loaded = db.load();
    ASSERT_TRUE(loaded) << loaded.error().message;
    ASSERT_TRUE(loaded->floor_map_error) << "after " << sql;
    const std::string& m = loaded->floor_map_error->message;
    EXPECT_EQ(loaded->floor_map_error->code, ErrorCode::Parse);
    EXPECT_NE(m.find(file()), std::string::npos) << m;
    EXPECT_NE(m.find("damaged floor map"), std::string::npos) << m;
    EXPECT_NE(m.find(words), std::string::npos) << m;
    // Everything else is there; the map is empty.
    ASSERT_EQ(loaded->beliefs.size(), beliefs.size());
    for (std::size_t i = 0; i < beliefs.size(); ++i) expect_same(loaded->beliefs[i], beliefs[i]);
    expect_same_state(loaded->state, s);
    EXPECT_EQ(loaded->state.floor_map.count(wpca::mapping::Occupancy::Free), 0u);
  };
  damaged("UPDATE floor_map SET map = substr(map, 1, length(map) - 3);", "truncated");
  damaged("UPDATE floor_map SET map = x'00';", "fewer than");
  damaged("UPDATE floor_map SET map = CAST('WPFX' AS BLOB) || substr(map, 5);", "WPFM");
  // One byte of a cell changed: the checksum says so.
  {
    auto bytes = s.floor_map.serialise();
    bytes[bytes.size() / 2] ^= 0x10;
    damaged("UPDATE floor_map SET map = x'" + hex_of(bytes) + "';", "checksum");
  }
  // The next commit writes a sound map over the damaged one.
  {
    BeliefDb db = open_ok(file());
    auto loaded = db.load();
    ASSERT_TRUE(loaded);
    ASSERT_TRUE(loaded->floor_map_error);
    StoreState next = loaded->state;
    next.last_seq = 4;
    next.floor_map = three_scans();
    ASSERT_TRUE(db.commit({}, {}, next, frame_of(4)));
  }
  BeliefDb db = open_ok(file());
  auto loaded = db.load();
  ASSERT_TRUE(loaded);
  EXPECT_FALSE(loaded->floor_map_error);
  expect_same_cells(loaded->state.floor_map, three_scans());
}

TEST_F(BeliefDbTest, OpenExistingReadsTheFilesRobotAndNeverCreatesAFile) {
  { BeliefDb db = open_ok(file(), "symmbot_7"); }
  auto existing = BeliefDb::open_existing(file());
  ASSERT_TRUE(existing) << existing.error().message;
  EXPECT_EQ(existing->robot_id(), "symmbot_7");
  auto missing = BeliefDb::open_existing(file("nope.db"));
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("nope.db"), std::string::npos) << missing.error().message;
  EXPECT_FALSE(fs::exists(file("nope.db")));
}

TEST_F(BeliefDbTest, RefusesANewerSchemaVersion) {
  { BeliefDb db = open_ok(file()); }
  raw_sql(file(), "PRAGMA user_version = 8;");
  auto newer = BeliefDb::open(file(), "r1");
  ASSERT_FALSE(newer);
  EXPECT_EQ(newer.error().code, ErrorCode::Unsupported);
  EXPECT_NE(newer.error().message.find("schema version 8, newer than this build's 7"), std::string::npos) << newer.error().message;
}

TEST_F(BeliefDbTest, RefusesAnotherSqliteDatabase) {
  raw_sql(file("other.db"), "CREATE TABLE notes(text TEXT); INSERT INTO notes VALUES('hello');");
  const std::string bytes = read_bytes(file("other.db"));
  auto other = BeliefDb::open(file("other.db"), "r1");
  ASSERT_FALSE(other);
  EXPECT_EQ(other.error().code, ErrorCode::Invalid);
  EXPECT_NE(other.error().message.find("not a WPCA belief store"), std::string::npos) << other.error().message;
  EXPECT_EQ(read_bytes(file("other.db")), bytes) << "a refused file must not be changed";
  EXPECT_FALSE(fs::exists(file("other.db-wal")));
}

TEST_F(BeliefDbTest, RefusesGarbageAndTextFiles) {
  std::mt19937 rng(20161213);
  std::string garbage(8192, '\0');
  for (char& c : garbage) c = static_cast<char>(rng());
  const std::pair<const char*, std::string> files[] = {
      {"random.db", garbage},
      {"text.db", "this is not a database, it is a plan file\nbelief x : FACT = 1;\n"},
      {"header_only.db", std::string("SQLite format 3\0", 16) + std::string(84, '\xff')},
  };
  for (const auto& [name, content] : files) {
    {
      std::ofstream out(file(name), std::ios::binary);
      out << content;
    }
    auto db = BeliefDb::open(file(name), "r1");
    ASSERT_FALSE(db) << name;
    EXPECT_EQ(db.error().code, ErrorCode::Parse) << name << ": " << db.error().message;
    EXPECT_NE(db.error().message.find(file(name)), std::string::npos) << db.error().message;
    EXPECT_NE(db.error().message.find("not an SQLite database"), std::string::npos) << db.error().message;
    EXPECT_EQ(read_bytes(file(name)), content) << name << " was changed";
  }
}

TEST_F(BeliefDbTest, RefusesATruncatedStore) {
  {
    BeliefDb db = open_ok(file());
    std::vector<Belief> many;
    for (BeliefId id = 1; id <= 2000; ++id) many.push_back(plane(id, 1));
    ASSERT_TRUE(db.commit(many, {}, state_at(1, 2001), frame_of(1)));
  }
  const auto size = fs::file_size(file());
  ASSERT_GT(size, 100'000u);
  for (const std::uintmax_t keep : {size / 2, size - 4096, std::uintmax_t{8192}, std::uintmax_t{60}}) {
    fs::copy_file(file(), file("cut.db"), fs::copy_options::overwrite_existing);
    fs::resize_file(file("cut.db"), keep);
    auto db = BeliefDb::open(file("cut.db"), "r1");
    ASSERT_FALSE(db) << "kept " << keep << " of " << size << " bytes";
    EXPECT_EQ(db.error().code, ErrorCode::Parse) << db.error().message;
    EXPECT_NE(db.error().message.find("cut.db"), std::string::npos) << db.error().message;
    EXPECT_TRUE(db.error().message.find("damaged") != std::string::npos ||
                db.error().message.find("not an SQLite database") != std::string::npos)
        << db.error().message;
  }
}

TEST_F(BeliefDbTest, ReportsAnUnopenablePath) {
  auto db = BeliefDb::open((dir_ / "no" / "such" / "folder" / "b.db").string(), "r1");
  ASSERT_FALSE(db);
  EXPECT_EQ(db.error().code, ErrorCode::Io);
  EXPECT_NE(db.error().message.find("cannot open"), std::string::npos) << db.error().message;
  auto folder = BeliefDb::open(dir_.string(), "r1");
  EXPECT_FALSE(folder);
}

// ---- crash safety -------------------------------------------------------------------

// Frame f: beliefs 1..10 updated (last_seq f, revision f), belief 50 (a 64 KiB
// image) rewritten, ten new beliefs 100 + 10 f ... 109 + 10 f.
void commit_crash_frame(BeliefDb& db, std::uint64_t f, std::vector<std::uint8_t>& pixels) {
  std::vector<Belief> up;
  for (BeliefId id = 1; id <= 10; ++id) {
    Belief b = plane(id, f);
    b.first_seq = 1;
    b.revision = static_cast<std::uint32_t>(f);
    up.push_back(b);
  }
  Belief img;
  img.id = 50;
  img.type = BeliefType::Image2;
  img.set(Image2Value{.width = 128, .height = 170, .camera = std::nullopt});
  pixels.assign(128 * 170 * 3, static_cast<std::uint8_t>(f));
  img.image = pixels;
  img.last_seq = f;
  up.push_back(std::move(img));
  for (BeliefId k = 0; k < 10; ++k) up.push_back(plane(static_cast<BeliefId>(100 + 10 * f + k), f));
  const auto next = static_cast<BeliefId>(100 + 10 * (f + 1));
  auto done = db.commit(up, {}, state_at(f, next), frame_of(f, 10, static_cast<std::uint32_t>(11 + 10 * f)));
  if (!done) {
    std::fprintf(stderr, "child: %s\n", done.error().message.c_str());
    _exit(3);
  }
}

// In a forked child: commits frames after the last one in the file, writing
// each committed seq to `fd`; never returns (killed by the parent).
[[noreturn]] void crash_child(const std::string& path, int fd) {
  auto db = BeliefDb::open(path, "r1", DbOptions{Durability::Process, false});
  if (!db) _exit(2);
  auto loaded = db->load();
  if (!loaded) _exit(2);
  std::uint64_t f = loaded->last_frame ? loaded->last_frame->seq : 0;
  std::vector<std::uint8_t> pixels;
  for (;;) {
    ++f;
    commit_crash_frame(*db, f, pixels);
    if (write(fd, &f, sizeof f) != static_cast<ssize_t>(sizeof f)) _exit(4);
  }
}

TEST_F(BeliefDbTest, SurvivesSigkillMidCommit) {
  const std::string path = file();
  std::uint64_t reported = 0;
  const std::uint64_t rounds[] = {40, 25, 60};  // frames to wait for in each round
  for (std::size_t round = 0; round < std::size(rounds); ++round) {
    int fds[2];
    ASSERT_EQ(pipe(fds), 0);
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      close(fds[0]);
      crash_child(path, fds[1]);
    }
    close(fds[1]);
    const std::uint64_t start = reported;
    std::uint64_t k = 0;
    while (k < start + rounds[round]) {
      std::uint64_t got = 0;
      const ssize_t n = read(fds[0], &got, sizeof got);
      if (n != static_cast<ssize_t>(sizeof got)) break;  // the child died
      k = got;
    }
    // Usually lands inside the commit of frame k+1 (WAL append of ~20 pages).
    if (round > 0) usleep(static_cast<useconds_t>(137 * round));
    ASSERT_EQ(kill(child, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    close(fds[0]);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the child failed before the kill, status " << status;
    ASSERT_GE(k, start + rounds[round]);
    reported = k;

    // The parent's view: sound file, every reported frame and all its beliefs.
    BeliefDb db = open_ok(path);
    auto check = db.integrity_check();
    ASSERT_TRUE(check) << check.error().message;
    EXPECT_EQ(*check, "ok");
    auto loaded = db.load();
    ASSERT_TRUE(loaded) << loaded.error().message;
    ASSERT_TRUE(loaded->last_frame);
    const std::uint64_t m = loaded->last_frame->seq;  // may be past k: committed but not yet reported
    EXPECT_GE(m, k);
    EXPECT_EQ(loaded->state.last_seq, m);
    EXPECT_EQ(loaded->state.next_id, 100 + 10 * (m + 1));
    auto log = db.frames();
    ASSERT_TRUE(log);
    ASSERT_EQ(log->size(), m);
    for (std::uint64_t f = 1; f <= m; ++f) EXPECT_EQ((*log)[f - 1].seq, f);
    ASSERT_EQ(loaded->beliefs.size(), 11 + 10 * m);
    for (const Belief& b : loaded->beliefs) {
      if (b.id <= 10) {
        EXPECT_EQ(b.last_seq, m);
        EXPECT_EQ(b.revision, m);
      } else if (b.id == 50) {
        EXPECT_EQ(b.last_seq, m);
        ASSERT_EQ(b.image.size(), 128u * 170u * 3u);
        EXPECT_EQ(b.image.front(), static_cast<std::uint8_t>(m));
        EXPECT_EQ(b.image.back(), static_cast<std::uint8_t>(m));
      } else {
        const std::uint64_t f = (b.id - 100) / 10;
        EXPECT_EQ(b.first_seq, f);
        EXPECT_GE(f, 1u);
        EXPECT_LE(f, m);
      }
    }
    reported = m;
    // A further commit works (the next round's child also continues from m).
    std::vector<std::uint8_t> pixels;
    commit_crash_frame(db, m + 1, pixels);
    reported = m + 1;
  }
}

// ---- size -----------------------------------------------------------------------

TEST_F(BeliefDbTest, HundredThousandBeliefs) {
  constexpr BeliefId kCount = 100'000;
  BeliefDb db = open_ok(file());
  for (BeliefId start = 1; start <= kCount; start += 10'000) {
    std::vector<Belief> chunk;
    for (BeliefId id = start; id < start + 10'000; ++id) chunk.push_back(plane(id, 1));
    ASSERT_TRUE(db.commit(chunk, {}, state_at(1, start + 10'000), frame_of(1)));
  }
  std::vector<Belief> frame;
  for (BeliefId k = 0; k < 20; ++k) {
    Belief b = plane(1 + k * 4999, 2);  // spread over the whole table
    b.revision = 2;
    frame.push_back(b);
  }
  ASSERT_TRUE(db.commit(frame, {kCount}, state_at(2, kCount + 1), frame_of(2)));
  auto loaded = db.load();
  ASSERT_TRUE(loaded) << loaded.error().message;
  ASSERT_EQ(loaded->beliefs.size(), kCount - 1);
  EXPECT_EQ(loaded->beliefs[5000].id, 5001u);
  EXPECT_EQ(loaded->beliefs[4999].revision, 2u);  // id 5000 = 1 + 1 * 4999
  EXPECT_EQ(loaded->beliefs.back().id, kCount - 1);
  EXPECT_EQ(*db.integrity_check(), "ok");
}

// ---- JSON -----------------------------------------------------------------------

TEST_F(BeliefDbTest, ExportsJson) {
  Belief pose;
  pose.id = 1;
  pose.type = BeliefType::Pose;
  pose.name = "Robot Pose";
  pose.set(PoseValue{Eigen::Isometry3d::Identity()});
  pose.set_flat_sigma({kInf, -kInf, std::nan("")});
  Belief image;
  image.id = 9;
  image.type = BeliefType::Image2;
  image.name = "bad utf-8 \xff\xfe";
  image.set(Image2Value{.width = 2, .height = 2, .camera = std::nullopt});
  image.image.assign(12, 200);
  image.children = {1};
  image.frame = Frame::Robot;
  BeliefDb db = open_ok(":memory:", "symmbot_1");
  StoreState s = state_at(3, 10);
  s.world_T_odom.translation() = Eigen::Vector3d(0.1, 0.2, 0.3);
  ASSERT_TRUE(db.commit({pose, image}, {}, s, frame_of(3, 2, 2)));
  auto loaded = db.load();
  ASSERT_TRUE(loaded);

  std::ostringstream out;
  ASSERT_TRUE(BeliefDb::export_json(*loaded, out, JsonOptions{2}));
  const auto j = nlohmann::json::parse(out.str());
  EXPECT_EQ(j["format"], "wpca-beliefs");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["robot"], "symmbot_1");
  ASSERT_EQ(j["beliefs"].size(), 2u);
  const auto& p = j["beliefs"][0];
  EXPECT_EQ(p["id"], 1);
  EXPECT_EQ(p["type"], "BELIEF_POSE");
  EXPECT_EQ(p["uncertainty"], nlohmann::json::parse(R"(["inf", "-inf", "nan"])"));
  EXPECT_EQ(p["value"].size(), 16u);
  EXPECT_EQ(p["frame"], "FRAME_WORLD");
  EXPECT_EQ(p["fields"]["pose"].size(), 4u);  // the same 16 numbers, named: 4 rows
  const auto& im = j["beliefs"][1];
  EXPECT_EQ(im["type"], "BELIEF_IMAGE2");
  EXPECT_EQ(im["image_bytes"], 12);
  EXPECT_EQ(im["value"], nlohmann::json::parse("[2.0, 2.0]"));
  EXPECT_EQ(im["children"], nlohmann::json::parse("[1]"));
  EXPECT_EQ(im["frame"], "FRAME_ROBOT");
  EXPECT_EQ(im["fields"], nlohmann::json::parse(R"({"width": 2.0, "height": 2.0})"));
  EXPECT_FALSE(im.contains("image"));
  EXPECT_EQ(j["state"]["next_id"], 10);
  EXPECT_EQ(j["state"]["last_seq"], 3);
  EXPECT_EQ(j["state"]["world_T_odom"][3], 0.1);
  EXPECT_EQ(j["last_frame"]["seq"], 3);

  std::ostringstream bare;
  ASSERT_TRUE(BeliefDb::export_json(*loaded, bare, JsonOptions{-1}));
  const std::string one_line = bare.str();
  EXPECT_EQ(std::count(one_line.begin(), one_line.end(), '\n'), 1);
  const auto empty = nlohmann::json::parse(one_line);
  EXPECT_TRUE(empty["state"]["world_frame_known"] == false);
  EXPECT_EQ(empty["state"]["last_seq"], 3);

  Loaded fresh;
  fresh.robot = "r";
  std::ostringstream none;
  ASSERT_TRUE(BeliefDb::export_json(fresh, none));
  const auto nj = nlohmann::json::parse(none.str());
  EXPECT_TRUE(nj["last_frame"].is_null());
  EXPECT_TRUE(nj["state"]["last_seq"].is_null());
}

}  // namespace

namespace {

// A store written by the release before typed belief values (schema 3): `wpca
// run examples/plans/find_world_frame.wp` (lab world, seed 1), its world frame
// image then cropped to 8 x 6 pixels to keep the file small (data/README.md).
// Opened, migrated to 4 (belief_types; rows untouched), and every belief read
// back bit for bit as Python's sqlite3 read the same file
// (beliefs_v3.expected, written from the file, not by this code).
TEST_F(BeliefDbTest, MigratesAStoreWrittenByTheCurrentRelease) {
  fs::copy_file(WPCA_TEST_DATA_DIR "/beliefs_v3.db", file());
  std::map<BeliefId, std::vector<std::string>> want;
  {
    std::ifstream in(WPCA_TEST_DATA_DIR "/beliefs_v3.expected");
    ASSERT_TRUE(in);
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream words(line);
      std::vector<std::string> w;
      for (std::string x; words >> x;) w.push_back(x);
      ASSERT_GE(w.size(), 13u) << line;
      want[static_cast<BeliefId>(std::stoul(w[0]))] = w;
    }
  }
  ASSERT_EQ(want.size(), 114u);
  {
    auto db = BeliefDb::open_existing(file());
    ASSERT_TRUE(db) << db.error().message;
    EXPECT_EQ(db->robot_id(), "symmbot");
    auto loaded = db->load();
    ASSERT_TRUE(loaded) << loaded.error().message;
    ASSERT_EQ(loaded->beliefs.size(), want.size());
    auto numbers = [](const std::vector<std::string>& w, std::size_t& at) {  // up to the "u"
      std::vector<double> out;
      for (; at < w.size() && w[at] != "u"; ++at) out.push_back(std::strtod(w[at].c_str(), nullptr));
      return out;
    };
    for (const Belief& b : loaded->beliefs) {
      ASSERT_TRUE(want.count(b.id)) << b.id;
      const auto& w = want[b.id];
      EXPECT_EQ(static_cast<int>(b.type), std::stoi(w[1])) << b.id;
      EXPECT_EQ(b.name, w[2] == "-" ? "" : w[2]) << b.id;
      ASSERT_EQ(w[3], "v");
      std::size_t at = 4;
      const std::vector<double> value = numbers(w, at);
      ASSERT_EQ(w[at], "u") << b.id;
      ++at;
      // The uncertainty runs up to the 8 integer columns at the end.
      const std::size_t tail = w.size() - 8;
      std::vector<double> uncertainty;
      for (; at < tail; ++at) uncertainty.push_back(std::strtod(w[at].c_str(), nullptr));
      EXPECT_TRUE(same_bits(b.flat_value(), value)) << "belief " << b.id;
      EXPECT_TRUE(same_bits(b.flat_sigma(), uncertainty)) << "belief " << b.id;
      // The typed value is the same numbers, named (belief_values.hpp).
      EXPECT_TRUE(same_bits(encode(b.typed()), b.flat_value())) << "belief " << b.id << " (" << type_name(b.type) << ")";
      EXPECT_EQ(b.parent, std::stoul(w[tail]));
      EXPECT_EQ(4 * b.children.size(), std::stoul(w[tail + 1]));  // the BLOB's bytes: uint32 ids
      EXPECT_EQ(b.revision, std::stoul(w[tail + 2]));
      EXPECT_EQ(b.observations, std::stoul(w[tail + 3]));
      EXPECT_EQ(static_cast<int>(b.frame), std::stoi(w[tail + 4]));
      EXPECT_EQ(b.first_seq, std::stoull(w[tail + 5]));
      EXPECT_EQ(b.last_seq, std::stoull(w[tail + 6]));
      EXPECT_EQ(b.image.size(), std::stoul(w[tail + 7]));
    }
    // The world frame and its image (belief 11, with its camera) read typed.
    const auto image = std::find_if(loaded->beliefs.begin(), loaded->beliefs.end(), [](const Belief& b) { return b.id == 11; });
    ASSERT_NE(image, loaded->beliefs.end());
    const Image2Value im = image->as<Image2Value>();
    EXPECT_EQ(im.width, 8.0);
    EXPECT_EQ(im.height, 6.0);
    ASSERT_TRUE(im.camera.has_value());
    EXPECT_EQ(im.camera->fx, 362.3099);
    EXPECT_EQ(image->image.size(), im.rgb_bytes());
    const auto frame = std::find_if(loaded->beliefs.begin(), loaded->beliefs.end(), [](const Belief& b) { return b.type == BeliefType::WorldFrame; });
    ASSERT_NE(frame, loaded->beliefs.end());
    EXPECT_TRUE(frame->as<WorldFrameValue>().robot_T_world.linear().isUnitary(1e-9));
    for (const Belief& b : loaded->beliefs)
      if (b.type == BeliefType::Plane) {
        EXPECT_NEAR(b.as<PlaneValue>().normal.norm(), 1.0, 1e-9) << b.id;
      }

    // Written again at the current schema, and read back the same.
    ASSERT_TRUE(db->commit({loaded->beliefs.front()}, {}, loaded->state, frame_of(loaded->state.last_seq + 1)));
    auto again = db->load();
    ASSERT_TRUE(again) << again.error().message;
    EXPECT_EQ(again->beliefs, loaded->beliefs);
    EXPECT_EQ(again->state, loaded->state);
  }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(file().c_str(), &raw), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(raw, "PRAGMA user_version", -1, &s, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(s, 0), BeliefDb::kSchemaVersion);
  sqlite3_finalize(s);
  ASSERT_EQ(sqlite3_prepare_v2(raw, "SELECT t.idl_name, t.value_numbers, count(*) FROM beliefs b JOIN belief_types t USING(type) "
                                    "WHERE b.type = 9 GROUP BY b.type", -1, &s, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)), "BELIEF_CORNER");
  EXPECT_EQ(sqlite3_column_int(s, 1), 4);
  EXPECT_EQ(sqlite3_column_int(s, 2), 7);  // the fixture's 7 corners
  sqlite3_finalize(s);
  ASSERT_EQ(sqlite3_prepare_v2(raw, "SELECT count(*) FROM belief_types", -1, &s, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(s, 0), kBeliefTypeCount);
  sqlite3_finalize(s);
  sqlite3_close(raw);
}

}  // namespace
