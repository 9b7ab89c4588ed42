// The belief store on disk (persistence.hpp): the connection's statements,
// frames, state and the adoption ledger, BeliefDb's API and the JSON export.
// The tables and migrations are persistence_schema.cpp's, a belief's row
// persistence_rows.cpp's (persistence_impl.hpp describes the layout).
#include "persistence_impl.hpp"

#include "wpca/beliefs/store.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <ostream>
#include <span>
#include <utility>

#include <nlohmann/json.hpp>

namespace wpca::beliefs {

using namespace db;

BeliefDb::Result BeliefDb::Impl::prepare_all() {
  struct Item {
    Stmt* stmt;
    std::string sql;
  };
  const std::string upsert_sql = fmt::format(
      "INSERT INTO beliefs(robot, {}) VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22) "
      "ON CONFLICT(id) DO UPDATE SET robot = excluded.robot, type = excluded.type, name = excluded.name, value = excluded.value, "
      "uncertainty = excluded.uncertainty, parent = excluded.parent, children = excluded.children, wp = excluded.wp, "
      "source_robot = excluded.source_robot, revision = excluded.revision, observations = excluded.observations, "
      "frame = excluded.frame, first_seq = excluded.first_seq, last_seq = excluded.last_seq, image = excluded.image, "
      "source_id = excluded.source_id, source_revision = excluded.source_revision, source_transform = excluded.source_transform, "
      "transform_sigma_m = excluded.transform_sigma_m, transform_sigma_rad = excluded.transform_sigma_rad, contributors = excluded.contributors",
      kBeliefColumns);
  const Item items[] = {
      {&begin_write, "BEGIN IMMEDIATE"},
      {&begin_read, "BEGIN DEFERRED"},
      {&commit, "COMMIT"},
      {&rollback, "ROLLBACK"},
      {&upsert, upsert_sql},
      {&remove, "DELETE FROM beliefs WHERE id = ?2 AND robot = ?1"},
      {&save_state,
       "UPDATE state SET next_id = ?1, has_last_seq = ?2, last_seq = ?3, world_frame_known = ?4, world_T_odom = ?5, localization = ?6 WHERE one = 1"},
      {&add_frame, fmt::format("INSERT INTO frames({}) VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7)", kFrameColumns)},
      {&select_beliefs, fmt::format("SELECT {} FROM beliefs WHERE robot = ?1 ORDER BY id", kBeliefColumns)},
      {&select_state, "SELECT next_id, has_last_seq, last_seq, world_frame_known, world_T_odom, localization FROM state WHERE one = 1"},
      {&select_last_frame, fmt::format("SELECT {} FROM frames ORDER BY n DESC LIMIT 1", kFrameColumns)},
      {&select_frames, fmt::format("SELECT {} FROM frames WHERE seq >= ?1 ORDER BY n", kFrameColumns)},
      {&upsert_adopted,
       "INSERT INTO adopted(source_robot, source_id, source_revision, into_id) VALUES(?1, ?2, ?3, ?4) "
       "ON CONFLICT(source_robot, source_id) DO UPDATE SET source_revision = excluded.source_revision, into_id = excluded.into_id"},
      {&select_adopted, "SELECT source_robot, source_id, source_revision, into_id FROM adopted ORDER BY source_robot, source_id"},
      {&save_floor_map, "INSERT INTO floor_map(one, map) VALUES(1, ?1) ON CONFLICT(one) DO UPDATE SET map = excluded.map"},
      {&select_floor_map, "SELECT map FROM floor_map WHERE one = 1"},
  };
  for (const auto& item : items) {
    auto s = prepare(item.sql, true);
    if (!s) return s.error();
    *item.stmt = std::move(*s);
  }
  for (sqlite3_stmt* s : {upsert.get(), remove.get(), select_beliefs.get()}) {
    const int rc = bind_text(s, 1, robot);  // ?1 is the robot in all three; it stays bound
    if (rc != SQLITE_OK) return error("cannot bind the robot id", rc);
  }
  return std::monostate{};
}


FrameRecord BeliefDb::Impl::read_frame(sqlite3_stmt* s) {
  FrameRecord f;
  f.seq = column_u64(s, 0);
  f.wps_in = column_u32(s, 1);
  f.added = column_u32(s, 2);
  f.merged = column_u32(s, 3);
  f.removed = column_u32(s, 4);
  f.belief_count = column_u32(s, 5);
  f.committed_at_ms = sqlite3_column_int64(s, 6);
  return f;
}


// The body of commit(), inside BEGIN IMMEDIATE.
BeliefDb::Result BeliefDb::Impl::write_frame(const std::vector<Belief>& upserts, const std::vector<BeliefId>& removed, const StoreState& state,
                   const FrameRecord& frame) const {
  for (const BeliefId id : removed) {
    sqlite3_bind_int64(remove.get(), 2, id);
    if (const int rc = run(remove.get()); rc != SQLITE_DONE) return error(fmt::format("cannot remove belief {}", id), rc);
  }
  for (const Belief& b : upserts) {
    if (auto bound = bind_belief(b); !bound) return bound;
    const int rc = run(upsert.get());
    // Before any other call: the next API call clears SQLite's message.
    std::optional<Error> failed;
    if (rc != SQLITE_DONE) failed = error(fmt::format("cannot write belief {} ('{}')", b.id, b.name), rc);
    sqlite3_clear_bindings(upsert.get());  // the BLOBs were bound SQLITE_STATIC; ?1 (robot) is bound again
    bind_text(upsert.get(), 1, robot);
    if (failed) return *failed;
  }
  {
    sqlite3_stmt* s = save_state.get();
    const std::vector<double> pose = pose_blob(state.world_T_odom);
    sqlite3_bind_int64(s, 1, state.next_id);
    sqlite3_bind_int(s, 2, state.has_last_seq ? 1 : 0);
    bind_u64(s, 3, state.last_seq);
    sqlite3_bind_int(s, 4, state.world_frame_known ? 1 : 0);
    bind_vector(s, 5, pose);
    const std::vector<double> localization = localization_blob(state);
    bind_vector(s, 6, localization);
    const int rc = run(s);
    std::optional<Error> failed;
    if (rc != SQLITE_DONE) failed = error("cannot save the store state", rc);
    sqlite3_clear_bindings(s);  // `pose` goes out of scope
    if (failed) return *failed;
    if (sqlite3_changes(db.get()) != 1) return store_error(ErrorCode::Parse, path, "has no state row (damaged?)");
  }
  {
    sqlite3_stmt* s = add_frame.get();
    bind_u64(s, 1, frame.seq);
    sqlite3_bind_int64(s, 2, frame.wps_in);
    sqlite3_bind_int64(s, 3, frame.added);
    sqlite3_bind_int64(s, 4, frame.merged);
    sqlite3_bind_int64(s, 5, frame.removed);
    sqlite3_bind_int64(s, 6, frame.belief_count);
    sqlite3_bind_int64(s, 7, frame.committed_at_ms);
    if (const int rc = run(s); rc != SQLITE_DONE) return error(fmt::format("cannot log frame {}", frame.seq), rc);
  }
  return std::monostate{};
}


BeliefDb::Result BeliefDb::Impl::write_adopted(const std::vector<AdoptedRecord>& adopted) const {
  sqlite3_stmt* s = upsert_adopted.get();
  for (const AdoptedRecord& a : adopted) {
    if (a.source_robot.empty() || a.source_id == 0)
      return store_error(ErrorCode::Invalid, path, fmt::format("an adoption record has no source (robot '{}', id {})", a.source_robot, a.source_id));
    bind_text(s, 1, a.source_robot);
    sqlite3_bind_int64(s, 2, a.source_id);
    sqlite3_bind_int64(s, 3, a.source_revision);
    sqlite3_bind_int64(s, 4, a.into);
    const int rc = run(s);
    std::optional<Error> failed;
    if (rc != SQLITE_DONE) failed = error(fmt::format("cannot record the adoption of belief {} of '{}'", a.source_id, a.source_robot), rc);
    sqlite3_clear_bindings(s);
    if (failed) return *failed;
  }
  return std::monostate{};
}


BeliefDb::Result BeliefDb::Impl::write_floor_map(const mapping::FloorMap& map, bool* wrote) const {
  *wrote = false;
  if (stored_map && *stored_map == map) return std::monostate{};
  const std::vector<std::uint8_t> bytes = map.serialise();
  sqlite3_stmt* s = save_floor_map.get();
  bind_vector(s, 1, bytes);
  const int rc = run(s);
  std::optional<Error> failed;
  if (rc != SQLITE_DONE) failed = error("cannot save the floor map", rc);
  sqlite3_clear_bindings(s);  // `bytes` goes out of scope
  if (failed) return *failed;
  *wrote = true;
  return std::monostate{};
}


Expected<Loaded> BeliefDb::Impl::read_all() const {
  Loaded out;
  out.robot = robot;
  sqlite3_stmt* s = select_beliefs.get();
  int rc = SQLITE_OK;
  while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
    auto b = read_belief(s);
    if (!b) {
      sqlite3_reset(s);
      return b.error();
    }
    out.beliefs.push_back(std::move(*b));
  }
  sqlite3_reset(s);
  if (rc != SQLITE_DONE) return error("cannot read the beliefs", rc);

