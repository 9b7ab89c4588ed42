#pragma once
// The plan executor: the BDI cycle of thesis Algorithm 2 (§3.6.2) over the
// typed plan IR (wplang/plan_ir.hpp). Each cycle the analyzer runs the
// reactive check first (§3.6.6: a bump stops the robot and it backs off),
// then options come from the goals whose `when` holds (highest priority
// first; a plan's own priority orders plans of equal goals), the filter keeps
// the first whose plan's own `when` holds, and the intention's FSM is stepped
// state by state (§3.6.7). Every step is one action, one cycle: a robot
// action (take data, rotate, translate: §3.6.8) or a plan action on the
// belief store. No DDS here: Ports carries a cycle to the services (the DDS
// executor node) or runs them in process (services/embedded).

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "wpca/beliefs/belief.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/core/wp_set.hpp"
#include "wpca/sharing/matching.hpp"
#include "wpca/wplang/plan_ir.hpp"
#include "wpca/wplang/skill_registry.hpp"

namespace wpca::executor {

// One cycle's action (thesis §3.6.8: take data [1,0,0], rotate [0,±δθ,0],
// translate [0,0,±d]) or a plan action on the belief store.
struct Command {
  enum class Kind : std::uint8_t { TakeData, Rotate, Translate, Store };
  Kind kind = Kind::TakeData;
  double value = 0.0;  // Rotate: radians (+ counter-clockwise); Translate: metres (+ forward)
  beliefs::StoreCommand store = beliefs::StoreCommand::Nothing;
  friend bool operator==(const Command&, const Command&) = default;
};
[[nodiscard]] Command take_data();
[[nodiscard]] Command rotate(double radians);
[[nodiscard]] Command translate(double metres);
[[nodiscard]] Command store_command(beliefs::StoreCommand command);
// "take_data", "rotate(45 deg)", "translate(1.20 m)", "forget_non_floor".
[[nodiscard]] std::string describe(const Command& command);

// The executor's copy of the belief store, kept current by the Ports after
// every cycle (from the store's change list).
class BeliefView {
 public:
  void upsert(beliefs::Belief belief);
  void erase(beliefs::BeliefId id);
  void clear();
  [[nodiscard]] const beliefs::Belief* find(beliefs::BeliefId id) const;
  [[nodiscard]] const beliefs::Belief* find(std::string_view name) const;
  [[nodiscard]] const std::map<beliefs::BeliefId, beliefs::Belief>& all() const { return beliefs_; }
  [[nodiscard]] std::size_t size() const { return beliefs_.size(); }
  [[nodiscard]] std::size_t count(beliefs::BeliefType type) const;
  [[nodiscard]] bool world_frame_known() const;

