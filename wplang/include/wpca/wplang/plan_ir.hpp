#pragma once
// Lowering to the executor's IR (JSON): FSM plans with their actions, WP
// motion programs compiled to per-actuator command streams, goals, and
// shape queries.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "wpca/wplang/ast.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/wplang/points.hpp"
#include "wpca/wplang/skills.hpp"
#include "wpca/wplang/source.hpp"

namespace wpca::lang {

// The actuators a WP motion program can drive (DESIGN §4.2, thesis §3.6.8, §4.5).
struct BaseCommand {
  enum class Op { Rotate, Translate };
  Op op = Op::Rotate;
  double value = 0.0;  // degrees (rotate, + = counter-clockwise) or metres (translate)
};

struct CameraParams {
  Point3 position{0, 0, 0};  // the point under the camera
  double height_m = 1.0;     // §4.5.1: above the drawing
};

struct ArmParams {
  double link_m = 0.5;  // §4.5.2: two equal links
  Point3 base{0, 0, 0};
};

// Follows the generated strokes with a differential base that starts at the
// first point heading +Y (the robot frame's forward axis, §3.4): rotate
// towards each next vertex, then translate (§3.6.8.1).
[[nodiscard]] std::vector<BaseCommand> lower_to_base(const GeneratedPoints& points);
// Pan and tilt (radians) aimed at each point (§4.5.1).
[[nodiscard]] std::vector<std::array<double, 2>> lower_to_camera(const GeneratedPoints& points, const CameraParams& camera);
// Joint angles (θ1, θ2 in radians) for each reachable point (§4.5.2); points
// out of reach are skipped and counted in `unreachable`.
[[nodiscard]] std::vector<std::array<double, 2>> lower_to_arm(const GeneratedPoints& points, const ArmParams& arm,
                                                              std::size_t* unreachable = nullptr);

// ------------------------------------------------------- the plan IR ----
// What an executor steps directly (DESIGN §4.4): indexed states and
// transitions, condition trees, skill calls with manifest-typed arguments in
// SI units (m, rad), and trace programs as per-actuator command streams.

inline constexpr const char* kPlanIrFormat = "wpca-plan-ir";
inline constexpr int kPlanIrVersion = 1;

// The types of skill parameters and results (the manifest's type names).
enum class ValueType { Action, Bool, Number, Length, Angle, String, Vector, Belief, Wp, Plane, Line, Point, Pose, Target, Query, Any };
[[nodiscard]] std::optional<ValueType> parse_value_type(std::string_view manifest_name);
[[nodiscard]] const char* type_name(ValueType type);

struct SkillCall;

// A skill argument or one side of a comparison.
struct Operand {
  // Param: the value a plan parameter holds in this run of the plan (bound
  // when the plan starts); Query: a store query (a declared one's pattern
  // and `where`, or an inline pattern) for exists(), count(), nearest().
  enum class Kind { Number, Bool, String, Vector, Belief, Shape, Wp, Call, Arith, Param, Query };
  Kind kind = Kind::Number;
  ValueType type = ValueType::Number;  // Number: Number, Length or Angle; Call: the skill's result; Arith: its quantity; Param: its type
  double si = 0.0;                     // Number, in m or rad (may be infinite)
  bool flag = false;                   // Bool
  std::string text;                    // String; the Belief, Shape or Param name; Wp, Query: canonical text; Arith: + - * /
  std::vector<Operand> operands;       // Arith: left, right (evaluated each time: calls give the values of now)
  std::vector<double> vector;          // Vector, in SI units
  std::string wp;                      // Shape: its canonical WP
  std::vector<SkillCall> call;         // Call: exactly one (a nested call)
  SourceRange range;
};

struct Argument {
  std::string param;            // the parameter's name in the manifest
  ValueType param_type = ValueType::Any;
  Operand value;
};

struct SkillCall {
  std::string skill;
  ValueType returns = ValueType::Action;
  std::vector<Argument> args;
  SourceRange range;
};

struct Condition {
  enum class Kind { Call, Not, And, Or, Compare };
  enum class Op { Less, LessEqual, Greater, GreaterEqual, Equal, NotEqual, Perpendicular, Parallel };
  Kind kind = Kind::Call;
  std::vector<SkillCall> call;      // Call: exactly one
  std::vector<Condition> operands;  // Not: one; And, Or: two or more
  Op op = Op::Equal;                // Compare
  std::vector<Operand> sides;       // Compare: left, right
  SourceRange range;
};

enum class Actuator { Base, Camera, Arm };
[[nodiscard]] const char* actuator_name(Actuator actuator);

// One step of an actuator's command stream, in SI units.
struct MotionCommand {
  enum class Op { Rotate, Translate, Aim, Joints };
  Op op = Op::Rotate;
  double a = 0.0;  // Rotate: angle in rad (+ counter-clockwise); Translate: metres; Aim: pan; Joints: θ1
  double b = 0.0;  // Aim: tilt; Joints: θ2 (rad)
};

struct TraceProgram {
  Actuator actuator = Actuator::Base;
  std::string wp;     // canonical text of the traced WP
  std::string shape;  // the declared shape traced, or empty
  std::size_t points = 0;
  std::vector<MotionCommand> commands;
  CameraParams camera;  // Camera only
  ArmParams arm;        // Arm only
  SourceRange range;
};

struct Step {
  // Plan: another plan runs to its end, then the transition goes on
  // (`skill` holds the call: the plan's name and its arguments by parameter).
  enum class Kind { Skill, Trace, Plan };
  Kind kind = Kind::Skill;
  SkillCall skill;     // Skill; Plan
  TraceProgram trace;  // Trace
};

inline constexpr std::int32_t kDone = -1;  // the target of a transition to `done`

struct Transition {
  std::optional<Condition> guard;  // none: taken when every earlier guard failed
  std::vector<Step> steps;
  std::int32_t target = kDone;     // an index into Plan::states, or kDone
  SourceRange range;
};

// `timeout 5 s -> s9` / `timeout 8 cycles -> s9` (issue 21 §3): the state
// is left for `target` once this long has passed since it was entered from
// another state (a transition back to itself keeps the clock running).
struct StateTimeout {
  double limit = 0.0;
  bool cycles = false;  // false: simulated seconds
  std::int32_t target = kDone;
  SourceRange range;
};

struct PlanState {
  std::string name;
  std::vector<Transition> transitions;  // tried in order; the last has no guard
  std::optional<StateTimeout> timeout;
  SourceRange range;
};

// `plan approach(standoff: length = 1 m)`: a parameter, bound when the plan starts.
struct PlanParam {
  std::string name;
  ValueType type = ValueType::Number;
  std::optional<Operand> fallback;  // the default; none: every call must give it
  SourceRange range;
};

inline constexpr std::int32_t kResume = -2;  // on preempt: go on in the state it was in

struct Plan {
  std::string name;
  std::optional<std::int64_t> priority;
  std::optional<Condition> when;
  std::vector<PlanParam> params;
  std::vector<PlanState> states;
  std::int32_t start = 0;
  // Handlers (issue 21 §3): the state to go to after a bump (once the
  // reactive back-off has run) or a failure (a skill error, a sub-plan that
  // failed, no transition that applies); none: the plan goes on (bump) or fails.
  std::optional<std::int32_t> on_bump, on_failure;
  std::int32_t on_preempt = kResume;  // preempted by a goal of higher priority: resume, or restart at this state
  bool urgent = false;                // preempts at once, not at the next state boundary
  SourceRange range;
};

struct Goal {
  std::string name;
  std::int64_t priority = 0;
  std::string plan;
  std::int32_t plan_index = -1;  // into PlanProgram::plans
  std::optional<Condition> when;
  SourceRange range;
};

struct PlanProgram {
  std::vector<Plan> plans;
  std::vector<Goal> goals;
  [[nodiscard]] const Plan* find_plan(const std::string& name) const;
};

// Lowers every plan and goal of a checked program (check_program without
// errors). Motion-program problems are diagnostics in `sink`: arm points out
// of reach, a 3D shape traced with the base, a trace that yields no commands.
[[nodiscard]] PlanProgram lower_plans(const Program& program, const SkillManifest& skills, const PointOptions& options,
                                      DiagnosticSink& sink);

// The IR as versioned JSON (format kPlanIrFormat, version kPlanIrVersion).
[[nodiscard]] nlohmann::json to_json(const PlanProgram& program);

[[nodiscard]] nlohmann::json query_ir(const Program& program);

}  // namespace wpca::lang