  s = select_state.get();
  rc = sqlite3_step(s);
  if (rc == SQLITE_ROW) {
    std::vector<double> pose;
    if (!column_vector(s, 4, pose) || pose.size() != 16) {
      sqlite3_reset(s);
      return store_error(ErrorCode::Parse, path, "has a bad world_T_odom in its state row");
    }
    out.state.next_id = column_u32(s, 0);
    out.state.has_last_seq = sqlite3_column_int(s, 1) != 0;
    out.state.last_seq = column_u64(s, 2);
    out.state.world_frame_known = sqlite3_column_int(s, 3) != 0;
    out.state.world_T_odom = blob_pose(pose);
    // Schema 6: the pose filter's memory (NULL in a migrated store: none yet).
    std::vector<double> localization;
    if (sqlite3_column_type(s, 5) != SQLITE_NULL &&
        (!column_vector(s, 5, localization) || !read_localization_blob(localization, out.state))) {
      sqlite3_reset(s);
      return store_error(ErrorCode::Parse, path, "has a bad localization blob in its state row (11 finite numbers, a symmetric covariance)");
    }
  }
  sqlite3_reset(s);
  if (rc == SQLITE_DONE) return store_error(ErrorCode::Parse, path, "has no state row (damaged?)");
  if (rc != SQLITE_ROW) return error("cannot read the store state", rc);

