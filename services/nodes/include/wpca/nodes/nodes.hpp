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
#include "wpca/beliefs/store.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/motion/motion.hpp"
#include "wpca/perception/perception.hpp"
#include "wpca/robot/sim/drive.hpp"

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
  // Whether the store holds the last frame's world-frame candidate, which
  // lives in memory only (not in the database) until a cycle adopts or drops
  // it: a run saved now and resumed would lose it (wpca run pauses after it).
  [[nodiscard]] bool world_frame_pending() const;

  struct Impl;

 private:
  explicit BeliefsNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// --- the simulated robot: sensor and motion, driven by the executor's actions

// One simulated Symmbot (DESIGN.md §6): the world, where it starts, its seed.
// The sensor and the motion node of one robot get the same spec.
struct SimRobotSpec {
  std::string world_path;  // a .wp file with a world
  std::string world_name;  // which world of it; empty: the first
  Eigen::Isometry3d robot_T_camera = robot::kinect_mount();  // belief 6 of the robot file
  robot::sim::Pose2 start;
  std::uint64_t seed = 1;  // the drive's noise; frame k is rendered with sensor::frame_seed(seed, k) (as embedded::SimRig)
  bool noise = true;
  // Resuming a run: where the drive was and what its odometry said.
  std::optional<robot::sim::DriveState> drive;
  std::optional<motion::PoseEstimate> odometry;
};

// The simulated Kinect as a service: on each ACTION_TAKE_DATA it renders the
// frame at the true pose the motion node reported for the action's pose_seq
// (waiting for that ActionResult) through sensor::sense, the stage SimRig
// calls too, and publishes it on wpca/depth_frames with the action's seq,
// that result's odometry (odom_T_robot) and, apart, the truth (truth_T_robot).
class SimSensorNode {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<SimSensorNode>> start(const NodeOptions& options, const SimRobotSpec& spec);
  ~SimSensorNode();
  SimSensorNode(const SimSensorNode&) = delete;
  SimSensorNode& operator=(const SimSensorNode&) = delete;
  struct Impl;

 private:
  explicit SimSensorNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Motion as a service (thesis §3.6.8.1): ACTION_ROTATE / ACTION_TRANSLATE
// executed once per seq on the simulated Create through motion::act, the
// stage SimRig calls too (compensated, Table 3.1 / Eq. 3.3), the result
// (executed_rad or executed_m, odometry by Algorithm 9, bump, ground truth) on
// wpca/action_results. A resent action gets the same result again.
class MotionNode {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<MotionNode>> start(const NodeOptions& options, const SimRobotSpec& spec,
                                                                   const motion::MotionConfig& config = {});
  ~MotionNode();
  MotionNode(const MotionNode&) = delete;
  MotionNode& operator=(const MotionNode&) = delete;
  // For saving a run to resume: the drive and the odometry now.
  [[nodiscard]] robot::sim::DriveState drive_state() const;
  [[nodiscard]] motion::PoseEstimate odometry() const;
  struct Impl;

 private:
  explicit MotionNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// --- executor -----------------------------------------------------------------

struct ExecutorNodeOptions {
  // Lockstep: without the cycle's results in this time the action is sent
  // again (a restarted service picks it up) ...
  std::chrono::milliseconds ack_timeout{5000};
  // ... and the services the cycle waits for are checked: one that stopped or
  // fell silent (ServiceAnnouncement heartbeats) is named, and the run stops
  // (or, with wait_for_lost_services, waits for it to come back).
  std::chrono::milliseconds liveness_timeout{3000};
  bool wait_for_lost_services = false;
  // How long to wait at the start for the services of the robot.
  std::chrono::milliseconds discovery_timeout{15000};
  // A simulator's true start pose, when the caller knows it (the embedded
  // run): the truth of frames taken before the first motion.
  std::optional<Eigen::Isometry3d> start_truth;
};

// The executor's end of the DDS cycle: executor::Ports over wpca/actions out
// and wpca/belief_updates, wpca/beliefs (a mirror of the store),
// wpca/wp_sets and wpca/action_results in; wpca/plan_status out.
class ExecutorNode {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<ExecutorNode>> start(const NodeOptions& options, const ExecutorNodeOptions& executor = {});
  ~ExecutorNode();
  ExecutorNode(const ExecutorNode&) = delete;
  ExecutorNode& operator=(const ExecutorNode&) = delete;
  // Waits until the belief store has announced itself and the mirror holds
  // its beliefs; returns the last cycle it acknowledged (0: a fresh store).
  [[nodiscard]] Expected<std::uint64_t> wait_for_store();
  [[nodiscard]] executor::Ports& ports();
  void publish_status(const executor::CycleReport& report, bool done, const std::string& message);
  // Per cycle, from the action results: the odometry and, in a simulator, the truth.
  struct Stamped {
    std::uint64_t seq = 0;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  };
  [[nodiscard]] const std::vector<Stamped>& odometry() const;
  [[nodiscard]] const std::vector<Stamped>& truth() const;
  // The truth at the last frame taken (a simulator; identity otherwise).
  [[nodiscard]] bool truth_at_last_frame(Eigen::Isometry3d& world_T_robot) const;
  struct Impl;

 private:
  explicit ExecutorNode(std::unique_ptr<Impl> impl);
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
