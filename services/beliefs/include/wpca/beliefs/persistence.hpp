#pragma once
// Persistence of the belief store (thesis §3.6.5: "beliefs are stored on
// disk"; Appendix A.1): one SQLite file per robot, written one transaction
// per perception frame, so a restarted store resumes with every committed
// belief. SQLite stays inside persistence.cpp; this header only needs the
// Belief value type.
//
// Durability (DbOptions::durability): the file is in WAL mode. With the
// default Durability::Process (synchronous=NORMAL) a commit() that returned
// is in the WAL file in the OS page cache: it survives kill -9 / a crash of
// the process, but the last few frames may be lost on power loss or a kernel
// crash (the database is still consistent then: it rolls back to an earlier
// commit, never to a torn one). Durability::PowerLoss (synchronous=FULL)
// fsyncs the WAL on every commit, so a returned commit also survives power
// loss, at the price of one fsync per frame.
//
// Not thread-safe: one thread at a time per BeliefDb. Several processes may
// open the same file (a reader such as `wpca beliefs --json` while the robot
// runs); writers are serialized by SQLite's lock (busy timeout 5 s).

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/beliefs/belief.hpp"
#include "wpca/core/expected.hpp"

namespace wpca::beliefs {

// StoreState, the store's own state beside its beliefs (saved with every
// frame), is in belief.hpp.

// One row of the replay log: what one commit (one frame) did.
struct FrameRecord {
  std::uint64_t seq = 0;  // the cycle's sequence number (several commits may share one)
  std::uint32_t wps_in = 0;  // WPs perception delivered
  std::uint32_t added = 0, merged = 0, removed = 0;
  std::uint32_t belief_count = 0;  // beliefs in the store after the frame
  std::int64_t committed_at_ms = 0;  // Unix time, given by the caller (the db reads no clock: runs stay repeatable)

  friend bool operator==(const FrameRecord&, const FrameRecord&) = default;
};

enum class Durability : std::uint8_t {
  Process,    // WAL + synchronous=NORMAL: survives a process crash or kill -9, not power loss
  PowerLoss,  // WAL + synchronous=FULL: one fsync per commit, survives power loss too
};

struct DbOptions {
  Durability durability = Durability::Process;
  // PRAGMA quick_check when the file is opened: finds a truncated or
  // damaged file at once instead of at the first read of the bad page.
  // Reads the whole file (about 70 ms for 100k beliefs; open() without it: 1 ms).
  bool verify_on_open = true;
  // SQLite's page cache for this connection (allocated as pages are used).
  // A 100k-belief store is about 25 MB: with the whole file cached a random
  // upsert reads no page from the OS (SQLite's default is 2 MiB).
  int cache_mib = 64;
  // The commit that takes the WAL past this many pages (4 KiB) copies them
  // into the database file (SQLite's autocheckpoint). 0: only checkpoint()
  // does, and the WAL grows until it is called.
  int autocheckpoint_pages = 1000;
};

// What load() returns: everything a restarted store needs.
struct Loaded {
  std::string robot;
  std::vector<Belief> beliefs;  // ordered by id
  StoreState state;
  std::optional<FrameRecord> last_frame;  // the last commit's record; none in a new store
  std::vector<AdoptedRecord> adopted;     // the adoption ledger, by (source robot, source id)
  // Schema 7: a floor map blob that FloorMap::deserialise refuses (damaged
  // on disk) leaves state.floor_map empty and says here what is wrong, naming
  // the file; everything else is loaded. A store that resumes from this must
  // refuse (BeliefsNode::start does), as for any other damaged state; a reader
  // (`wpca beliefs --db`) shows the beliefs and warns.
  std::optional<Error> floor_map_error;
};

struct JsonOptions {
  int indent = 2;  // -1: one line
};

class BeliefDb {
 public:
  using Result = Expected<std::monostate>;