  s = select_last_frame.get();
  rc = sqlite3_step(s);
  if (rc == SQLITE_ROW) out.last_frame = read_frame(s);
  sqlite3_reset(s);
  if (rc != SQLITE_ROW && rc != SQLITE_DONE) return error("cannot read the replay log", rc);

  s = select_adopted.get();
  while ((rc = sqlite3_step(s)) == SQLITE_ROW)
    out.adopted.push_back(AdoptedRecord{column_text(s, 0), column_u32(s, 1), column_u32(s, 2), column_u32(s, 3)});
  sqlite3_reset(s);
  if (rc != SQLITE_DONE) return error("cannot read the adoption ledger", rc);

  // Schema 7: the floor map (no row: empty). A blob FloorMap refuses is
  // reported beside what loaded (Loaded::floor_map_error), not instead of it.
  s = select_floor_map.get();
  rc = sqlite3_step(s);
  if (rc == SQLITE_ROW) {
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(s, 0));
    const auto n = static_cast<std::size_t>(sqlite3_column_bytes(s, 0));
    auto map = mapping::FloorMap::deserialise(std::span<const std::uint8_t>(p, p != nullptr ? n : 0));
    if (map) {
      out.state.floor_map = std::move(*map);
    } else {
      out.floor_map_error = store_error(ErrorCode::Parse, path,
                                        fmt::format("has a damaged floor map (table floor_map, {} bytes): {}; the beliefs and the rest of the "
                                                    "state are intact",
                                                    n, map.error().message));
    }
  }
  sqlite3_reset(s);
  if (rc != SQLITE_ROW && rc != SQLITE_DONE) return error("cannot read the floor map", rc);
  if (out.floor_map_error) stored_map.reset();  // the next commit writes the map over the damaged one
  else stored_map = out.state.floor_map;
  return out;
}

// ---- BeliefDb -----------------------------------------------------------------

