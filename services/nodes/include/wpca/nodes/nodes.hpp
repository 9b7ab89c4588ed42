#pragma once
// The thin DDS adapters around the service libraries (DESIGN.md §2-§3):
// sensor (frames out), perception (frames in, WP sets out), beliefs (WP sets
// and proposals in; beliefs, updates and query replies out) and a query
// client. Each node owns its participant and one worker thread; destroying
// it stops the thread and deletes the participant. No DDS type appears here:
// the libraries and the `wpca` command stay free of Fast DDS headers.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "wpca/beliefs/belief.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/perception/perception.hpp"

namespace wpca::sensor {
class FrameSource;
}
namespace wpca::beliefs {
class BeliefStore;
class BeliefDb;
}  // namespace wpca::beliefs

namespace wpca::nodes {

struct NodeOptions {
  int domain_id = 0;
  std::string robot_id = "symmbot";
};

// --- sensor -----------------------------------------------------------------

struct SensorOptions {
  // Lockstep (DESIGN.md §3): publish frame k, wait until the belief store
  // acknowledges seq k, then publish k+1. Without an ack in `ack_timeout`
  // the frame is sent again (a restarted store or perception picks it up).
  std::chrono::milliseconds ack_timeout{5000};
  int max_resends = 60;  // then the sensor gives up with an error
  bool lockstep = true;  // false: publish every `period` without waiting
  std::chrono::milliseconds period{100};
};

struct SensorProgress {
  std::uint64_t seq = 0;
  std::size_t index = 0, total = 0;
  int resends = 0;
};

class SensorNode {
 public:
  // Frames get seq 1, 2, ... in the source's order. Frames the store has
  // already acknowledged (its last BeliefUpdate, transient-local) are skipped.
  [[nodiscard]] static Expected<std::unique_ptr<SensorNode>> start(const NodeOptions& options, std::unique_ptr<sensor::FrameSource> source,
                                                                   const SensorOptions& sensor = {},
                                                                   std::function<void(const SensorProgress&)> on_frame = {});
  ~SensorNode();
  SensorNode(const SensorNode&) = delete;
  SensorNode& operator=(const SensorNode&) = delete;
  // Blocks until every frame is acknowledged (or sent, without lockstep), the
  // source fails, or `stop` turns true. The Error says why it stopped early.
  [[nodiscard]] Expected<std::size_t> wait_done(const std::function<bool()>& stop = {});

  struct Impl;

 private:
  explicit SensorNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// --- perception -------------------------------------------------------------

struct PerceptionProgress {
  std::uint64_t seq = 0;
  std::size_t planes = 0, lines = 0, points = 0;
  bool world_frame = false;
  std::string rejected;  // non-empty: the frame was refused, and why
};

class PerceptionNode {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<PerceptionNode>> start(const NodeOptions& options, const perception::PerceptionConfig& config = {},
                                                                       std::function<void(const PerceptionProgress&)> on_frame = {});
  ~PerceptionNode();
  PerceptionNode(const PerceptionNode&) = delete;
  PerceptionNode& operator=(const PerceptionNode&) = delete;

  struct Impl;

 private:
  explicit PerceptionNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// --- beliefs ----------------------------------------------------------------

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
  // Non-empty when the node stopped on a fatal error (e.g. the database failed).
  [[nodiscard]] std::string failure() const;

  struct Impl;

 private:
  explicit BeliefsNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// --- query client -----------------------------------------------------------

struct QueryReply {
  int error = 0;  // wpca::msg::QueryError
  std::string error_name;  // "QUERY_OK", "QUERY_SYNTAX", ...
  std::string error_message;
  std::string robot;
  std::size_t total_matches = 0;
  std::vector<beliefs::Belief> matches;
};

class QueryClient {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<QueryClient>> create(int domain_id, std::string client_id = {});
  ~QueryClient();
  QueryClient(const QueryClient&) = delete;
  QueryClient& operator=(const QueryClient&) = delete;
  // Waits for a store (matched endpoints), sends, waits for the reply with
  // this client's id and request id. `robot` empty: the first store to answer.
  [[nodiscard]] Expected<QueryReply> query(const std::string& text, const std::string& robot = {},
                                           std::chrono::milliseconds timeout = std::chrono::seconds(10), std::uint32_t max_results = 0);

  struct Impl;

 private:
  explicit QueryClient(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace wpca::nodes