  // Bumped when the tables change; a file with a newer version is refused.
  // 2: provenance of adopted beliefs and the adoption ledger; 3: the CYLINDER
  // belief type (the beliefs' type CHECK); 4: the belief_types table (the
  // types by their IDL names, with their value sizes); 5: contributors; 6:
  // the state's localization (the pose filter's memory); 7: the floor map
  // (table floor_map, one FloorMap::serialise() blob). An older file is
  // migrated on open (1 -> 2: ALTER TABLE ADD COLUMN with defaults; 2 -> 3:
  // the beliefs table rebuilt; 3 -> 4: belief_types created, rows untouched;
  // 6 -> 7: floor_map created empty, rows untouched).
  static constexpr int kSchemaVersion = 7;

  // Creates the file (and its tables) or opens an existing belief store of
  // `robot_id`. ":memory:" gives a private in-memory store. Refuses a file
  // that is not SQLite, an SQLite file that is not a belief store, a store of
  // another robot, a newer schema version and (verify_on_open) a damaged file.
  [[nodiscard]] static Expected<BeliefDb> open(const std::string& path, const std::string& robot_id, const DbOptions& options = {});

  // An existing belief store file, whichever robot's it is (meta 'robot'):
  // for readers such as `wpca beliefs --db FILE`. Never creates a file.
  [[nodiscard]] static Expected<BeliefDb> open_existing(const std::string& path, const DbOptions& options = {});

  BeliefDb(BeliefDb&&) noexcept;
  BeliefDb& operator=(BeliefDb&&) noexcept;
  BeliefDb(const BeliefDb&) = delete;
  BeliefDb& operator=(const BeliefDb&) = delete;
  ~BeliefDb();  // closes the file (checkpoints the WAL)

  // One frame, one transaction: upserts (insert or replace by id), deletes
  // `removed`, saves `state` and appends `frame` to the replay log. All or
  // nothing: on any error the file is as before the call. An id both upserted
  // and removed is an error. Removing an id that is not stored is not.
  [[nodiscard]] Result commit(const std::vector<Belief>& upserts, const std::vector<BeliefId>& removed, const StoreState& state,
                              const FrameRecord& frame);

  // An adoption of a peer's set (BeliefStore::adopt, AdoptReport) as one
  // transaction: what commit() writes plus the ledger entries (upserted by
  // (source robot, source id)). All or nothing, like commit().
  [[nodiscard]] Result commit_adoption(const std::vector<Belief>& upserts, const std::vector<BeliefId>& removed, const StoreState& state,
                                       const std::vector<AdoptedRecord>& adopted, const FrameRecord& frame);

  [[nodiscard]] Expected<Loaded> load() const;

  // The replay log, oldest first: every commit whose seq >= from_seq.
  [[nodiscard]] Expected<std::vector<FrameRecord>> frames(std::uint64_t from_seq = 0) const;

  // Copies the WAL into the database file and empties it (PRAGMA
  // wal_checkpoint(TRUNCATE)): for an idle moment, e.g. while the robot
  // moves, so that frames do not pay for autocheckpoints. Readers of other
  // connections that are still open can make it copy only part of the WAL.
  [[nodiscard]] Result checkpoint();

  // PRAGMA integrity_check's text: "ok" for a sound file.
  [[nodiscard]] Expected<std::string> integrity_check() const;

  // `wpca beliefs --json`: {"format":"wpca-beliefs","version":1,"robot":…,
  // "beliefs":[…],"state":{…},"last_frame":{…}|null}. Non-finite numbers are
  // the strings "inf", "-inf", "nan"; images appear as their byte count only.
  [[nodiscard]] static Result export_json(const Loaded& loaded, std::ostream& out, const JsonOptions& options = {});

  [[nodiscard]] const std::string& path() const;
  [[nodiscard]] const std::string& robot_id() const;

 private:
  struct Impl;
  explicit BeliefDb(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace wpca::beliefs
