#pragma once
// The belief store on disk, inside (persistence.hpp): the SQLite handles and
// column codecs every part shares, and the connection (BeliefDb::Impl) whose
// members are defined by concern:
//   persistence_schema.cpp  the tables, their versions and the migrations;
//   persistence_rows.cpp    a belief as a table row (the one SQLite conversion
//                           of a Belief: belief_values.hpp's flat layout as BLOBs);
//   persistence.cpp         statements, frames, state, the adoption ledger,
//                           BeliefDb's API and the JSON export.
//
// SQLite in WAL mode, one
// transaction per frame, prepared statements kept for the life of the
// connection. Every row access is keyed by id, so a commit costs
// O(changed beliefs × log(store size)), never a scan.
//
// The belief id is the table's rowid (INTEGER PRIMARY KEY): one B-tree per
// upsert instead of a (robot, id) index plus the table (half the pages
// touched and written per frame). The file belongs to one robot (meta
// 'robot', checked on open), so the id alone is unique; the robot column is
// kept in every row (and matched) so that rows stay self-describing.
//
// Row encoding: doubles (value, uncertainty, world_T_odom) are BLOBs of
// little-endian IEEE-754 binary64, so every bit pattern (inf, NaN payloads,
// -0.0) round-trips; children are BLOBs of little-endian uint32; uint64
// sequence numbers are stored as the int64 with the same bits.
//
// Schema versions: 1 the beliefs, state and replay log; 2 adds the
// provenance of adopted beliefs (source_id, source_revision,
// source_transform, transform_sigma_m/_rad: belief.hpp Provenance) and the
// adoption ledger (table `adopted`); 3 widens the beliefs' type CHECK for
// CYLINDER (the table rebuilt); 4 adds the table belief_types (the types by
// their IDL names and value sizes); 5 the beliefs' contributors; 6 the
// state's localization column; 7 the table floor_map (the floor map as one
// FloorMap::serialise() blob). An older file is migrated when it is
// opened, one version a transaction: 1 -> 2 by ALTER TABLE ADD COLUMN with
// the defaults of a belief the robot observed itself, 2 -> 3 by copying the
// beliefs into the new table, 3 -> 4 by creating belief_types, 6 -> 7 by
// creating floor_map (no row: an empty map).
#include "wpca/beliefs/persistence.hpp"

#include <sqlite3.h>

#include <bit>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

