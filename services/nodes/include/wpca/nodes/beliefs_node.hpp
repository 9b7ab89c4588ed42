#pragma once
// The belief store as a DDS service (DESIGN.md §3): WP sets and proposals
// in; beliefs, belief updates and query replies out, each frame committed to
// the store's database (when it has one) before its beliefs are published.
// No DDS type (and no SQLite type) appears here.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "wpca/beliefs/belief.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/nodes/node_options.hpp"

namespace wpca::beliefs {
class BeliefDb;
}

namespace wpca::nodes {

struct BeliefsProgress {
  std::uint64_t seq = 0;
  std::size_t wps_in = 0, added = 0, merged = 0, removed = 0, updated = 0, total = 0;
  bool world_frame_known = false;
  bool duplicate = false;  // a frame already committed (a resend after a restart)
  std::string rejected;    // non-empty: a sample was refused, and why (nothing changed)
};

class BeliefsNode {
 public:
  // `db` may be empty (beliefs in memory only). With a db, the store is first
  // restored from it (every committed belief); each frame is committed in one
  // transaction before its beliefs are published.
  [[nodiscard]] static Expected<std::unique_ptr<BeliefsNode>> start(const NodeOptions& options, std::unique_ptr<beliefs::BeliefStore> store,
                                                                    std::unique_ptr<beliefs::BeliefDb> db,
                                                                    std::function<void(const BeliefsProgress&)> on_frame = {});
  ~BeliefsNode();
  BeliefsNode(const BeliefsNode&) = delete;
  BeliefsNode& operator=(const BeliefsNode&) = delete;

  // The last frame committed (0: none yet).
  [[nodiscard]] std::uint64_t last_seq() const;
  // A copy of the store's beliefs (for export on exit).
  [[nodiscard]] std::vector<beliefs::Belief> snapshot() const;
  // The beliefs matching a shape query ("*": all), with IMAGE2 pixels: what
  // the fleet node serves to a peer (issue 10 §2).
  [[nodiscard]] Expected<std::vector<beliefs::Belief>> belief_set(const std::string& query) const;
  // Adopts a peer's belief set (BeliefStore::adopt) and commits it in one
  // transaction (BeliefDb::commit_adoption); then publishes what changed. On
  // an error nothing changed, in memory or on disk.
  [[nodiscard]] Expected<beliefs::AdoptReport> adopt(const std::vector<beliefs::Belief>& set, const beliefs::Adoption& how);
  // Non-empty when the node stopped on a fatal error (e.g. the database failed).
  [[nodiscard]] std::string failure() const;
  // The store's state (world_T_odom once the world frame is known).
  [[nodiscard]] beliefs::StoreState state() const;
  // A copy of the store's floor map (thesis §5.3, for the map files on exit).
  [[nodiscard]] mapping::FloorMap floor_map() const;
  // Whether the store holds the last frame's world-frame candidate, which
  // lives in memory only (not in the database) until a cycle adopts or drops
  // it: a run saved now and resumed would lose it (wpca run pauses after it).
  [[nodiscard]] bool world_frame_pending() const;

  struct Impl;

 private:
  explicit BeliefsNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace wpca::nodes
