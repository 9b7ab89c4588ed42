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
#include <memory>
#include <string>
#include <vector>

#include "wpca/beliefs/belief.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/nodes/nodes.hpp"

namespace wpca::nodes {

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
  std::size_t bytes = 0;           // the set's size as sharing::encoded_size counts it, images included
  double seconds = 0.0;            // request to last chunk
};

struct FetchOptions {
  std::string query = "*";
  bool with_images = true;
  std::size_t beliefs_per_chunk = 0;  // 0: the peer's default
  std::size_t window = 0;
  std::chrono::milliseconds timeout{60000};  // the whole transfer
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

  struct Impl;

 private:
  explicit FleetNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Networks without multicast (issue 10 §1): every DDS participant this
// process creates afterwards registers with Fast DDS's Discovery Server at
// "HOST[:PORT]" (port 11811 by default) instead of multicast discovery.
[[nodiscard]] Expected<std::string> use_discovery_server(const std::string& address);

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