 private:
  std::map<beliefs::BeliefId, beliefs::Belief> beliefs_;
  std::map<std::string, beliefs::BeliefId, std::less<>> by_name_;
};

// What a cycle brought back.
struct CycleResult {
  std::optional<wp::WpSet> percept;  // TakeData: what perception found (robot frame)
  bool bumped = false;                       // Translate: the bumper stopped it
  // What the base did (motion::act), in the units of Command::value: a
  // rotation in radians, a translation in metres; the other one is 0.
  double executed_rad = 0.0;
  double executed_m = 0.0;
  bool world_frame_known = false;
  std::size_t belief_count = 0;
  // The store's localization and floor map after the cycle (FrameReport).
  std::size_t landmarks_matched = 0;
  bool lost = false;
  double floor_free_m2 = 0.0, floor_boundary_m = 0.0;
  std::string store_note;  // FrameReport::note: why lost, how relocalizing went
  // TakeData whose percept has a world frame candidate: the frame's
  // registered RGB, its camera and the candidate in it (what belief 11 keeps
  // when it is adopted), for world-frame matching (thesis §5.5.1).
  std::optional<sharing::CornerImage> corner_image;
};

// How a cycle reaches the services. run() blocks until the cycle's results
// have arrived (lockstep, DESIGN.md §3) and beliefs() reflects them; an Error
// names what failed (a service that is gone, a rejected action).
class Ports {
 public:
  virtual ~Ports() = default;
  [[nodiscard]] virtual Expected<CycleResult> run(std::uint64_t seq, const Command& command) = 0;
  [[nodiscard]] virtual const BeliefView& beliefs() const = 0;
};

// Numbers the skills use (thesis §3.6.7, §5.3).
struct SkillConfig {
  double standoff_m = 1.5;          // §5.3 stand-off distance: drive up to this far from a plane or wall
  double wall_step_m = 1.0;         // §3.6.7 state 11: no wall in range, move 1 m
  double max_range_m = 4.5;         // the Kinect's rated range (§3.4)
  double backoff_m = 0.3;           // the reactive behaviour: back off this far after a bump
  double obstacle_distance_m = 0.35;  // obstacle_ahead(): something in the path nearer than this
  double wall_min_area_m2 = 0.5;    // distance_to_wall(): a wall is at least this large
  double vertical_tolerance = 0.3;  // |n_z| below this: a vertical plane
  double search_turn_rad = 0.7853981633974483;  // rotate_to() with no plane in view: turn 45° and look again
  // known() / uncertain(): a belief is known when its uncertainty level
  // (BeliefStore::uncertainty_level) is at most this, in metres or radians.
  double known_threshold = 0.1;
  // lost(): the pose belief's position sigma above this (the store inflates
  // a lost robot's to RevisionConfig::lost_sigma_m, 10 m).
  double lost_sigma_m = 1.0;
  // translate_to() a cylinder, point or corner drives straight along +Y: the
  // target must be within this angle of the heading (else rotate_to first).
  double ahead_tolerance_rad = 0.17453292519943295;  // 10°
  double arrive_tolerance_m = 0.02;  // drive_to(): this close is there (no turn towards a point underfoot)
  // Floor mapping (§5.3.9): software walls in the world frame, each (x1, y1,
  // x2, y2) in metres, that the boundary trace does not cross.
  std::vector<std::array<double, 4>> virtual_walls;
  // exists(), count(), nearest(): the thresholds a query's `where` compares
  // with (combine_angle_deg for perp/parallel, point_distance_m for
  // position ==); the store's own when it runs with other ones.
  beliefs::RevisionConfig query;
};

struct ExecutorOptions {
  std::string plan;                // run this plan once instead of letting the goals choose (--plan)
  std::uint64_t max_cycles = 400;  // then stop (a plan that cannot finish)
  std::uint64_t first_seq = 1;     // the first cycle's number (resuming continues after the saved one)
  int max_plan_failures = 3;       // a plan whose skills fail this often in a row stops the run
  SkillConfig skills;
  // Fleet sharing, scenario 1 (thesis §5.5.1): another robot's world frame
  // image. Every world frame candidate is scored against it (Eq. 5.6); one
  // the matcher does not accept is hidden from the skills for that cycle
  // (corner_visible() is false, Find World Frame searches on), an accepted
  // one stays (state 14 adopts it: the other robot's world frame). An
  // ambiguous decision ends the run (Finish::Ambiguous).
  struct FleetReference {
    sharing::CornerImage image;
    sharing::PatchConfig patch;
    sharing::MatchConfig match;
  };
  std::optional<FleetReference> fleet_reference;
  // Whether the run may pause after this cycle (stop() or max_cycles): false
  // while the services hold state a saved run would lose (the store's
  // world-frame candidate, kept in memory until a cycle adopts or drops it).
  // The run then goes on until it may pause, at most max_deferred_cycles
  // more cycles. Empty: it may always pause.
  std::function<bool()> may_pause;
  std::uint64_t max_deferred_cycles = 10;
  // The executor's clock for `timeout N s` (issue 21 §3): how long a cycle
  // takes on the robot, from what it did (a bump stops a translation early).
  // Nominal iRobot Create figures; the simulator has no clock of its own.
  struct Clock {
    double take_data_s = 0.5;        // a Kinect frame and its perception
    double drive_speed_mps = 0.25;   // translate
    double turn_speed_radps = 0.8;   // rotate (about 46 deg/s)
    double store_action_s = 0.05;    // a plan action on the belief store
  };
  Clock clock;
};

// One cycle as the progress line prints it.
struct CycleReport {
  std::uint64_t seq = 0;
  std::string goal, plan, state;
  Command command;
  std::string action;  // describe(command), or the reactive behaviour
  bool reactive = false;
  CycleResult result;
  // With a fleet reference, a world frame candidate's score and what became
  // of it: "corner 2: score 0.41 < 0.65, rejected"; empty otherwise.
  std::string match;
  // What the plan layer did before this cycle (issue 21 §3-4), one line per
  // event: "goal safety preempts goal drive (plan drive, state s2)",
  // "plan drive: bump -> recover", "plan drive: failure (...) -> recover",
  // "plan drive: state s1 timed out after 8 cycles -> lost". Empty: nothing.
  std::vector<std::string> events;
};

enum class Finish { Running, Terminated, PlanDone, NoGoal, MaxCycles, Stopped, Failed, Ambiguous };
[[nodiscard]] const char* finish_name(Finish finish);

// The intention between two cycles: what a run saves to continue exactly
// where it stopped (wpca run --resume, run.json). Executor::intention()
// exports it, Executor::resume() imports it into a fresh executor of the
// same program.
struct IntentionState {
  std::string goal;    // the goal the intention serves ("" with --plan, or no intention)
  std::string plan;    // "" : no intention (the next cycle chooses one)
  std::string state;   // the FSM state the robot is in (whose transition is under way when `pending` is not empty)
  std::string target;  // the state that transition leads to ("done": the plan's end)
  // The transition's cycles not yet run: the rest of a `trace` (its
  // queued rotations and translations) or of a state's actions.
  std::vector<Command> pending;
  bool plan_started = false;  // --plan: the plan has started (it runs once)
  bool bumped = false;        // the last translation bumped: the next cycle backs off first (§3.6.6)
  int failures = 0;           // plan failures in a row
  std::vector<std::string> plans_done;
  // The last take_data's WP set (robot frame): the guards of the next state
  // read it (corner_visible(), largest_plane(), ...). Inlier pixel lists are
  // not kept (no skill reads them; the DDS executor drops them too).
  std::optional<wp::WpSet> percept;
  // Issue 21 §3-4, in JSON (null when unused): every plan frame of the
  // intention, outermost first (a plan that calls another waits for it; the
  // last is `plan` above), with its parameters, the transition under way and
  // the state's clock; and the intentions a goal of higher priority
  // preempted, resumed last first.
  nlohmann::json frames;
  nlohmann::json suspended;
};
// JSON for run.json; every double round-trips exactly (non-finite ones as "inf", "-inf", "nan").
[[nodiscard]] nlohmann::json to_json(const IntentionState& state);
[[nodiscard]] Expected<IntentionState> intention_from_json(const nlohmann::json& j);
[[nodiscard]] nlohmann::json to_json(const wp::WpSet& set);
[[nodiscard]] Expected<wp::WpSet> wp_set_from_json(const nlohmann::json& j);

class Executor {
 public:
  // Binds every standard skill (an unbound one does not compile, see
  // src/skills.cpp) and checks the program: an Error names a plan that
  // --plan asks for and the program lacks, or a skill the registry refuses.
  [[nodiscard]] static Expected<std::unique_ptr<Executor>> create(lang::PlanProgram program, Ports& ports, ExecutorOptions options = {});
  // create()'s checks without ports (and, given a saved intention,
  // resume()'s): what `wpca run` asks before it creates or changes anything on disk.
  [[nodiscard]] static Expected<std::monostate> check(const lang::PlanProgram& program, const ExecutorOptions& options = {},
                                                      const IntentionState* resume = nullptr);
  ~Executor();
  Executor(const Executor&) = delete;
  Executor& operator=(const Executor&) = delete;

