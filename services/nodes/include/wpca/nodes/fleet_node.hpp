#pragma once
// Fleet sharing over DDS (issue 10, thesis §5.5): a robot's membership in the
// fleet. It announces the robot once a second on wpca/fleet (in its own
// partition, wpca/<robot>), keeps the table of peers it hears (alive, gone,
// back), serves its belief set to a peer that asks (whole or by shape query,
// in bounded chunks with credit-based flow control) and fetches a peer's.
// Every sample from the fleet is checked against the partition its writer
// writes in (the ownership rule, idl/README.md "Partitions"); a sample
// claiming another robot is dropped and counted. No DDS type appears here.

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "wpca/beliefs/belief.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/nodes/node_options.hpp"

namespace wpca::nodes {

class BeliefsNode;  // wpca/nodes/beliefs_node.hpp

// What a robot says about itself in its heartbeat.
struct RobotState {
  std::string program;
  std::string goal, plan, state;
  std::uint64_t last_cycle = 0;
  std::size_t belief_count = 0;
  bool world_frame_known = false;
  bool done = false;
  std::string message;
};

struct PeerInfo {
  std::string robot;
  RobotState state;
  std::uint32_t pid = 0;
  std::string host;
  std::uint64_t heartbeat = 0;  // counts up in each run of the peer
  bool alive = false;
  double silent_s = 0.0;        // since its last heartbeat
  int comebacks = 0;            // how often it was gone and came back
  // The figures of the fleet's own events (FleetEvent::detail), for anyone
  // who reports the same outage later (FleetSync, blocked in a fetch):
  double gone_silent_s = 0.0;   // the silence after which it was last declared gone
  double last_outage_s = 0.0;   // its last outage, from the heartbeat before it to the one after
};

struct FleetEvent {
  enum class Kind { Joined, Gone, Back };
  Kind kind = Kind::Joined;
  std::string robot;
  std::string detail;  // e.g. "silent for 3.0 s"
};
[[nodiscard]] const char* fleet_event_name(FleetEvent::Kind kind);

struct FleetOptions {
  std::chrono::milliseconds heartbeat{1000};
  std::chrono::milliseconds gone_after{3000};  // three missed heartbeats
  // Serving: chunk bounds and the window of chunks in flight, unless the request says.
  std::size_t beliefs_per_chunk = 1000;
  std::size_t max_chunk_bytes = 4u << 20;
  std::size_t window = 8;
  // A transfer with no progress for this long failed (a peer killed mid-transfer).
  std::chrono::milliseconds transfer_timeout{5000};
  // How long to wait for the peer's endpoints before a request.
  std::chrono::milliseconds discovery_timeout{10000};
};

// A belief set received whole from a peer (validated: every belief passed
// sharing::validate_foreign for the peer's partition).
struct ReceivedSet {
  std::string peer;
  std::uint64_t request_id = 0;
  std::vector<beliefs::Belief> beliefs;
  bool world_frame_known = false;  // the peer's world frame: its beliefs are in it
  std::size_t chunks = 0;
  std::size_t bytes = 0;           // the set received: sharing::encoded_size of each belief, and each pixel byte once
  double seconds = 0.0;            // request to last chunk
  // Fetched without images: the IMAGE2 beliefs whose pixels the peer
  // withheld. They are not in `beliefs` (an IMAGE2 without its pixels is no
  // belief to validate or adopt), only counted here.
  std::size_t images_withheld = 0;
  // With images: the IMAGE2 pixels that crossed the wire, and those the
  // peer did not send again because FetchOptions::images_known held them.
  std::size_t images_received = 0, images_reused = 0;
};

// The pixels of a peer's IMAGE2 belief that the requester holds from an
// earlier fetch (FleetSync keeps them per peer).
struct KnownImage {
  std::uint32_t revision = 0;
  std::shared_ptr<const std::vector<std::uint8_t>> rgb;
};

struct FetchOptions {
  std::string query = "*";
  bool with_images = true;  // false: IMAGE2 pixels stay with the peer (ReceivedSet::images_withheld)
  std::size_t beliefs_per_chunk = 0;  // 0: the peer's default
  std::size_t window = 0;
  std::chrono::milliseconds timeout{60000};  // the whole transfer
  // With images: pixels the requester holds, by belief id. The peer does not
  // send an image again at the revision (and size) given here; fetch puts
  // these pixels back before validation, so the set is whole either way.
  std::map<beliefs::BeliefId, KnownImage> images_known;
};

class FleetNode {
 public:
  // The belief set this robot serves for a query (with IMAGE2 pixels), or an
  // Error that the requester receives (e.g. the query does not parse).
  using Provider = std::function<Expected<std::vector<beliefs::Belief>>(const std::string& query)>;

  // options.robot_id empty: an observer (`wpca fleet`): it neither announces
  // nor serves, and reads every robot's partition.
  [[nodiscard]] static Expected<std::unique_ptr<FleetNode>> start(const NodeOptions& options, const FleetOptions& fleet = {},
                                                                  Provider provider = {},
                                                                  std::function<void(const FleetEvent&)> on_event = {});
  ~FleetNode();
  FleetNode(const FleetNode&) = delete;
  FleetNode& operator=(const FleetNode&) = delete;