BeliefDb::BeliefDb(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
BeliefDb::BeliefDb(BeliefDb&&) noexcept = default;
BeliefDb& BeliefDb::operator=(BeliefDb&&) noexcept = default;
BeliefDb::~BeliefDb() = default;  // statements are finalized before the connection closes (member order)

Expected<BeliefDb> BeliefDb::open(const std::string& path, const std::string& robot_id, const DbOptions& options) {
  if (robot_id.empty()) return store_error(ErrorCode::Invalid, path, "the robot id is empty");
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->robot = robot_id;
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  impl->db.reset(raw);  // closed on every return below, also when the open failed
  if (rc != SQLITE_OK) return sql_error(path, "cannot open", raw, rc);
  sqlite3_extended_result_codes(raw, 1);
  sqlite3_busy_timeout(raw, 5000);
  if (auto schema = impl->open_schema(options); !schema) return schema.error();
  if (auto prepared = impl->prepare_all(); !prepared) return prepared.error();
  return BeliefDb(std::move(impl));
}

Expected<BeliefDb> BeliefDb::open_existing(const std::string& path, const DbOptions& options) {
  std::string robot;
  {
    sqlite3* raw = nullptr;
    const int rc = sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, nullptr);
    DbHandle db(raw);
    if (rc != SQLITE_OK) return sql_error(path, "cannot open", raw, rc);
    sqlite3_busy_timeout(raw, 5000);
    sqlite3_stmt* stmt = nullptr;
    const int prc = sqlite3_prepare_v2(raw, "SELECT value FROM meta WHERE key = 'robot'", -1, &stmt, nullptr);
    Stmt s(stmt);
    if (prc != SQLITE_OK) return store_error(ErrorCode::Invalid, path, fmt::format("is not a WPCA belief store ({})", sqlite3_errmsg(raw)));
    if (sqlite3_step(stmt) == SQLITE_ROW) robot = column_text(stmt, 0);
    if (robot.empty()) return store_error(ErrorCode::Invalid, path, "is not a WPCA belief store (no robot in its meta table)");
  }
  return open(path, robot, options);
}

BeliefDb::Result BeliefDb::commit(const std::vector<Belief>& upserts, const std::vector<BeliefId>& removed, const StoreState& state,
                                  const FrameRecord& frame) {
  if (!impl_) return Error{ErrorCode::Internal, "commit() on a moved-from BeliefDb"};
  const Impl& db = *impl_;
  // An id both written and deleted in one frame is the caller's bug (frames are 5-50 beliefs: quadratic is fine).
  for (const BeliefId id : removed)
    for (const Belief& b : upserts)
      if (b.id == id)
        return store_error(ErrorCode::Invalid, db.path, fmt::format("frame {}: belief {} is both upserted and removed", frame.seq, id));
  if (const int rc = db.run(db.begin_write.get()); rc != SQLITE_DONE) return db.error(fmt::format("frame {}: cannot begin", frame.seq), rc);
  bool map_written = false;
  auto written = db.write_frame(upserts, removed, state, frame);
  if (written) written = db.write_floor_map(state.floor_map, &map_written);
  if (!written) {
    db.rollback_if_open();
    db.stored_map.reset();
    Error e = written.error();
    e.message = fmt::format("{} (frame {} rolled back)", e.message, frame.seq);
    return e;
  }
  if (const int rc = db.run(db.commit.get()); rc != SQLITE_DONE) {
    const Error e = db.error(fmt::format("frame {}: cannot commit", frame.seq), rc);
    db.rollback_if_open();
    db.stored_map.reset();
    return e;
  }
  if (map_written) db.stored_map = state.floor_map;
  return std::monostate{};
}

BeliefDb::Result BeliefDb::commit_adoption(const std::vector<Belief>& upserts, const std::vector<BeliefId>& removed, const StoreState& state,
                                           const std::vector<AdoptedRecord>& adopted, const FrameRecord& frame) {
  if (!impl_) return Error{ErrorCode::Internal, "commit_adoption() on a moved-from BeliefDb"};
  const Impl& db = *impl_;
  for (const BeliefId id : removed)
    for (const Belief& b : upserts)
      if (b.id == id)
        return store_error(ErrorCode::Invalid, db.path, fmt::format("adoption at frame {}: belief {} is both upserted and removed", frame.seq, id));
  if (const int rc = db.run(db.begin_write.get()); rc != SQLITE_DONE)
    return db.error(fmt::format("adoption at frame {}: cannot begin", frame.seq), rc);
  bool map_written = false;
  auto written = db.write_frame(upserts, removed, state, frame);
  if (written) written = db.write_floor_map(state.floor_map, &map_written);
  if (written) written = db.write_adopted(adopted);
  if (!written) {
    db.rollback_if_open();
    db.stored_map.reset();
    Error e = written.error();
    e.message = fmt::format("{} (adoption at frame {} rolled back)", e.message, frame.seq);
    return e;
  }
  if (const int rc = db.run(db.commit.get()); rc != SQLITE_DONE) {
    const Error e = db.error(fmt::format("adoption at frame {}: cannot commit", frame.seq), rc);
    db.rollback_if_open();
    db.stored_map.reset();
    return e;
  }
  if (map_written) db.stored_map = state.floor_map;
  return std::monostate{};
}