  // Decides and runs one cycle. Finish::Running: call again. Errors from the
  // ports (a dead service) end the run: Failed, with why() saying what.
  [[nodiscard]] Finish step(CycleReport& report);
  // step() until the run finishes or `stop` says so (Ctrl-C: Stopped).
  Finish run(const std::function<void(const CycleReport&)>& on_cycle = {}, const std::function<bool()>& stop = {});

  // The intention now (call between step()s): saved with a run to resume it.
  [[nodiscard]] IntentionState intention() const;
  // Before the first step(): continue a saved intention. The names must be
  // the program's (a plan, its states, a goal achieving that plan); an Error
  // says which is not, and the executor is unchanged.
  [[nodiscard]] Expected<std::monostate> resume(const IntentionState& state);
  // Finish::Failed because a cycle could not reach the services (Ports::run
  // returned an error: a service gone, an action refused), not because of the program.
  [[nodiscard]] bool failed_in_ports() const;

  [[nodiscard]] const std::string& why() const;
  [[nodiscard]] std::uint64_t next_seq() const;
  [[nodiscard]] std::uint64_t cycles() const;
  [[nodiscard]] const std::string& current_goal() const;
  [[nodiscard]] const std::string& current_plan() const;
  [[nodiscard]] const std::vector<std::string>& plans_done() const;  // in order
  [[nodiscard]] const lang::SkillRegistry& registry() const;
  // The fleet reference's matcher decision so far (Kind::None without a reference).
  [[nodiscard]] sharing::CornerMatcher::Decision match_decision() const;
  // The matcher itself; nullptr without a fleet reference.
  [[nodiscard]] const sharing::CornerMatcher* matcher() const;

  struct Impl;

 private:
  explicit Executor(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace wpca::executor

namespace wpca::executor {

// A program to run: the checked .wp file with its imports, and its plans and
// goals lowered to the IR against the standard skills.
struct LoadedProgram {
  lang::Program program;
  lang::PlanProgram plans;
};
// Errors carry the compiler's rendered diagnostics (file:line:col: ...).
[[nodiscard]] Expected<LoadedProgram> load_program(const std::string& path);

}  // namespace wpca::executor
