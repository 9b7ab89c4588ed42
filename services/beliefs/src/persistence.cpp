// The belief store on disk (persistence.hpp): SQLite in WAL mode, one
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
// CYLINDER (the table rebuilt). An older file is migrated when it is opened,
// one version a transaction: 1 -> 2 by ALTER TABLE ADD COLUMN with the
// defaults of a belief the robot observed itself, 2 -> 3 by copying the
// beliefs into the new table.
#include "wpca/beliefs/persistence.hpp"

#include "wpca/beliefs/store.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <ostream>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

namespace wpca::beliefs {

static_assert(std::endian::native == std::endian::little,
              "the belief store's BLOBs are little-endian doubles and uint32s: add byte swapping for a big-endian host");
static_assert(std::numeric_limits<double>::is_iec559);

namespace {

constexpr std::int32_t kApplicationId = 0x57504342;  // "WPCB": PRAGMA application_id of a WPCA belief store
constexpr const char* kFormat = "wpca-beliefs";

// ---- RAII for SQLite handles ----------------------------------------------

struct CloseDb {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
struct Finalize {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using DbHandle = std::unique_ptr<sqlite3, CloseDb>;
using Stmt = std::unique_ptr<sqlite3_stmt, Finalize>;

ErrorCode code_of(int rc) {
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
Error sql_error(const std::string& path, std::string_view what, sqlite3* db, int rc) {
  const char* msg = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  std::string text = fmt::format("belief store '{}': {}: {}", path, what, msg);
  if (rc == SQLITE_NOTADB || (rc & 0xff) == SQLITE_CORRUPT)
    text += rc == SQLITE_NOTADB ? " (not an SQLite database, or an encrypted or damaged one)" : " (the file is damaged)";
  return Error{code_of(rc), std::move(text)};
}

Error store_error(ErrorCode code, const std::string& path, std::string_view what) {
  return Error{code, fmt::format("belief store '{}': {}", path, what)};
}

// ---- binding and reading columns ------------------------------------------

int bind_bytes(sqlite3_stmt* s, int at, const void* data, std::size_t bytes) {
  if (bytes == 0) return sqlite3_bind_zeroblob(s, at, 0);  // a null pointer would bind NULL
  return sqlite3_bind_blob64(s, at, data, static_cast<sqlite3_uint64>(bytes), SQLITE_STATIC);
}
template <typename T>
int bind_vector(sqlite3_stmt* s, int at, const std::vector<T>& v) {
  return bind_bytes(s, at, v.data(), v.size() * sizeof(T));
}
int bind_text(sqlite3_stmt* s, int at, const std::string& text) {
  return sqlite3_bind_text64(s, at, text.data(), text.size(), SQLITE_STATIC, SQLITE_UTF8);
}
int bind_u64(sqlite3_stmt* s, int at, std::uint64_t v) { return sqlite3_bind_int64(s, at, static_cast<sqlite3_int64>(v)); }

std::string column_text(sqlite3_stmt* s, int at) {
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
std::uint64_t column_u64(sqlite3_stmt* s, int at) { return static_cast<std::uint64_t>(sqlite3_column_int64(s, at)); }
std::uint32_t column_u32(sqlite3_stmt* s, int at) { return static_cast<std::uint32_t>(sqlite3_column_int64(s, at)); }

std::vector<double> pose_blob(const Eigen::Isometry3d& pose) {
  std::vector<double> out(16);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out[static_cast<std::size_t>(r * 4 + c)] = pose.matrix()(r, c);
  return out;
}
Eigen::Isometry3d blob_pose(const std::vector<double>& v) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) pose.matrix()(r, c) = v[static_cast<std::size_t>(r * 4 + c)];
  return pose;
}

// ---- schema -----------------------------------------------------------------

// Schema 2: the provenance of adopted beliefs (the defaults: not adopted).
std::vector<std::string> provenance_columns() {
  return {"source_id INTEGER NOT NULL DEFAULT 0 CHECK(source_id BETWEEN 0 AND 4294967295)",
          "source_revision INTEGER NOT NULL DEFAULT 0 CHECK(source_revision BETWEEN 0 AND 4294967295)",
          "source_transform BLOB NOT NULL DEFAULT x'' CHECK(length(source_transform) IN (0, 128))",
          "transform_sigma_m REAL NOT NULL DEFAULT 0",
          "transform_sigma_rad REAL NOT NULL DEFAULT 0"};
}
constexpr const char* kAdoptedTable = R"sql(CREATE TABLE adopted(
  source_robot TEXT NOT NULL,
  source_id INTEGER NOT NULL CHECK(source_id BETWEEN 1 AND 4294967295),
  source_revision INTEGER NOT NULL CHECK(source_revision BETWEEN 0 AND 4294967295),
  into_id INTEGER NOT NULL CHECK(into_id BETWEEN 0 AND 4294967295),
  PRIMARY KEY(source_robot, source_id)) WITHOUT ROWID;
)sql";

constexpr const char* kU32 = "BETWEEN 0 AND 4294967295";

// The beliefs table of this version under `name`: its type CHECK follows
// kBeliefTypeCount, so a new belief type is a new schema version.
std::string beliefs_table_sql(const char* name) {
  return fmt::format(R"sql(CREATE TABLE {2}(
  id INTEGER PRIMARY KEY CHECK(id BETWEEN 1 AND 4294967295),
  robot TEXT NOT NULL,
  type INTEGER NOT NULL CHECK(type BETWEEN 0 AND {1}),
  name TEXT NOT NULL,
  value BLOB NOT NULL CHECK(length(value) % 8 = 0),
  uncertainty BLOB NOT NULL CHECK(length(uncertainty) % 8 = 0),
  parent INTEGER NOT NULL CHECK(parent {0}),
  children BLOB NOT NULL CHECK(length(children) % 4 = 0),
  wp TEXT NOT NULL,
  source_robot TEXT NOT NULL,
  revision INTEGER NOT NULL CHECK(revision {0}),
  observations INTEGER NOT NULL CHECK(observations {0}),
  frame INTEGER NOT NULL CHECK(frame IN (0, 1)),
  first_seq INTEGER NOT NULL,
  last_seq INTEGER NOT NULL,
  image BLOB NOT NULL,
  {3});
)sql",
                     kU32, kBeliefTypeCount - 1, name, fmt::join(provenance_columns(), ",\n  "));
}

