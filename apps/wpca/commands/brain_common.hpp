#pragma once
// What the DDS commands of beliefs share (thesis §3.6.4-§3.6.5; DESIGN.md §3):
// `wpca replay`, `wpca service sensor|perception|beliefs`, `wpca beliefs`,
// `wpca query`. Option groups (each command holds its own), the pieces they
// assemble and how beliefs are printed.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "wpca/beliefs/belief.hpp"
#include "wpca/beliefs/persistence.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/nodes/beliefs_node.hpp"
#include "wpca/nodes/query_client.hpp"
#include "wpca/nodes/sensor_node.hpp"
#include "wpca/perception/perception.hpp"
#include "wpca/sensor/source.hpp"

namespace wpca::app {

inline constexpr const char* kDefaultStore = "wpca-beliefs.sqlite";
inline constexpr const char* kNoStore = ":memory:";

// $WPCA_DOMAIN, else 0.
[[nodiscard]] int default_domain();
// The Symmbot of Appendix A, beside the binaries.
[[nodiscard]] std::string default_robot_file();

void add_domain(CLI::App& cmd, int& domain);
void add_robot_id(CLI::App& cmd, std::string& robot_id);
void add_segmenter(CLI::App& cmd, std::string& segmenter);

// Frames: a recording, or simulated frames of --world (replay, service sensor).
struct SourceOptions {
  std::string recording, world, world_name;
  std::vector<std::string> poses;
  std::size_t random_count = 0, first = 0, count = 0, stride = 1;
  std::uint64_t seed = 1;
  bool no_noise = false;
  double ack_timeout_s = 5.0;
};
void add_source(CLI::App& cmd, SourceOptions& o);
// `robot_file` gives the simulated Kinect's mount.
[[nodiscard]] Expected<std::unique_ptr<sensor::FrameSource>> open_source(const SourceOptions& o, const std::string& robot_file, const std::string& who);
[[nodiscard]] nodes::SensorOptions sensor_options(const SourceOptions& o);

// The belief store (replay, service beliefs).
struct StoreOptions {
  std::string robot_file = default_robot_file();
  std::string store = kDefaultStore;
  std::string export_json;
};
void add_store(CLI::App& cmd, StoreOptions& o);

struct LoadedRobot {
  std::unique_ptr<beliefs::BeliefStore> store;
  std::string robot_id;
};
// The robot file's store (`robot_id` empty: the robot it declares). With
// `executor_store`, a plan adopts the world frame, not the first frame that shows one.
[[nodiscard]] Expected<LoadedRobot> load_robot(const std::string& robot_file, const std::string& robot_id, bool executor_store);
// `robot_id`, else the robot the file declares, else symmbot.
[[nodiscard]] std::string robot_id_or_default(const std::string& robot_file, const std::string& robot_id);
// The SQLite store (none for :memory:).
[[nodiscard]] Expected<std::unique_ptr<beliefs::BeliefDb>> open_db(const std::string& store, const std::string& robot_id);
// --export: the beliefs on disk (or `snapshot` without a store file); 1 when it cannot be written.
[[nodiscard]] int export_beliefs(const StoreOptions& o, const std::string& robot_id, const std::vector<beliefs::Belief>& snapshot);

// One line per frame the store took in.
void print_frame(const nodes::BeliefsProgress& p, std::size_t total_frames);
// Until Ctrl-C or SIGTERM.
void wait_for_stop(const std::string& what, int domain);
[[nodiscard]] perception::PerceptionConfig perception_config(const std::string& segmenter);

// Clients of a running store (beliefs, query).
struct ClientOptions {
  bool json = false;
  std::size_t max_results = 0;
  double timeout_s = 10.0;
};
void add_client(CLI::App& cmd, ClientOptions& o);
// A query reply as a table (or JSON); 0 when the store answered without error.
[[nodiscard]] int print_reply(const nodes::QueryReply& reply, const std::string& asked, bool json);
// The beliefs adopted from `peer`, with their provenance (fleet sharing, §5.5).
[[nodiscard]] int print_adopted(const std::string& robot, const std::vector<beliefs::Belief>& all, const std::string& peer, bool json);

}  // namespace wpca::app