namespace wpca::beliefs {

static_assert(std::endian::native == std::endian::little,
              "the belief store's BLOBs are little-endian doubles and uint32s: add byte swapping for a big-endian host");
static_assert(std::numeric_limits<double>::is_iec559);

namespace db {

inline constexpr std::int32_t kApplicationId = 0x57504342;  // "WPCB": PRAGMA application_id of a WPCA belief store
inline constexpr const char* kFormat = "wpca-beliefs";

// ---- RAII for SQLite handles ----------------------------------------------

struct CloseDb {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
struct Finalize {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using DbHandle = std::unique_ptr<sqlite3, CloseDb>;
using Stmt = std::unique_ptr<sqlite3_stmt, Finalize>;

inline ErrorCode code_of(int rc) {
  switch (rc & 0xff) {
    case SQLITE_CONSTRAINT:
    case SQLITE_TOOBIG:
    case SQLITE_MISMATCH:
    case SQLITE_RANGE:
      return ErrorCode::Invalid;
    case SQLITE_NOTADB:
    case SQLITE_CORRUPT:
    case SQLITE_FORMAT:
      return ErrorCode::Parse;
    default:
      return ErrorCode::Io;
  }
}

// "belief store 'x.db': <what>: <SQLite's message> (<code name>)"
inline Error sql_error(const std::string& path, std::string_view what, sqlite3* db, int rc) {
  const char* msg = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  std::string text = fmt::format("belief store '{}': {}: {}", path, what, msg);
  if (rc == SQLITE_NOTADB || (rc & 0xff) == SQLITE_CORRUPT)
    text += rc == SQLITE_NOTADB ? " (not an SQLite database, or an encrypted or damaged one)" : " (the file is damaged)";
  return Error{code_of(rc), std::move(text)};
}

inline Error store_error(ErrorCode code, const std::string& path, std::string_view what) {
  return Error{code, fmt::format("belief store '{}': {}", path, what)};
}

// ---- binding and reading columns ------------------------------------------

inline int bind_bytes(sqlite3_stmt* s, int at, const void* data, std::size_t bytes) {
  if (bytes == 0) return sqlite3_bind_zeroblob(s, at, 0);  // a null pointer would bind NULL
  return sqlite3_bind_blob64(s, at, data, static_cast<sqlite3_uint64>(bytes), SQLITE_STATIC);
}
template <typename T>
int bind_vector(sqlite3_stmt* s, int at, const std::vector<T>& v) {
  return bind_bytes(s, at, v.data(), v.size() * sizeof(T));
}
inline int bind_text(sqlite3_stmt* s, int at, const std::string& text) {
  return sqlite3_bind_text64(s, at, text.data(), text.size(), SQLITE_STATIC, SQLITE_UTF8);
}
inline int bind_u64(sqlite3_stmt* s, int at, std::uint64_t v) { return sqlite3_bind_int64(s, at, static_cast<sqlite3_int64>(v)); }

inline std::string column_text(sqlite3_stmt* s, int at) {
  const auto* p = sqlite3_column_text(s, at);
  const int n = sqlite3_column_bytes(s, at);
  return p != nullptr ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(n)) : std::string();
}
// False when the BLOB is not a whole number of T.
template <typename T>
bool column_vector(sqlite3_stmt* s, int at, std::vector<T>& out) {
  const void* p = sqlite3_column_blob(s, at);
  const auto n = static_cast<std::size_t>(sqlite3_column_bytes(s, at));
  if (n % sizeof(T) != 0) return false;
  out.resize(n / sizeof(T));
  if (n > 0 && p != nullptr) std::memcpy(out.data(), p, n);
  return true;
}
inline std::uint64_t column_u64(sqlite3_stmt* s, int at) { return static_cast<std::uint64_t>(sqlite3_column_int64(s, at)); }
inline std::uint32_t column_u32(sqlite3_stmt* s, int at) { return static_cast<std::uint32_t>(sqlite3_column_int64(s, at)); }

inline std::vector<double> pose_blob(const Eigen::Isometry3d& pose) {
  std::vector<double> out(16);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out[static_cast<std::size_t>(r * 4 + c)] = pose.matrix()(r, c);
  return out;
}
inline Eigen::Isometry3d blob_pose(const std::vector<double>& v) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) pose.matrix()(r, c) = v[static_cast<std::size_t>(r * 4 + c)];
  return pose;
}

// The state row's localization (schema 6): the odometry covariance (9,
// column-major), the unmatched-frame count and the seq it started at.
inline std::vector<double> localization_blob(const StoreState& s) {
  std::vector<double> out(s.odom_covariance.data(), s.odom_covariance.data() + 9);
  out.push_back(static_cast<double>(s.unmatched_frames));
  out.push_back(static_cast<double>(s.unmatched_since_seq));
  return out;
}
inline bool read_localization_blob(const std::vector<double>& v, StoreState& s) {
  if (v.size() != 11) return false;
  for (double x : v)
    if (!std::isfinite(x)) return false;
  Eigen::Matrix3d c;
  for (int i = 0; i < 9; ++i) c.data()[i] = v[static_cast<std::size_t>(i)];
  if ((c - c.transpose()).cwiseAbs().maxCoeff() > 1e-9 || c.diagonal().minCoeff() < 0 || v[9] < 0 || v[9] > 1e9 || v[10] < 0 || v[10] > 9e15)
    return false;
  s.odom_covariance = c;
  s.unmatched_frames = static_cast<std::uint32_t>(v[9]);
  s.unmatched_since_seq = static_cast<std::uint64_t>(v[10]);
  return true;
}

inline constexpr const char* kBeliefColumns =
    "id, type, name, value, uncertainty, parent, children, wp, source_robot, revision, observations, frame, first_seq, last_seq, image, "
    "source_id, source_revision, source_transform, transform_sigma_m, transform_sigma_rad, contributors";
inline constexpr const char* kFrameColumns = "seq, wps_in, added, merged, removed, belief_count, committed_at";


// The SQL of the tables of this version (persistence_schema.cpp).
[[nodiscard]] std::string schema_sql();

}  // namespace db

