// The belief store's tables, their versions and the migrations between
// them (persistence_impl.hpp).
#include "persistence_impl.hpp"

#include <algorithm>
#include <cstdlib>
#include <iterator>
#include <utility>

#include <fmt/ranges.h>

#include "wpca/beliefs/belief.hpp"

namespace wpca::beliefs {

using namespace db;

namespace {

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

// Schema 7: the floor map (thesis §5.3; StoreState::floor_map), one
// FloorMap::serialise() blob ("WPFM", version, cell size, grid, checksum) in
// a table of its own, so that a frame that leaves the map as it was writes
// none of it (a state column would be rewritten with the state row every
// frame). No row: an empty map (a new or a migrated store).
constexpr const char* kFloorMapTable = R"sql(CREATE TABLE floor_map(
  one INTEGER PRIMARY KEY CHECK(one = 1),
  map BLOB NOT NULL);
)sql";

// Schema 5: the origins ("robot#id") of the other beliefs whose evidence is
// fused into a belief (Belief::contributors), one per line.
constexpr const char* kContributorsColumn = "contributors TEXT NOT NULL DEFAULT ''";

// The beliefs table under `name`: its type CHECK follows kBeliefTypeCount,
// so a new belief type is a new schema version. Schemas 3 and 4 had no
// contributors (the 2 -> 3 rebuild makes the table of schema 3).
std::string beliefs_table_sql(const char* name, bool with_contributors = true) {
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
  {3}{4});
)sql",
                     kU32, kBeliefTypeCount - 1, name, fmt::join(provenance_columns(), ",\n  "),
                     with_contributors ? fmt::format(",\n  {}", kContributorsColumn) : "");
}

// Schema 4: the belief types as a table, named as idl/wpca.idl spells them
// (BELIEF_PLANE, ...), with the numbers of their flat value (0: as declared,
// or 2 or 22 for an IMAGE2), so that SQL readers decode `value` without the
// C++ (belief_values.hpp has the layouts). Filled from the one list of
// types; a new belief type is a new schema version (the beliefs' type CHECK).
std::string belief_types_sql() {
  std::string sql =
      "CREATE TABLE belief_types(\n  type INTEGER PRIMARY KEY,\n  name TEXT NOT NULL UNIQUE,\n  idl_name TEXT NOT NULL UNIQUE,\n"
      "  value_numbers INTEGER NOT NULL);\n";
  for (int t = 0; t < kBeliefTypeCount; ++t) {
    const auto type = static_cast<BeliefType>(t);
    sql += fmt::format("INSERT INTO belief_types VALUES({}, '{}', '{}', {});\n", t, type_name(type), idl_type_name(type), flat_size(type));
  }
  return sql;
}

}  // namespace

std::string db::schema_sql() {
  return fmt::format(R"sql(
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE state(
  one INTEGER PRIMARY KEY CHECK(one = 1),
  next_id INTEGER NOT NULL CHECK(next_id {0}),
  has_last_seq INTEGER NOT NULL CHECK(has_last_seq IN (0, 1)),
  last_seq INTEGER NOT NULL,
  world_frame_known INTEGER NOT NULL CHECK(world_frame_known IN (0, 1)),
  world_T_odom BLOB NOT NULL CHECK(length(world_T_odom) = 128),
  localization BLOB CHECK(localization IS NULL OR length(localization) = 88));
{1}{4}{5}{6}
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
                     kU32, beliefs_table_sql("beliefs"), kApplicationId, BeliefDb::kSchemaVersion, kAdoptedTable, belief_types_sql(),
                     kFloorMapTable);
}

namespace {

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
  std::string sql = beliefs_table_sql("beliefs_v3", false);
  sql += fmt::format("INSERT INTO beliefs_v3({0}) SELECT {0} FROM beliefs;\n", columns);
  sql += "DROP TABLE beliefs;\nALTER TABLE beliefs_v3 RENAME TO beliefs;\nPRAGMA user_version = 3;\n";
  return sql;
}

// Version 3 -> 4 (run inside BEGIN IMMEDIATE): the belief_types table; the
// rows are untouched (the flat layout of every type is the same).
std::string migrate_v3_sql() { return belief_types_sql() + "PRAGMA user_version = 4;\n"; }

// Version 4 -> 5 (run inside BEGIN IMMEDIATE): the contributors of each
// belief (fleet sharing, issue 22 §2); a belief of an older store has none
// but its source robot.
std::string migrate_v4_sql() { return fmt::format("ALTER TABLE beliefs ADD COLUMN {};\nPRAGMA user_version = 5;\n", kContributorsColumn); }

// Version 5 -> 6 (run inside BEGIN IMMEDIATE): the pose filter's memory
// (landmark localization, issue 23 §2); NULL in an older store: the filter
// starts from the pose belief's covariance.
std::string migrate_v5_sql() {
  return "ALTER TABLE state ADD COLUMN localization BLOB CHECK(localization IS NULL OR length(localization) = 88);\nPRAGMA user_version = 6;\n";
}

// Version 6 -> 7 (run inside BEGIN IMMEDIATE): the floor map's table,
// empty (the map of a store older than 7 was never saved: it starts empty);
// the beliefs and the state row are untouched.
std::string migrate_v6_sql() { return std::string(kFloorMapTable) + "PRAGMA user_version = 7;\n"; }

// The migrations, by the version they start from.
using Migration = std::string (*)();
constexpr Migration kMigrations[] = {nullptr, migrate_v1_sql, migrate_v2_sql, migrate_v3_sql, migrate_v4_sql, migrate_v5_sql, migrate_v6_sql};
static_assert(std::size(kMigrations) == BeliefDb::kSchemaVersion, "one migration to each schema version");

}  // namespace

BeliefDb::Result BeliefDb::Impl::open_schema(const DbOptions& options) {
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
        auto state = prepare("INSERT INTO state VALUES(1, 1, 0, 0, 0, ?1, NULL)", false);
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
BeliefDb::Result BeliefDb::Impl::migrate(int from) const {
  const std::string step = fmt::format("schema {} to {}", from, from + 1);
  if (const int rc = exec("BEGIN IMMEDIATE"); rc != SQLITE_OK) return error("cannot start migrating " + step, rc);
  auto again = scalar("PRAGMA user_version");
  if (!again) {
    rollback_if_open();
    return again.error();
  }
  if (*again == std::to_string(from)) {
    const std::string sql = kMigrations[static_cast<std::size_t>(from)]();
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


}  // namespace wpca::beliefs