std::string schema_sql() {
  return fmt::format(R"sql(
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE state(
  one INTEGER PRIMARY KEY CHECK(one = 1),
  next_id INTEGER NOT NULL CHECK(next_id {0}),
  has_last_seq INTEGER NOT NULL CHECK(has_last_seq IN (0, 1)),
  last_seq INTEGER NOT NULL,
  world_frame_known INTEGER NOT NULL CHECK(world_frame_known IN (0, 1)),
  world_T_odom BLOB NOT NULL CHECK(length(world_T_odom) = 128));
{1}{4}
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
PRAGMA application_id = {2};
PRAGMA user_version = {3};
)sql",
                     kU32, beliefs_table_sql("beliefs"), kApplicationId, BeliefDb::kSchemaVersion, kAdoptedTable);
}

// Version 1 -> 2 (run inside BEGIN IMMEDIATE).
std::string migrate_v1_sql() {
  std::string sql;
  for (const auto& column : provenance_columns()) sql += fmt::format("ALTER TABLE beliefs ADD COLUMN {};\n", column);
  sql += kAdoptedTable;
  sql += "PRAGMA user_version = 2;\n";
  return sql;
}

// Version 2 -> 3 (run inside BEGIN IMMEDIATE): the CYLINDER type widens the
// type CHECK, which SQLite cannot alter in place, so the beliefs table is
// rebuilt (a new table, the rows copied column by column, the old one
// dropped, the new one renamed; the table has no indexes or triggers).
std::string migrate_v2_sql() {
  constexpr const char* columns =
      "id, robot, type, name, value, uncertainty, parent, children, wp, source_robot, revision, observations, frame, first_seq, last_seq, "
      "image, source_id, source_revision, source_transform, transform_sigma_m, transform_sigma_rad";
  std::string sql = beliefs_table_sql("beliefs_v3");
  sql += fmt::format("INSERT INTO beliefs_v3({0}) SELECT {0} FROM beliefs;\n", columns);
  sql += "DROP TABLE beliefs;\nALTER TABLE beliefs_v3 RENAME TO beliefs;\nPRAGMA user_version = 3;\n";
  return sql;
}