Expected<Loaded> BeliefDb::load() const {
  if (!impl_) return Error{ErrorCode::Internal, "load() on a moved-from BeliefDb"};
  const Impl& db = *impl_;
  // One read transaction: beliefs, state and log from the same commit.
  if (const int rc = db.run(db.begin_read.get()); rc != SQLITE_DONE) return db.error("cannot begin reading", rc);
  auto loaded = db.read_all();
  db.rollback_if_open();  // read-only: ending it either way is the same
  return loaded;
}

Expected<std::vector<FrameRecord>> BeliefDb::frames(std::uint64_t from_seq) const {
  if (!impl_) return Error{ErrorCode::Internal, "frames() on a moved-from BeliefDb"};
  sqlite3_stmt* s = impl_->select_frames.get();
  bind_u64(s, 1, from_seq);
  std::vector<FrameRecord> out;
  int rc = SQLITE_OK;
  while ((rc = sqlite3_step(s)) == SQLITE_ROW) out.push_back(Impl::read_frame(s));
  sqlite3_reset(s);
  if (rc != SQLITE_DONE) return impl_->error("cannot read the replay log", rc);
  return out;
}

BeliefDb::Result BeliefDb::checkpoint() {
  if (!impl_) return Error{ErrorCode::Internal, "checkpoint() on a moved-from BeliefDb"};
  int wal_pages = 0, copied = 0;
  const int rc = sqlite3_wal_checkpoint_v2(impl_->db.get(), nullptr, SQLITE_CHECKPOINT_TRUNCATE, &wal_pages, &copied);
  if (rc != SQLITE_OK && rc != SQLITE_BUSY) return impl_->error("cannot checkpoint the WAL", rc);
  return std::monostate{};  // BUSY: another connection reads or writes; the rest is copied next time
}

Expected<std::string> BeliefDb::integrity_check() const {
  if (!impl_) return Error{ErrorCode::Internal, "integrity_check() on a moved-from BeliefDb"};
  return impl_->lines("PRAGMA integrity_check");
}

const std::string& BeliefDb::path() const {
  static const std::string none;
  return impl_ ? impl_->path : none;
}
const std::string& BeliefDb::robot_id() const {
  static const std::string none;
  return impl_ ? impl_->robot : none;
}

// ---- JSON export ----------------------------------------------------------------

namespace {
using Json = nlohmann::json;
Json numbers(const std::vector<double>& v) {
  Json out = Json::array();
  for (const double d : v) out.push_back(std::isfinite(d) ? Json(d) : Json(std::isnan(d) ? "nan" : d > 0 ? "inf" : "-inf"));
  return out;
}
}  // namespace

BeliefDb::Result BeliefDb::export_json(const Loaded& loaded, std::ostream& out, const JsonOptions& options) {
  // One belief JSON for every export: the store's (store.hpp).
  Json beliefs = Json::array();
  for (const Belief& b : loaded.beliefs) beliefs.push_back(beliefs::to_json(b));
  const StoreState& s = loaded.state;
  Json state;
  state["next_id"] = s.next_id;
  state["last_seq"] = s.has_last_seq ? Json(s.last_seq) : Json(nullptr);
  state["world_frame_known"] = s.world_frame_known;
  state["world_T_odom"] = numbers(pose_blob(s.world_T_odom));  // 4x4 row-major
  state["odom_covariance"] = numbers(std::vector<double>(s.odom_covariance.data(), s.odom_covariance.data() + 9));
  state["unmatched_frames"] = s.unmatched_frames;
  state["unmatched_since_seq"] = s.unmatched_since_seq;
  Json frame = nullptr;
  if (loaded.last_frame) {
    const FrameRecord& f = *loaded.last_frame;
    frame = Json{{"seq", f.seq},       {"wps_in", f.wps_in},   {"added", f.added},
                 {"merged", f.merged}, {"removed", f.removed}, {"belief_count", f.belief_count},
                 {"committed_at_ms", f.committed_at_ms}};
  }
  Json doc;
  doc["format"] = kFormat;
  doc["version"] = 1;
  doc["robot"] = loaded.robot;
  doc["beliefs"] = std::move(beliefs);
  doc["state"] = std::move(state);
  doc["last_frame"] = std::move(frame);
  // replace: names and WPs are the user's bytes; invalid UTF-8 must not throw.
  out << doc.dump(options.indent, ' ', false, Json::error_handler_t::replace) << '\n';
  if (!out) return Error{ErrorCode::Io, "cannot write the belief store's JSON export"};
  return std::monostate{};
}

}  // namespace wpca::beliefs