  // What the next heartbeat says.
  void update(const RobotState& state);
  // Everyone heard since the start, alive or gone, by name (not this robot).
  [[nodiscard]] std::vector<PeerInfo> peers() const;
  // Blocks until the peer's whole set has arrived and passed validation, or
  // the transfer failed (the peer is gone, stopped sending, sent something
  // invalid); nothing partial is ever returned.
  [[nodiscard]] Expected<ReceivedSet> fetch(const std::string& peer, const FetchOptions& options = {});
  // Samples dropped because their robot field did not match their writer's partition.
  [[nodiscard]] std::size_t ownership_drops() const;
  // Transfers served to completion / given up (for logs and tests).
  [[nodiscard]] std::size_t transfers_served() const;
  // Why DDS Security may keep this node from participants discovery found
  // (refused authentication, security on one side only), as a sentence
  // naming the likely cause; empty when nothing was kept apart.
  [[nodiscard]] std::string refusal_hint() const;

  struct Impl;

 private:
  explicit FleetNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// A robot's store kept in step with the fleet (issue 11 §3): every peer that
// knows its world frame is fetched when it joins, when it comes back after an
// outage, when its belief count changes and every `period`, and its set is
// adopted (BeliefsNode::adopt). One world frame for the fleet (as after
// `wpca run --join`): the identity transform with `sigma_m` / `sigma_rad`.
// A failed fetch is retried after `retry`; the adoption ledger makes a set
// adopted twice a no-op, so an outage loses and duplicates nothing. Images
// (the world-frame image of a real store) are fetched once per revision:
// the sync keeps each peer's pixels and names them in the next request, and
// forgets them when the peer restarts.
struct SyncOptions {
  std::chrono::milliseconds period{10000};
  std::chrono::milliseconds retry{2000};
  double sigma_m = 0.02, sigma_rad = 0.035;  // 2 cm, 2°
  // Small chunks, few in flight: a slow or lossy link keeps carrying heartbeats between them.
  FetchOptions fetch{"*", true, 50, 2, std::chrono::milliseconds{60000}, {}};
};

struct SyncEvent {
  enum class Kind { Fetching, Synced, Failed, Outage, Recovered };
  Kind kind = Kind::Synced;
  std::string peer;
  std::string detail;
  std::size_t received = 0, added = 0, merged = 0, skipped = 0;  // Synced
  std::size_t images_received = 0, images_reused = 0;            // Synced: pixels fetched / held from before
  std::size_t bytes = 0;                                         // Synced: what crossed the wire (ReceivedSet::bytes)
};
[[nodiscard]] const char* sync_event_name(SyncEvent::Kind kind);

struct PeerSyncStatus {
  std::string peer;
  std::size_t syncs = 0, failures = 0, outages = 0;
  std::size_t added = 0, merged = 0;  // over every sync
  std::size_t images_received = 0, images_reused = 0;
  bool in_sync = false;               // the last fetch was adopted and the peer has not changed since
};

class FleetSync {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<FleetSync>> start(FleetNode& fleet, BeliefsNode& beliefs, const SyncOptions& options = {},
                                                                  std::function<void(const SyncEvent&)> on_event = {});
  ~FleetSync();  // stops the worker; the nodes must outlive it
  FleetSync(const FleetSync&) = delete;
  FleetSync& operator=(const FleetSync&) = delete;
  [[nodiscard]] std::vector<PeerSyncStatus> status() const;
  struct Impl;

 private:
  explicit FleetSync(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Networks without multicast (issue 10 §1): every DDS participant this
// process creates afterwards registers with Fast DDS's Discovery Server at
// "HOST[:PORT]" (port 11811 by default) instead of multicast discovery.
[[nodiscard]] Expected<std::string> use_discovery_server(const std::string& address);

// DDS Security (issue 11) for every participant this process creates
// afterwards: authenticated as `member` of the fleet in `fleet_dir` (made by
// `wpca fleet init`), or, when `member` is empty, as the participant's robot
// (the tools: `operator`). Returns a line saying so; the error names what is
// wrong with the folder. Warns on stderr when the member's certificate
// expires within 7 days or is revoked.
[[nodiscard]] Expected<std::string> use_security(const std::string& fleet_dir, const std::string& member = {});
// Every sample over UDP, none through shared memory (network namespaces, captures).
void use_udp_only();

// A Discovery Server (`wpca fleet serve`): runs until `stop` turns true.
class DiscoveryServer {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<DiscoveryServer>> start(const std::string& listen_address);
  ~DiscoveryServer();
  DiscoveryServer(const DiscoveryServer&) = delete;
  DiscoveryServer& operator=(const DiscoveryServer&) = delete;
  [[nodiscard]] const std::string& address() const { return address_; }
  // Participants that registered with it so far (clients and servers).
  [[nodiscard]] std::size_t clients() const;
  struct Impl;

 private:
  DiscoveryServer(std::unique_ptr<Impl> impl, std::string address);
  std::unique_ptr<Impl> impl_;
  std::string address_;
};

}  // namespace wpca::nodes