constexpr const char* kBeliefColumns =
    "id, type, name, value, uncertainty, parent, children, wp, source_robot, revision, observations, frame, first_seq, last_seq, image, "
    "source_id, source_revision, source_transform, transform_sigma_m, transform_sigma_rad";
constexpr const char* kFrameColumns = "seq, wps_in, added, merged, removed, belief_count, committed_at";

}  // namespace

// ---- the connection and its statements --------------------------------------

struct BeliefDb::Impl {
  std::string path, robot;
  DbHandle db;
  Stmt begin_write, begin_read, commit, rollback;
  Stmt upsert, remove, save_state, add_frame, upsert_adopted;
  Stmt select_beliefs, select_state, select_last_frame, select_frames, select_adopted;

  Error error(std::string_view what, int rc) const { return sql_error(path, what, db.get(), rc); }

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
    if (rc == SQLITE_ROW) return column_text(s->get(), 0);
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
      out += column_text(s->get(), 0);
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

  Result prepare_all() {
    struct Item {
      Stmt* stmt;
      std::string sql;
    };
    const std::string upsert_sql = fmt::format(
        "INSERT INTO beliefs(robot, {}) VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21) "
        "ON CONFLICT(id) DO UPDATE SET robot = excluded.robot, type = excluded.type, name = excluded.name, value = excluded.value, "
        "uncertainty = excluded.uncertainty, parent = excluded.parent, children = excluded.children, wp = excluded.wp, "
        "source_robot = excluded.source_robot, revision = excluded.revision, observations = excluded.observations, "
        "frame = excluded.frame, first_seq = excluded.first_seq, last_seq = excluded.last_seq, image = excluded.image, "
        "source_id = excluded.source_id, source_revision = excluded.source_revision, source_transform = excluded.source_transform, "
        "transform_sigma_m = excluded.transform_sigma_m, transform_sigma_rad = excluded.transform_sigma_rad",
        kBeliefColumns);
    const Item items[] = {
        {&begin_write, "BEGIN IMMEDIATE"},
        {&begin_read, "BEGIN DEFERRED"},
        {&commit, "COMMIT"},
        {&rollback, "ROLLBACK"},
        {&upsert, upsert_sql},
        {&remove, "DELETE FROM beliefs WHERE id = ?2 AND robot = ?1"},
        {&save_state,
         "UPDATE state SET next_id = ?1, has_last_seq = ?2, last_seq = ?3, world_frame_known = ?4, world_T_odom = ?5 WHERE one = 1"},
        {&add_frame, fmt::format("INSERT INTO frames({}) VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7)", kFrameColumns)},
        {&select_beliefs, fmt::format("SELECT {} FROM beliefs WHERE robot = ?1 ORDER BY id", kBeliefColumns)},
        {&select_state, "SELECT next_id, has_last_seq, last_seq, world_frame_known, world_T_odom FROM state WHERE one = 1"},
        {&select_last_frame, fmt::format("SELECT {} FROM frames ORDER BY n DESC LIMIT 1", kFrameColumns)},
        {&select_frames, fmt::format("SELECT {} FROM frames WHERE seq >= ?1 ORDER BY n", kFrameColumns)},
        {&upsert_adopted,
         "INSERT INTO adopted(source_robot, source_id, source_revision, into_id) VALUES(?1, ?2, ?3, ?4) "
         "ON CONFLICT(source_robot, source_id) DO UPDATE SET source_revision = excluded.source_revision, into_id = excluded.into_id"},
        {&select_adopted, "SELECT source_robot, source_id, source_revision, into_id FROM adopted ORDER BY source_robot, source_id"},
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

  // Reads and validates the header fields; creates the tables in a new file.
  Result open_schema(const DbOptions& options) {
    // Any read of a non-SQLite file fails here with SQLITE_NOTADB.
    auto tables = scalar("SELECT count(*) FROM sqlite_schema");
    if (!tables) {
      const int rc = sqlite3_extended_errcode(db.get());
      if (rc == SQLITE_NOTADB) return store_error(ErrorCode::Parse, path, "is not an SQLite database (SQLite: file is not a database)");
      if ((rc & 0xff) == SQLITE_CORRUPT)
        return store_error(ErrorCode::Parse, path, fmt::format("is damaged (SQLite: {})", sqlite3_errmsg(db.get())));
      return tables.error();
    }
    auto app = scalar("PRAGMA application_id");
    if (!app) return app.error();
    auto version = scalar("PRAGMA user_version");
    if (!version) return version.error();
    const bool fresh = *tables == "0" && *app == "0" && *version == "0";
    if (!fresh && *app != std::to_string(kApplicationId))
      return store_error(ErrorCode::Invalid, path,
                         fmt::format("is an SQLite database but not a WPCA belief store (application_id {}, {} tables)", *app, *tables));

    // WAL: readers never block the writer, a commit is one append to the log.
    auto mode = scalar("PRAGMA journal_mode = WAL");
    if (!mode) return mode.error();
    if (*mode != "wal" && *mode != "memory")
      return store_error(ErrorCode::Unsupported, path, fmt::format("cannot use WAL mode (journal_mode is '{}')", *mode));
    const char* sync = options.durability == Durability::PowerLoss ? "PRAGMA synchronous = FULL" : "PRAGMA synchronous = NORMAL";
    if (const int rc = exec(sync); rc != SQLITE_OK) return error("cannot set the durability", rc);
    if (const int rc = exec(fmt::format("PRAGMA cache_size = {}", -1024 * std::max(1, options.cache_mib))); rc != SQLITE_OK)
      return error("cannot set the cache size", rc);
    if (const int rc = exec(fmt::format("PRAGMA wal_autocheckpoint = {}", std::max(0, options.autocheckpoint_pages))); rc != SQLITE_OK)
      return error("cannot set the autocheckpoint", rc);

    if (fresh) {
      // Another process may create the same file at the same moment: look again under the write lock.
      if (const int rc = exec("BEGIN IMMEDIATE"); rc != SQLITE_OK) return error("cannot start creating the store", rc);
      auto again = scalar("SELECT count(*) FROM sqlite_schema");
      if (!again) {
        rollback_if_open();
        return again.error();
      }
      if (*again == "0") {
        int rc = exec(schema_sql());
        if (rc == SQLITE_OK) {
          auto insert = prepare("INSERT INTO meta(key, value) VALUES('format', ?1), ('robot', ?2), ('created_by', ?3)", false);
          if (!insert) {
            rollback_if_open();
            return insert.error();
          }
          const std::string created_by = fmt::format("wpca belief_db schema {}, SQLite {}", kSchemaVersion, sqlite3_libversion());
          sqlite3_bind_text(insert->get(), 1, kFormat, -1, SQLITE_STATIC);
          bind_text(insert->get(), 2, robot);
          bind_text(insert->get(), 3, created_by);
          rc = run(insert->get());
        }
        if (rc == SQLITE_OK || rc == SQLITE_DONE) {
          auto state = prepare("INSERT INTO state VALUES(1, 1, 0, 0, 0, ?1)", false);
          if (!state) {
            rollback_if_open();
            return state.error();
          }
          const std::vector<double> identity = pose_blob(Eigen::Isometry3d::Identity());
          bind_vector(state->get(), 1, identity);
          rc = run(state->get());
        }
        if (rc != SQLITE_OK && rc != SQLITE_DONE) {
          const Error e = error("cannot create the tables", rc);
          rollback_if_open();
          return e;
        }
      }
      if (const int rc = exec("COMMIT"); rc != SQLITE_OK) {
        const Error e = error("cannot commit the new tables", rc);
        rollback_if_open();
        return e;
      }
      version = scalar("PRAGMA user_version");
      if (!version) return version.error();
    }

    const int v = std::atoi(version->c_str());
    if (v > kSchemaVersion)
      return store_error(ErrorCode::Unsupported, path,
                         fmt::format("has schema version {}, newer than this build's {}: open it with a newer wpca", v, kSchemaVersion));
    if (v < 1) return store_error(ErrorCode::Invalid, path, fmt::format("has an unknown schema version {}", v));
    for (int from = v; from < kSchemaVersion; ++from)
      if (auto migrated = migrate(from); !migrated) return migrated;

    auto format = scalar("SELECT value FROM meta WHERE key = 'format'");
    if (!format) return format.error();
    if (*format != kFormat)
      return store_error(ErrorCode::Invalid, path, fmt::format("is not a WPCA belief store (format '{}', expected '{}')", *format, kFormat));
    auto owner = scalar("SELECT value FROM meta WHERE key = 'robot'");
    if (!owner) return owner.error();
    if (*owner != robot)
      return store_error(ErrorCode::Invalid, path, fmt::format("belongs to robot '{}', not to robot '{}'", *owner, robot));

    if (options.verify_on_open) {
      auto check = lines("PRAGMA quick_check");
      if (!check) return check.error();
      if (*check != "ok") return store_error(ErrorCode::Parse, path, fmt::format("is damaged: {}", check->substr(0, 500)));
    }
    return std::monostate{};
  }

  // Schema `from` -> `from + 1` in one transaction (another process may be
  // migrating the same file: the version is read again under the write lock).
  Result migrate(int from) const {
    const std::string step = fmt::format("schema {} to {}", from, from + 1);
    if (const int rc = exec("BEGIN IMMEDIATE"); rc != SQLITE_OK) return error("cannot start migrating " + step, rc);
    auto again = scalar("PRAGMA user_version");
    if (!again) {
      rollback_if_open();
      return again.error();
    }
    if (*again == std::to_string(from)) {
      const std::string sql = from == 1 ? migrate_v1_sql() : migrate_v2_sql();
      if (const int rc = exec(sql); rc != SQLITE_OK) {
        const Error e = error("cannot migrate " + step, rc);
        rollback_if_open();
        return e;
      }
    }
    if (const int rc = exec("COMMIT"); rc != SQLITE_OK) {
      const Error e = error("cannot commit the migration of " + step, rc);
      rollback_if_open();
      return e;
    }
    return std::monostate{};
  }

  Result bind_belief(const Belief& b) const {
    if (!b.provenance.transform.empty() && b.provenance.transform.size() != 16)
      return store_error(ErrorCode::Invalid, path,
                         fmt::format("belief {}: provenance.transform has {} numbers, not 0 or 16 (4x4 row-major)", b.id, b.provenance.transform.size()));
    sqlite3_stmt* s = upsert.get();
    int rc = SQLITE_OK;
    auto ok = [&](int r) {
      if (rc == SQLITE_OK) rc = r;
    };
    ok(sqlite3_bind_int64(s, 2, b.id));
    ok(sqlite3_bind_int(s, 3, static_cast<int>(b.type)));
    ok(bind_text(s, 4, b.name));
    ok(bind_vector(s, 5, b.value));
    ok(bind_vector(s, 6, b.uncertainty));
    ok(sqlite3_bind_int64(s, 7, b.parent));
    ok(bind_vector(s, 8, b.children));
    ok(bind_text(s, 9, b.wp));
    ok(bind_text(s, 10, b.source_robot));
    ok(sqlite3_bind_int64(s, 11, b.revision));
    ok(sqlite3_bind_int64(s, 12, b.observations));
    ok(sqlite3_bind_int(s, 13, static_cast<int>(b.frame)));
    ok(bind_u64(s, 14, b.first_seq));
    ok(bind_u64(s, 15, b.last_seq));
    ok(bind_vector(s, 16, b.image));
    ok(sqlite3_bind_int64(s, 17, b.provenance.source_id));
    ok(sqlite3_bind_int64(s, 18, b.provenance.source_revision));
    ok(bind_vector(s, 19, b.provenance.transform));
    ok(sqlite3_bind_double(s, 20, b.provenance.transform_sigma_m));
    ok(sqlite3_bind_double(s, 21, b.provenance.transform_sigma_rad));
    if (rc != SQLITE_OK) return error(fmt::format("cannot bind belief {}", b.id), rc);
    return std::monostate{};
  }

  Expected<Belief> read_belief(sqlite3_stmt* s) const {
    Belief b;
    b.id = column_u32(s, 0);
    const auto type = sqlite3_column_int64(s, 1);
    const auto frame = sqlite3_column_int64(s, 11);
    if (type < 0 || type >= kBeliefTypeCount || (frame != 0 && frame != 1))
      return store_error(ErrorCode::Parse, path, fmt::format("belief {} has a bad type {} or frame {}", b.id, type, frame));
    b.type = static_cast<BeliefType>(type);
    b.name = column_text(s, 2);
    b.parent = column_u32(s, 5);
    b.wp = column_text(s, 7);
    b.source_robot = column_text(s, 8);
    b.revision = column_u32(s, 9);
    b.observations = column_u32(s, 10);
    b.frame = static_cast<Frame>(frame);
    b.first_seq = column_u64(s, 12);
    b.last_seq = column_u64(s, 13);
    if (!column_vector(s, 3, b.value) || !column_vector(s, 4, b.uncertainty) || !column_vector(s, 6, b.children) ||
        !column_vector(s, 14, b.image) || !column_vector(s, 17, b.provenance.transform))
      return store_error(ErrorCode::Parse, path, fmt::format("belief {} has a BLOB of a bad length", b.id));
    b.provenance.source_id = column_u32(s, 15);
    b.provenance.source_revision = column_u32(s, 16);
    b.provenance.transform_sigma_m = sqlite3_column_double(s, 18);
    b.provenance.transform_sigma_rad = sqlite3_column_double(s, 19);
    return b;
  }

  static FrameRecord read_frame(sqlite3_stmt* s) {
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
  Result write_frame(const std::vector<Belief>& upserts, const std::vector<BeliefId>& removed, const StoreState& state,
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

  Result write_adopted(const std::vector<AdoptedRecord>& adopted) const {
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

  Expected<Loaded> read_all() const {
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
    return out;
  }
};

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
  if (auto written = db.write_frame(upserts, removed, state, frame); !written) {
    db.rollback_if_open();
    Error e = written.error();
    e.message = fmt::format("{} (frame {} rolled back)", e.message, frame.seq);
    return e;
  }
  if (const int rc = db.run(db.commit.get()); rc != SQLITE_DONE) {
    const Error e = db.error(fmt::format("frame {}: cannot commit", frame.seq), rc);
    db.rollback_if_open();
    return e;
  }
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
  auto written = db.write_frame(upserts, removed, state, frame);
  if (written) written = db.write_adopted(adopted);
  if (!written) {
    db.rollback_if_open();
    Error e = written.error();
    e.message = fmt::format("{} (adoption at frame {} rolled back)", e.message, frame.seq);
    return e;
  }
  if (const int rc = db.run(db.commit.get()); rc != SQLITE_DONE) {
    const Error e = db.error(fmt::format("adoption at frame {}: cannot commit", frame.seq), rc);
    db.rollback_if_open();
    return e;
  }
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