// ---- the connection and its statements --------------------------------------

struct BeliefDb::Impl {
  using DbHandle = db::DbHandle;
  using Stmt = db::Stmt;
  using Result = BeliefDb::Result;
  std::string path, robot;
  DbHandle db;
  Stmt begin_write, begin_read, commit, rollback;
  Stmt upsert, remove, save_state, add_frame, upsert_adopted, save_floor_map;
  Stmt select_beliefs, select_state, select_last_frame, select_frames, select_adopted, select_floor_map;
  // The floor map as this connection last read or committed it: a commit
  // writes the map only when the state's differs (a frame that integrated
  // no floor scan writes none of it). Set only once the transaction that
  // wrote it has committed; reset when a commit fails.
  mutable std::optional<mapping::FloorMap> stored_map;

  Error error(std::string_view what, int rc) const { return db::sql_error(path, what, db.get(), rc); }

  // Runs SQL without results (schema, pragmas that return nothing).
  [[nodiscard]] int exec(const std::string& sql) const { return sqlite3_exec(db.get(), sql.c_str(), nullptr, nullptr, nullptr); }

  Expected<Stmt> prepare(const std::string& sql, bool persistent) const {
    sqlite3_stmt* raw = nullptr;
    const int rc = sqlite3_prepare_v3(db.get(), sql.c_str(), static_cast<int>(sql.size() + 1),
                                      persistent ? SQLITE_PREPARE_PERSISTENT : 0u, &raw, nullptr);
    Stmt s(raw);
    if (rc != SQLITE_OK) return error(fmt::format("cannot prepare '{}'", sql.size() <= 80 ? sql : sql.substr(0, 77) + "..."), rc);
    return s;
  }

  // The first column of the first row as text ("" if no row).
  Expected<std::string> scalar(const std::string& sql) const {
    auto s = prepare(sql, false);
    if (!s) return s.error();
    const int rc = sqlite3_step(s->get());
    if (rc == SQLITE_ROW) return db::column_text(s->get(), 0);
    if (rc == SQLITE_DONE) return std::string();
    return error(fmt::format("'{}' failed", sql), rc);
  }

  // Every row's first column, one per line (PRAGMA integrity_check).
  Expected<std::string> lines(const std::string& sql) const {
    auto s = prepare(sql, false);
    if (!s) return s.error();
    std::string out;
    int rc = SQLITE_OK;
    while ((rc = sqlite3_step(s->get())) == SQLITE_ROW) {
      if (!out.empty()) out += '\n';
      out += db::column_text(s->get(), 0);
    }
    if (rc != SQLITE_DONE) return error(fmt::format("'{}' failed", sql), rc);
    return out;
  }

  // Steps a statement that returns no rows, and resets it for its next use.
  int run(sqlite3_stmt* s) const {
    const int rc = sqlite3_step(s);
    sqlite3_reset(s);
    return rc == SQLITE_ROW ? SQLITE_DONE : rc;
  }

  void rollback_if_open() const {
    if (sqlite3_get_autocommit(db.get()) == 0) run(rollback.get());  // some errors already rolled back
  }

  // persistence.cpp
  Result prepare_all();
  // persistence_schema.cpp: reads and validates the header fields, creates the
  // tables in a new file, migrates an older one.
  Result open_schema(const DbOptions& options);
  Result migrate(int from) const;
  // persistence_rows.cpp
  Result bind_belief(const Belief& b) const;
  Expected<Belief> read_belief(sqlite3_stmt* s) const;
  // persistence.cpp
  static FrameRecord read_frame(sqlite3_stmt* s);
  Result write_frame(const std::vector<Belief>& upserts, const std::vector<BeliefId>& removed, const StoreState& state,
                     const FrameRecord& frame) const;
  Result write_adopted(const std::vector<AdoptedRecord>& adopted) const;
  // Inside a write transaction: the floor map when it differs from stored_map;
  // true in *wrote when it was written (stored_map is set after the commit).
  Result write_floor_map(const mapping::FloorMap& map, bool* wrote) const;
  Expected<Loaded> read_all() const;
};

}  // namespace wpca::beliefs
