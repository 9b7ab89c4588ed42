// The BDI cycle (thesis Algorithm 2, §3.6.2; analyzer §3.6.6; plans §3.6.7).
#include "wpca/executor/executor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "context.hpp"
#include "wpca/wplang/compiler.hpp"
#include "wpca/wplang/standard_skills.hpp"

namespace wpca::executor {

Command take_data() { return {Command::Kind::TakeData, 0.0, beliefs::StoreCommand::Nothing}; }
Command rotate(double radians) { return {Command::Kind::Rotate, radians, beliefs::StoreCommand::Nothing}; }
Command translate(double metres) { return {Command::Kind::Translate, metres, beliefs::StoreCommand::Nothing}; }
Command store_command(beliefs::StoreCommand command) { return {Command::Kind::Store, 0.0, command}; }

std::string describe(const Command& c) {
  switch (c.kind) {
    case Command::Kind::TakeData: return "take_data";
    case Command::Kind::Rotate: return fmt::format("rotate({:.1f} deg)", c.value * 180.0 / M_PI);
    case Command::Kind::Translate: return fmt::format("translate({:.2f} m)", c.value);
    case Command::Kind::Store: return beliefs::store_command_name(c.store);
  }
  return "?";
}

const char* finish_name(Finish f) {
  switch (f) {
    case Finish::Running: return "running";
    case Finish::Terminated: return "terminated";
    case Finish::PlanDone: return "plan done";
    case Finish::NoGoal: return "no goal applies";
    case Finish::MaxCycles: return "cycle limit reached";
    case Finish::Stopped: return "stopped";
    case Finish::Failed: return "failed";
    case Finish::Ambiguous: return "ambiguous world frame match";
  }
  return "?";
}

// --- BeliefView -------------------------------------------------------------

void BeliefView::upsert(beliefs::Belief b) {
  if (auto it = beliefs_.find(b.id); it != beliefs_.end() && !it->second.name.empty()) by_name_.erase(it->second.name);
  if (!b.name.empty()) by_name_[b.name] = b.id;
  const beliefs::BeliefId id = b.id;
  beliefs_[id] = std::move(b);
}

void BeliefView::erase(beliefs::BeliefId id) {
  auto it = beliefs_.find(id);
  if (it == beliefs_.end()) return;
  if (!it->second.name.empty()) by_name_.erase(it->second.name);
  beliefs_.erase(it);
}

void BeliefView::clear() {
  beliefs_.clear();
  by_name_.clear();
}

const beliefs::Belief* BeliefView::find(beliefs::BeliefId id) const {
  auto it = beliefs_.find(id);
  return it == beliefs_.end() ? nullptr : &it->second;
}

const beliefs::Belief* BeliefView::find(std::string_view name) const {
  auto it = by_name_.find(name);
  return it == by_name_.end() ? nullptr : find(it->second);
}

std::size_t BeliefView::count(beliefs::BeliefType type) const {
  return static_cast<std::size_t>(std::count_if(beliefs_.begin(), beliefs_.end(), [&](const auto& kv) { return kv.second.type == type; }));
}

bool BeliefView::world_frame_known() const { return count(beliefs::BeliefType::WorldFrame) > 0; }

// --- the executor ------------------------------------------------------------

namespace {
using lang::skill::Value;

Error at(const lang::SourceRange& range, const std::string& what) {
  return Error{ErrorCode::Invalid, range.begin.line > 0 ? fmt::format("line {}: {}", range.begin.line, what) : what};
}

Expected<double> number(const Value& v) {
  if (auto* d = std::get_if<double>(&v)) return *d;
  if (auto* l = std::get_if<lang::skill::Length>(&v)) return l->metres;
  if (auto* a = std::get_if<lang::skill::Angle>(&v)) return a->radians;
  if (auto* b = std::get_if<bool>(&v)) return *b ? 1.0 : 0.0;
  return Error{ErrorCode::Invalid, "not a number"};
}
}  // namespace

// One plan's run inside an intention (issue 21 §3): a plan that calls
// another waits in its frame, at the step after the call.
struct Frame {
  int plan = -1;
  std::int32_t state = 0;
  std::int32_t transition = -1;  // the transition under way in `state` (-1: none chosen yet)
  std::size_t next_step = 0;     // its next step to run (after the queued cycles or the called plan)
  std::map<std::string, Value> params;
  std::uint64_t state_cycles = 0;  // since the state was entered from another one (timeouts)
  double state_seconds = 0.0;
};

// A goal's intention: its plan frames and the cycles queued by the
// innermost one's transition.
struct Intention {
  int goal = -1;
  std::vector<Frame> frames;  // outermost first; back() runs
  std::vector<Command> queue;
  [[nodiscard]] bool active() const { return !frames.empty(); }
};

constexpr std::size_t kMaxPlanDepth = 16;  // plans calling plans (the checker refuses cycles)

struct Executor::Impl {
  lang::PlanProgram program;
  Ports* ports = nullptr;
  ExecutorOptions options;
  lang::SkillRegistry registry;
  SkillContext context;

  Intention now;
  std::vector<Intention> suspended;  // preempted, the most recent last
  bool forced_plan_started = false;
  // A bump with an `on bump` handler: after the back-off, frame `index` goes to `state`.
  std::optional<std::pair<std::size_t, std::int32_t>> bump_goto;

  std::uint64_t seq = 1, cycle_count = 0;
  Finish finish = Finish::Running;
  std::string why;
  int failures = 0;
  std::vector<std::string> done;
  std::vector<std::string> events;  // of the step under way (CycleReport::events)
  std::string no_goal = "", no_plan = "";
  std::optional<sharing::CornerMatcher> matcher;  // with options.fleet_reference
  bool ports_failed = false;  // Finish::Failed came from Ports::run

  // Fleet sharing, scenario 1 (thesis §5.5.1): scores this TakeData's world
  // frame candidate against the reference (Eq. 5.6) and hides it from the
  // skills unless the matcher accepts it. Returns the report line.
  std::string match(CycleResult& result) {
    if (!matcher || !result.percept || !result.percept->world_frame) return {};
    if (result.world_frame_known) return {};  // adopted already: nothing left to choose
    auto hide = [&](std::string line) {
      result.percept->world_frame.reset();
      return line;
    };
    if (!result.corner_image) return hide("world frame candidate without its image: hidden (the fleet reference needs the RGB to compare)");
    auto patch = sharing::corner_patch(*result.corner_image, options.fleet_reference->patch);
    if (!patch) return hide(fmt::format("world frame candidate not comparable ({}): hidden", patch.error().message));
    // Where the candidate is in the odometry frame: the pose belief (1) is
    // odom_T_robot until the world frame is known (BeliefStore::motion_update).
    Eigen::Isometry3d odom_T_robot = Eigen::Isometry3d::Identity();
    if (const auto* pose = ports->beliefs().find("robot_pose"); pose && pose->type == beliefs::BeliefType::Pose)
      odom_T_robot = beliefs::pose(*pose);
    const Eigen::Vector3d at = odom_T_robot * result.percept->world_frame->robot_T_world.translation();
    const auto scored = matcher->add(*patch, at);
    const auto decision = matcher->decision();
    const double threshold = matcher->config().accept_threshold;
    if (matcher->accepts(scored.corner))
      return fmt::format("corner {}: score {:.2f} >= {:.2f}, accepted ({})", scored.corner, scored.score, threshold, decision.describe());
    if (decision.kind == sharing::CornerMatcher::Decision::Kind::Ambiguous)
      return hide(fmt::format("corner {}: score {:.2f}, hidden: {}", scored.corner, scored.score, decision.describe()));
    if (!std::isfinite(scored.score)) return hide(fmt::format("corner {}: not comparable (too little of it in view), rejected", scored.corner));
    if (scored.score < threshold) return hide(fmt::format("corner {}: score {:.2f} < {:.2f}, rejected", scored.corner, scored.score, threshold));
    return hide(fmt::format("corner {}: score {:.2f}, rejected: {}", scored.corner, scored.score, decision.describe()));
  }

  const lang::Plan& plan_of(const Frame& f) const { return program.plans[static_cast<std::size_t>(f.plan)]; }
  const std::string& goal_name() const { return now.goal >= 0 ? program.goals[static_cast<std::size_t>(now.goal)].name : no_goal; }
  const std::string& plan_name() const { return now.active() ? plan_of(now.frames.back()).name : no_plan; }
  std::string state_name(const Frame& f) const {
    const auto& p = plan_of(f);
    return f.state >= 0 && static_cast<std::size_t>(f.state) < p.states.size() ? p.states[static_cast<std::size_t>(f.state)].name : "done";
  }

  // --- evaluation of the IR
  Expected<Value> call(const lang::SkillCall& call) {
    std::vector<Value> args;
    args.reserve(call.args.size());
    for (const auto& a : call.args) {
      auto v = operand(a.value, a.param_type);
      if (!v) return v.error();
      args.push_back(std::move(*v));
    }
    auto r = registry.invoke(call.skill, args);
    if (!r) return at(call.range, fmt::format("{}: {}", call.skill, r.error().message));
    return r;
  }

  // A value given where a target is wanted (issue 21 §2): a plane in view, a belief.
  static Value as_target(Value v) {
    using namespace lang::skill;
    if (auto* p = std::get_if<PlaneRef>(&v)) return TargetRef{p->name};
    if (auto* b = std::get_if<BeliefRef>(&v)) return TargetRef{b->name};
    if (auto* q = std::get_if<PointRef>(&v)) return TargetRef{q->name};
    if (auto* l = std::get_if<LineRef>(&v)) return TargetRef{l->name};
    return v;
  }

  Expected<Value> operand(const lang::Operand& o, lang::ValueType want) {
    auto v = operand_value(o, want);
    if (v && want == lang::ValueType::Target) return as_target(std::move(*v));
    return v;
  }

  Expected<Value> operand_value(const lang::Operand& o, lang::ValueType want) {
    using K = lang::Operand::Kind;
    switch (o.kind) {
      case K::Number:
        if (o.type == lang::ValueType::Length || want == lang::ValueType::Length) return Value{lang::skill::Length{o.si}};
        if (o.type == lang::ValueType::Angle || want == lang::ValueType::Angle) return Value{lang::skill::Angle{o.si}};
        return Value{o.si};
      case K::Bool: return Value{o.flag};
      case K::String: return Value{o.text};
      case K::Vector: return Value{lang::skill::Vector{o.vector}};
      case K::Belief: return Value{lang::skill::BeliefRef{o.text}};
      case K::Shape: return Value{lang::skill::WpRef{o.wp.empty() ? o.text : o.wp}};
      case K::Wp:
        if (want == lang::ValueType::Query) return Value{lang::skill::QueryRef{o.text}};
        return Value{lang::skill::WpRef{o.text}};
      case K::Query: return Value{lang::skill::QueryRef{o.text}};
      case K::Param: {
        if (!now.active()) return at(o.range, fmt::format("parameter '{}' outside its plan", o.text));
        const auto& params = now.frames.back().params;
        auto it = params.find(o.text);
        if (it == params.end()) return at(o.range, fmt::format("parameter '{}' has no value in plan {}", o.text, plan_name()));
        return it->second;
      }
      case K::Call:
        if (o.call.empty()) return at(o.range, "an empty call");
        return call(o.call.front());
      case K::Arith: {
        // Issue 21 §1: the units were checked by the compiler; here the values of now.
        if (o.operands.size() != 2) return at(o.range, "arithmetic needs two operands");
        auto l = operand(o.operands[0], lang::ValueType::Any), r = operand(o.operands[1], lang::ValueType::Any);
        if (!l) return l.error();
        if (!r) return r.error();
        auto a = number(*l), b = number(*r);
        if (!a || !b) return at(o.range, fmt::format("'{}' of values that are not numbers", o.text));
        double x = 0.0;
        if (o.text == "+") x = *a + *b;
        else if (o.text == "-") x = *a - *b;
        else if (o.text == "*") x = *a * *b;
        else if (o.text == "/") {
          if (*b == 0.0) return at(o.operands[1].range, "division by zero");
          x = *a / *b;
        } else {
          return at(o.range, fmt::format("unknown arithmetic operator '{}'", o.text));
        }
        if (!std::isfinite(x) && std::isfinite(*a) && std::isfinite(*b)) return at(o.range, fmt::format("'{}' overflowed", o.text));
        if (o.type == lang::ValueType::Length || want == lang::ValueType::Length) return Value{lang::skill::Length{x}};
        if (o.type == lang::ValueType::Angle || want == lang::ValueType::Angle) return Value{lang::skill::Angle{x}};
        return Value{x};
      }
    }
    return at(o.range, "an operand of unknown kind");
  }

  Expected<bool> condition(const lang::Condition& c) {
    using K = lang::Condition::Kind;
    switch (c.kind) {
      case K::Call: {
        if (c.call.empty()) return at(c.range, "an empty condition");
        auto v = call(c.call.front());
        if (!v) return v.error();
        if (auto* b = std::get_if<bool>(&*v)) return *b;
        return at(c.range, fmt::format("{}() does not give true or false", c.call.front().skill));
      }
      case K::Not: {
        auto v = condition(c.operands.at(0));
        if (!v) return v;
        return !*v;
      }
      case K::And:
      case K::Or: {
        const bool is_and = c.kind == K::And;
        for (const auto& sub : c.operands) {
          auto v = condition(sub);
          if (!v) return v;
          if (*v != is_and) return !is_and;  // short-circuit
        }
        return is_and;
      }
      case K::Compare: {
        auto l = operand(c.sides.at(0), lang::ValueType::Any), r = operand(c.sides.at(1), lang::ValueType::Any);
        if (!l) return l.error();
        if (!r) return r.error();
        auto a = number(*l), b = number(*r);
        if (!a || !b) return at(c.range, "a comparison of values that are not numbers");
        using Op = lang::Condition::Op;
        switch (c.op) {
          case Op::Less: return *a < *b;
          case Op::LessEqual: return *a <= *b;
          case Op::Greater: return *a > *b;
          case Op::GreaterEqual: return *a >= *b;
          case Op::Equal: return *a == *b;
          case Op::NotEqual: return *a != *b;
          default: return at(c.range, "perp / parallel compare directions; these operands are numbers");
        }
      }
    }
    return at(c.range, "a condition of unknown kind");
  }

  Expected<bool> holds(const std::optional<lang::Condition>& c) { return c ? condition(*c) : Expected<bool>(true); }

  // --- the analyzer and the filter (§3.6.6)
  std::int64_t plan_priority(std::size_t g) const {
    const auto& goal = program.goals[g];
    return goal.plan_index >= 0 ? program.plans[static_cast<std::size_t>(goal.plan_index)].priority.value_or(std::numeric_limits<std::int64_t>::max())
                                : std::numeric_limits<std::int64_t>::max();
  }

  // Whether goal g applies now: its `when` and its plan's own `when` hold.
  Expected<bool> applies(std::size_t g) {
    const auto& candidate = program.goals[g];
    if (candidate.plan_index < 0) return false;
    auto goal_holds = holds(candidate.when);
    if (!goal_holds || !*goal_holds) return goal_holds;
    return holds(program.plans[static_cast<std::size_t>(candidate.plan_index)].when);
  }

  // The first goal that applies, highest priority first (a plan's own
  // priority orders equal goals); only goals above `above` if given; -1: none.
  Expected<int> best_goal(std::optional<std::int64_t> above = std::nullopt) {
    std::vector<std::size_t> order(program.goals.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      const auto pa = program.goals[a].priority, pb = program.goals[b].priority;
      return pa != pb ? pa < pb : plan_priority(a) < plan_priority(b);
    });
    for (std::size_t g : order) {
      if (above && program.goals[g].priority >= *above) break;
      auto ok = applies(g);
      if (!ok) return ok.error();
      if (*ok) return static_cast<int>(g);
    }
    return -1;
  }

  // Binds a plan's parameters (from `args`, evaluated in the caller's frame,
  // else the defaults) and pushes its frame.
  Expected<std::monostate> enter_plan(int plan, const std::vector<lang::Argument>& args) {
    const auto& p = program.plans[static_cast<std::size_t>(plan)];
    if (now.frames.size() >= kMaxPlanDepth)
      return Error{ErrorCode::Invalid, fmt::format("plan {}: plans call plans more than {} deep", p.name, kMaxPlanDepth)};
    Frame f;
    f.plan = plan;
    f.state = p.start;
    for (const auto& param : p.params) {
      const lang::Argument* given = nullptr;
      for (const auto& a : args)
        if (a.param == param.name) given = &a;
      if (!given && !param.fallback)
        return at(param.range, fmt::format("plan {}: parameter '{}' has no value (no argument and no default)", p.name, param.name));
      auto v = operand(given ? given->value : *param.fallback, param.type);
      if (!v) return v.error();
      f.params.emplace(param.name, std::move(*v));
    }
    now.frames.push_back(std::move(f));
    return std::monostate{};
  }

  static void enter_state(Frame& f, std::int32_t next, bool restart_clock = false) {
    if (next != f.state || restart_clock) f.state_cycles = 0, f.state_seconds = 0.0;
    f.state = next;
    f.transition = -1;
    f.next_step = 0;
  }

  Expected<std::monostate> run_step(const lang::Step& step) {
    if (step.kind == lang::Step::Kind::Skill) {
      auto r = call(step.skill);
      if (!r) return r.error();
      return std::monostate{};
    }
    if (step.trace.actuator != lang::Actuator::Base)
      return at(step.trace.range, fmt::format("trace {} with {}: this robot has only its base to move (no {} actuator)",
                                              step.trace.shape.empty() ? step.trace.wp : step.trace.shape,
                                              lang::actuator_name(step.trace.actuator), lang::actuator_name(step.trace.actuator)));
    for (const auto& m : step.trace.commands) context.out.push_back(m.op == lang::MotionCommand::Op::Rotate ? rotate(m.a) : translate(m.a));
    return std::monostate{};
  }

  // The innermost plan reached done: its caller goes on after the call (none: the intention is over).
  void end_plan() {
    done.push_back(plan_of(now.frames.back()).name);
    now.frames.pop_back();
    if (now.frames.empty()) now.goal = -1;
  }

  // Steps the intention's FSMs until a transition queues at least one cycle
  // or the intention ends (§3.6.7): chooses transitions, runs their steps,
  // enters called plans and returns to their callers.
  Expected<std::monostate> advance() {
    for (int hops = 0; hops < 64; ++hops) {
      if (!now.queue.empty() || !now.active()) return std::monostate{};
      const std::size_t top = now.frames.size() - 1;
      const auto& p = plan_of(now.frames[top]);
      if (now.frames[top].state == lang::kDone) {
        end_plan();
        continue;
      }
      const auto& s = p.states.at(static_cast<std::size_t>(now.frames[top].state));
      if (now.frames[top].transition < 0) {
        const lang::Transition* taken = nullptr;
        for (std::size_t i = 0; i < s.transitions.size() && !taken; ++i) {
          auto ok = holds(s.transitions[i].guard);
          if (!ok) return ok.error();
          if (*ok) {
            taken = &s.transitions[i];
            now.frames[top].transition = static_cast<std::int32_t>(i);
            now.frames[top].next_step = 0;
          }
        }
        if (!taken) return at(s.range, fmt::format("plan {}, state {}: no transition applies", p.name, s.name));
      }
      const auto& t = s.transitions.at(static_cast<std::size_t>(now.frames[top].transition));
      context.out.clear();
      bool called = false;
      while (now.frames[top].next_step < t.steps.size()) {
        const auto& step = t.steps[now.frames[top].next_step];
        if (step.kind == lang::Step::Kind::Plan) {
          if (!context.out.empty()) break;  // the cycles of the steps before it run first
          const auto* callee = program.find_plan(step.skill.skill);
          if (!callee) return at(step.skill.range, fmt::format("plan {} calls plan {}, which the program lacks", p.name, step.skill.skill));
          ++now.frames[top].next_step;
          if (auto r = enter_plan(static_cast<int>(callee - program.plans.data()), step.skill.args); !r) return r.error();
          called = true;
          break;
        }
        if (auto r = run_step(step); !r) return r.error();
        ++now.frames[top].next_step;
      }
      if (called) continue;
      if (!context.out.empty()) {
        now.queue = std::move(context.out);
        context.out.clear();
        return std::monostate{};
      }
      enter_state(now.frames[top], t.target);  // a transition without cycles (state 13's "-> s5")
    }
    return Error{ErrorCode::Invalid, fmt::format("plan {}: 64 transitions without an action (a loop that never acts)", plan_name())};
  }

  // After a cycle: a transition whose steps are all run ends (its state is
  // left), and a plan that reached done returns to its caller, so that the
  // intention between two cycles is where the robot is.
  void settle() {
    while (now.active() && now.queue.empty()) {
      Frame& f = now.frames.back();
      if (f.state == lang::kDone) {
        end_plan();
        continue;
      }
      if (f.transition < 0) return;
      const auto& t = plan_of(f).states.at(static_cast<std::size_t>(f.state)).transitions.at(static_cast<std::size_t>(f.transition));
      if (f.next_step < t.steps.size()) return;  // a called plan or more steps: decided at the next cycle
      enter_state(f, t.target);
    }
  }

  // Whether the run may pause now, `deferred` cycles after it was asked to.
  bool pausable(std::uint64_t deferred) const { return !options.may_pause || deferred >= options.max_deferred_cycles || options.may_pause(); }
  std::optional<std::uint64_t> stop_asked_at;  // the cycle count when stop() first said so

  // A skill error, a called plan that failed, no transition that applies:
  // the innermost plan with `on failure` goes to its state (issue 21 §3);
  // without one the intention is dropped (a goal may choose it again).
  void fail(const std::string& message) {
    ++failures;
    now.queue.clear();
    bump_goto.reset();
    const bool too_often = failures >= options.max_plan_failures;
    for (std::size_t i = now.frames.size(); i-- > 0 && !too_often;) {
      const auto& p = plan_of(now.frames[i]);
      if (!p.on_failure) continue;
      events.push_back(fmt::format("plan {}: failure ({}) -> {}", p.name, message,
                                   *p.on_failure == lang::kDone ? std::string("done") : p.states[static_cast<std::size_t>(*p.on_failure)].name));
      now.frames.resize(i + 1);
      enter_state(now.frames[i], *p.on_failure, true);
      return;
    }
    why = fmt::format("plan {} failed: {}", plan_name(), message);
    now = Intention{};
    if (too_often || !options.plan.empty()) finish = Finish::Failed;
  }

  // State timeouts (issue 21 §3), outermost first: one that ran out ends
  // everything under way inside it.
  void check_timeouts() {
    for (std::size_t i = 0; i < now.frames.size(); ++i) {
      Frame& f = now.frames[i];
      if (f.state < 0) continue;
      const auto& p = plan_of(f);
      const auto& s = p.states.at(static_cast<std::size_t>(f.state));
      if (!s.timeout) continue;
      const bool out = s.timeout->cycles ? static_cast<double>(f.state_cycles) >= s.timeout->limit : f.state_seconds >= s.timeout->limit;
      if (!out) continue;
      events.push_back(fmt::format("plan {}: state {} timed out after {} -> {}", p.name, s.name,
                                   s.timeout->cycles ? fmt::format("{} cycles", f.state_cycles) : fmt::format("{:.1f} s", f.state_seconds),
                                   s.timeout->target == lang::kDone ? std::string("done") : p.states[static_cast<std::size_t>(s.timeout->target)].name));
      now.frames.resize(i + 1);
      now.queue.clear();
      bump_goto.reset();
      enter_state(now.frames[i], s.timeout->target, true);
      return;
    }
  }

  // Preemption (issue 21 §4): a goal of higher priority that applies takes
  // over at the next state boundary, or at once when its plan is urgent.
  // The preempted intention waits and resumes (or restarts) when it is done.
  Expected<std::monostate> preempt() {
    if (!options.plan.empty() || !now.active() || now.goal < 0) return std::monostate{};
    const bool boundary = now.queue.empty() && now.frames.back().transition < 0;
    auto best = best_goal(program.goals[static_cast<std::size_t>(now.goal)].priority);
    if (!best) return best.error();
    if (*best < 0) return std::monostate{};
    const auto& goal = program.goals[static_cast<std::size_t>(*best)];
    const auto& plan = program.plans[static_cast<std::size_t>(goal.plan_index)];
    if (!boundary && !plan.urgent) return std::monostate{};
    events.push_back(fmt::format("goal {} preempts goal {} (plan {}, state {}){}", goal.name, goal_name(), plan_name(),
                                 state_name(now.frames.back()), boundary ? "" : ": urgent, at once"));
    Intention waiting = std::move(now);
    waiting.queue.clear();  // the state is entered again when it resumes
    waiting.frames.back().transition = -1;
    waiting.frames.back().next_step = 0;
    const auto& outer = plan_of(waiting.frames.front());
    if (outer.on_preempt != lang::kResume) {
      waiting.frames.resize(1);
      enter_state(waiting.frames.front(), outer.on_preempt, true);
    }
    bump_goto.reset();
    suspended.push_back(std::move(waiting));
    now = Intention{};
    return start_goal(*best);
  }

  Expected<std::monostate> start_goal(int g) {
    now = Intention{};
    now.goal = g;
    if (auto r = enter_plan(program.goals[static_cast<std::size_t>(g)].plan_index, {}); !r) {
      now = Intention{};
      return r.error();
    }
    return std::monostate{};
  }

  // No intention: a preempted one whose goal still applies resumes unless a
  // goal above it applies; else the goals choose (§3.6.6). False: nothing to do.
  Expected<bool> choose() {
    if (!options.plan.empty()) {
      if (forced_plan_started) return false;
      forced_plan_started = true;
      const auto* p = program.find_plan(options.plan);
      if (auto r = enter_plan(static_cast<int>(p - program.plans.data()), {}); !r) return r.error();
      return true;
    }
    while (!suspended.empty()) {
      auto ok = applies(static_cast<std::size_t>(suspended.back().goal));
      if (!ok) return ok.error();
      if (*ok) break;
      events.push_back(fmt::format("goal {} no longer applies: its preempted intention is dropped",
                                   program.goals[static_cast<std::size_t>(suspended.back().goal)].name));
      suspended.pop_back();
    }
    if (!suspended.empty()) {
      auto above = best_goal(program.goals[static_cast<std::size_t>(suspended.back().goal)].priority);
      if (!above) return above.error();
      if (*above < 0) {
        now = std::move(suspended.back());
        suspended.pop_back();
        events.push_back(fmt::format("goal {} resumes (plan {}, state {})", goal_name(), plan_name(), state_name(now.frames.back())));
        return true;
      }
      if (auto r = start_goal(*above); !r) return r.error();
      return true;
    }
    auto best = best_goal();
    if (!best) return best.error();
    if (*best < 0) return false;
    if (auto r = start_goal(*best); !r) return r.error();
    return true;
  }

  double cycle_seconds(const Command& c, const CycleResult& r) const {
    const auto& clock = options.clock;
    switch (c.kind) {
      case Command::Kind::TakeData: return clock.take_data_s;
      case Command::Kind::Rotate: return std::abs(r.executed_rad) / clock.turn_speed_radps;
      case Command::Kind::Translate: return std::abs(r.executed_m) / clock.drive_speed_mps;
      case Command::Kind::Store: return clock.store_action_s;
    }
    return 0.0;
  }

  // What the skills said (SkillContext::notes) goes out with the plan layer's events.
  void take_notes() {
    for (auto& n : context.notes) events.push_back(std::move(n));
    context.notes.clear();
  }

  Finish step(CycleReport& report) {
    report = {};
    events.clear();
    if (finish != Finish::Running) return finish;
    if (cycle_count >= options.max_cycles && pausable(cycle_count - options.max_cycles)) {
      why = fmt::format("{} cycles without finishing (--max-cycles)", cycle_count);
      return finish = Finish::MaxCycles;
    }
    Command command;
    bool reactive = false;
    // The analyzer's reactive check comes first (§3.6.6): the bumper stopped
    // the last translation, so the robot backs off before the plan goes on.
    // (Something merely seen ahead is the plans' business: obstacle_ahead().)
    if (context.last_bumped) {
      context.out.clear();
      if (auto r = registry.invoke("avoid_obstacle", {}); !r) {
        why = r.error().message;
        return finish = Finish::Failed;
      }
      command = context.out.front();
      context.out.clear();
      reactive = true;
    } else {
      check_timeouts();
      if (auto r = preempt(); !r) {
        why = r.error().message;
        return finish = Finish::Failed;
      }
      bool selected_now = false;  // the intention was chosen in this step (no cycle has run since)
      while (now.queue.empty()) {
        if (!now.active()) {
          auto chosen = choose();
          if (!chosen) {
            why = chosen.error().message;
            return finish = Finish::Failed;
          }
          if (!*chosen) {
            if (!options.plan.empty()) {
              why = fmt::format("plan {} done", options.plan);
              return finish = Finish::PlanDone;
            }
            why = "no goal's condition holds";
            return finish = Finish::NoGoal;
          }
          selected_now = true;
        }
        const std::string chosen_plan = plan_name(), chosen_goal = goal_name();
        if (auto r = advance(); !r) {
          fail(r.error().message);
          if (finish != Finish::Running) return finish;
          continue;
        }
        if (now.queue.empty() && selected_now && options.plan.empty()) {
          // Chosen and done without a cycle: nothing changed, so the same
          // goal would choose it again, forever, inside this one step.
          why = fmt::format("plan {} (goal {}) reached done without an action while its goal still holds", chosen_plan, chosen_goal);
          now = Intention{};
          return finish = Finish::Failed;
        }
      }
      command = now.queue.front();
      now.queue.erase(now.queue.begin());
    }

    report.seq = seq;
    report.goal = reactive ? "reactive" : goal_name();
    report.plan = reactive ? "avoid_obstacle" : plan_name();
    report.state = reactive || !now.active() ? "" : state_name(now.frames.back());
    report.command = command;
    report.action = describe(command);
    report.reactive = reactive;

    auto result = ports->run(seq, command);
    ++seq;
    ++cycle_count;
    if (!result) {
      why = fmt::format("cycle {} ({}): {}", report.seq, report.action, result.error().message);
      ports_failed = true;
      take_notes();
      take_notes();
    report.events = events;
      return finish = Finish::Failed;
    }
    if (command.kind == Command::Kind::TakeData) report.match = match(*result);
    report.result = *result;
    if (command.kind == Command::Kind::TakeData) context.percept = result->percept, observe_floor(context, *result);
    if (command.kind == Command::Kind::Translate) context.last_bumped = result->bumped;
    if (command.kind == Command::Kind::Rotate) context.last_bumped = false;
    if (reactive) context.last_bumped = false;
    if (!reactive && (command.kind == Command::Kind::Translate || command.kind == Command::Kind::Rotate)) context.bumped_since_move = result->bumped;
    const double seconds = cycle_seconds(command, *result);
    for (auto& f : now.frames) ++f.state_cycles, f.state_seconds += seconds;

    if (reactive && bump_goto) {
      // The back-off ran: the plan that handles bumps goes to its state (issue 21 §3).
      const auto [index, state] = *bump_goto;
      bump_goto.reset();
      if (index < now.frames.size()) {
        now.frames.resize(index + 1);
        now.queue.clear();
        enter_state(now.frames[index], state, true);
      }
    }
    if (!reactive && now.queue.empty()) failures = 0;
    settle();
    // A bump: the innermost plan still running that handles bumps goes to
    // its state after the back-off (a plan the bumped translation ended is
    // done: its handler no longer applies). resume() finds the same one.
    if (!reactive && command.kind == Command::Kind::Translate && result->bumped) {
      for (std::size_t i = now.frames.size(); i-- > 0;) {
        const auto& p = plan_of(now.frames[i]);
        if (!p.on_bump) continue;
        events.push_back(fmt::format("plan {}: bump -> {} (after the back-off)", p.name,
                                     *p.on_bump == lang::kDone ? std::string("done") : p.states[static_cast<std::size_t>(*p.on_bump)].name));
        bump_goto = std::make_pair(i, *p.on_bump);
        break;
      }
    }
    take_notes();
    report.events = events;
    if (command.kind == Command::Kind::Store && command.store == beliefs::StoreCommand::Terminate) {
      why = "the plan terminated the run (belief 7)";
      return finish = Finish::Terminated;
    }
    // Two corners look alike (§5.5.1: "no solution with the 2D approach"): never guess.
    if (matcher && matcher->decision().kind == sharing::CornerMatcher::Decision::Kind::Ambiguous) {
      why = matcher->decision().describe();
      return finish = Finish::Ambiguous;
    }
    return Finish::Running;
  }
};

Executor::Executor(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Executor::~Executor() = default;

Expected<std::unique_ptr<Executor>> Executor::create(lang::PlanProgram program, Ports& ports, ExecutorOptions options) {
  auto impl = std::make_unique<Impl>();
  impl->program = std::move(program);
  impl->ports = &ports;
  impl->options = options;
  impl->seq = options.first_seq;
  impl->context.beliefs = &ports.beliefs();
  impl->context.config = options.skills;
  if (!options.plan.empty() && !impl->program.find_plan(options.plan)) {
    std::vector<std::string> names;
    for (const auto& p : impl->program.plans) names.push_back(p.name);
    return Error{ErrorCode::NotFound, fmt::format("--plan {}: the program has no such plan (it has: {})", options.plan,
                                                  names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", ")))};
  }
  if (options.plan.empty() && impl->program.goals.empty())
    return Error{ErrorCode::NotFound, "the program declares no goal: name a plan to run with --plan"};
  if (auto bound = bind_standard_skills(impl->registry, impl->context); !bound) return bound.error();
  if (options.fleet_reference) {
    auto reference = sharing::corner_patch(options.fleet_reference->image, options.fleet_reference->patch);
    if (!reference) return Error{reference.error().code, fmt::format("fleet reference: {}", reference.error().message)};
    auto matcher = sharing::CornerMatcher::create(std::move(*reference), options.fleet_reference->match);
    if (!matcher) return matcher.error();
    impl->matcher = std::move(*matcher);
  }
  return std::unique_ptr<Executor>(new Executor(std::move(impl)));
}

Expected<std::monostate> Executor::check(const lang::PlanProgram& program, const ExecutorOptions& options, const IntentionState* resume) {
  // create() against ports that never run a cycle.
  struct NoPorts final : Ports {
    BeliefView view;
    Expected<CycleResult> run(std::uint64_t, const Command&) override { return Error{ErrorCode::Internal, "Executor::check runs no cycle"}; }
    const BeliefView& beliefs() const override { return view; }
  } ports;
  auto made = create(program, ports, options);
  if (!made) return made.error();
  if (resume) return (*made)->resume(*resume);
  return std::monostate{};
}

Finish Executor::step(CycleReport& report) { return impl_->step(report); }

Finish Executor::run(const std::function<void(const CycleReport&)>& on_cycle, const std::function<bool()>& stop) {
  CycleReport report;
  for (;;) {
    if (stop && (impl_->stop_asked_at || stop())) {
      if (!impl_->stop_asked_at) impl_->stop_asked_at = impl_->cycle_count;
      if (impl_->pausable(impl_->cycle_count - *impl_->stop_asked_at)) {
        impl_->why = "stopped (interrupted)";
        return impl_->finish = Finish::Stopped;
      }
    }
    const Finish f = step(report);
    if (report.seq != 0 && on_cycle) on_cycle(report);
    if (f != Finish::Running) return f;
  }
}

namespace {
nlohmann::json param_json(const lang::skill::Value& v) {
  using namespace lang::skill;
  if (auto* d = std::get_if<double>(&v)) return {{"number", *d}};
  if (auto* l = std::get_if<Length>(&v)) return {{"length_m", l->metres}};
  if (auto* a = std::get_if<Angle>(&v)) return {{"angle_rad", a->radians}};
  if (auto* b = std::get_if<bool>(&v)) return {{"bool", *b}};
  if (auto* s = std::get_if<std::string>(&v)) return {{"string", *s}};
  if (auto* r = std::get_if<BeliefRef>(&v)) return {{"belief", r->name}};
  if (auto* t = std::get_if<TargetRef>(&v)) return {{"target", t->name}};
  return {{"unsupported", std::string(kind_of(v))}};
}

Expected<lang::skill::Value> param_of(const nlohmann::json& j) {
  using namespace lang::skill;
  if (!j.is_object() || j.size() != 1) return Error{ErrorCode::Parse, "a parameter value is one {\"kind\": value} object"};
  const auto& [key, v] = *j.items().begin();
  if (key == "number" && v.is_number()) return Value{v.get<double>()};
  if (key == "length_m" && v.is_number()) return Value{Length{v.get<double>()}};
  if (key == "angle_rad" && v.is_number()) return Value{Angle{v.get<double>()}};
  if (key == "bool" && v.is_boolean()) return Value{v.get<bool>()};
  if (key == "string" && v.is_string()) return Value{v.get<std::string>()};
  if (key == "belief" && v.is_string()) return Value{BeliefRef{v.get<std::string>()}};
  if (key == "target" && v.is_string()) return Value{TargetRef{v.get<std::string>()}};
  return Error{ErrorCode::Parse, fmt::format("a parameter value of unknown kind '{}'", key)};
}
}  // namespace

nlohmann::json frames_json(const Executor::Impl& m, const std::vector<Frame>& frames) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& f : frames) {
    nlohmann::json params = nlohmann::json::object();
    for (const auto& [name, v] : f.params) params[name] = param_json(v);
    out.push_back({{"plan", m.plan_of(f).name}, {"state", m.state_name(f)}, {"transition", f.transition}, {"next_step", f.next_step},
                   {"params", std::move(params)}, {"state_cycles", f.state_cycles}, {"state_seconds", f.state_seconds}});
  }
  return out;
}

Expected<std::vector<Frame>> frames_of(const Executor::Impl& m, const nlohmann::json& j) {
  std::vector<Frame> out;
  try {
    if (!j.is_array() || j.empty() || j.size() > kMaxPlanDepth)
      return Error{ErrorCode::Parse, fmt::format("resume: frames must be 1 to {} plan frames", kMaxPlanDepth)};
    for (const auto& fj : j) {
      Frame f;
      const auto plan = fj.at("plan").get<std::string>();
      const auto* p = m.program.find_plan(plan);
      if (!p) return Error{ErrorCode::NotFound, fmt::format("resume: the program has no plan '{}' (a saved frame's)", plan)};
      f.plan = static_cast<int>(p - m.program.plans.data());
      const auto state = fj.at("state").get<std::string>();
      f.state = -3;
      if (state == "done") f.state = lang::kDone;
      for (std::size_t i = 0; i < p->states.size(); ++i)
        if (p->states[i].name == state) f.state = static_cast<std::int32_t>(i);
      if (f.state == -3) return Error{ErrorCode::NotFound, fmt::format("resume: plan '{}' has no state '{}'", plan, state)};
      f.transition = fj.at("transition").get<std::int32_t>();
      f.next_step = fj.at("next_step").get<std::size_t>();
      if (f.transition >= 0) {
        if (f.state < 0 || static_cast<std::size_t>(f.transition) >= p->states[static_cast<std::size_t>(f.state)].transitions.size())
          return Error{ErrorCode::Invalid, fmt::format("resume: plan '{}', state '{}' has no transition {}", plan, state, f.transition)};
        if (f.next_step > p->states[static_cast<std::size_t>(f.state)].transitions[static_cast<std::size_t>(f.transition)].steps.size())
          return Error{ErrorCode::Invalid, fmt::format("resume: plan '{}', state '{}': step {} is past the transition's end", plan, state, f.next_step)};
      } else if (f.transition != -1) {
        return Error{ErrorCode::Invalid, fmt::format("resume: transition {} (expected -1 or an index)", f.transition)};
      }
      for (const auto& [name, v] : fj.at("params").items()) {
        auto value = param_of(v);
        if (!value) return Error{value.error().code, fmt::format("resume: plan '{}', parameter '{}': {}", plan, name, value.error().message)};
        f.params.emplace(name, std::move(*value));
      }
      for (const auto& prm : p->params)
        if (!f.params.count(prm.name)) return Error{ErrorCode::Invalid, fmt::format("resume: plan '{}' lacks parameter '{}'", plan, prm.name)};
      f.state_cycles = fj.at("state_cycles").get<std::uint64_t>();
      f.state_seconds = fj.at("state_seconds").get<double>();
      if (!std::isfinite(f.state_seconds) || f.state_seconds < 0) return Error{ErrorCode::Invalid, "resume: state_seconds must be finite and >= 0"};
      out.push_back(std::move(f));
    }
  } catch (const std::exception& e) {
    return Error{ErrorCode::Parse, fmt::format("resume: frames: {}", e.what())};
  }
  return out;
}

IntentionState Executor::intention() const {
  const Impl& m = *impl_;
  IntentionState s;
  s.goal = m.goal_name();
  if (m.now.active()) {
    const Frame& f = m.now.frames.back();
    const auto& p = m.plan_of(f);
    s.plan = p.name;
    s.state = m.state_name(f);
    s.target = s.state;
    if (f.transition >= 0) {
      const auto t = p.states[static_cast<std::size_t>(f.state)].transitions[static_cast<std::size_t>(f.transition)].target;
      s.target = t == lang::kDone ? "done" : p.states[static_cast<std::size_t>(t)].name;
    }
    s.pending = m.now.queue;
    s.frames = frames_json(m, m.now.frames);
  }
  if (!m.suspended.empty()) {
    s.suspended = nlohmann::json::array();
    for (const auto& i : m.suspended) {
      s.suspended.push_back({{"goal", m.program.goals[static_cast<std::size_t>(i.goal)].name}, {"frames", frames_json(m, i.frames)}});
    }
  }
  s.plan_started = m.forced_plan_started;
  s.bumped = m.context.last_bumped;
  s.failures = m.failures;
  s.plans_done = m.done;
  s.percept = m.context.percept;
  if (s.percept) {
    for (auto& p : s.percept->planes) p.pixels.clear();
    for (auto& c : s.percept->cylinders) c.pixels.clear();
  }
  return s;
}

Expected<std::monostate> Executor::resume(const IntentionState& s) {
  Impl& m = *impl_;
  if (m.cycle_count > 0 || m.finish != Finish::Running) return Error{ErrorCode::Invalid, "resume: the executor has run already"};
  auto goal_index = [&](const std::string& name, const std::string& plan) -> Expected<int> {
    for (std::size_t g = 0; g < m.program.goals.size(); ++g)
      if (m.program.goals[g].name == name) {
        const auto& goal = m.program.goals[g];
        if (goal.plan_index < 0 || m.program.plans[static_cast<std::size_t>(goal.plan_index)].name != plan)
          return Error{ErrorCode::Invalid, fmt::format("resume: goal '{}' does not achieve plan '{}'", name, plan)};
        return static_cast<int>(g);
      }
    return Error{ErrorCode::NotFound, fmt::format("resume: the program has no goal '{}' (the saved intention's)", name)};
  };
  Intention now;
  if (!s.plan.empty()) {
    const auto* p = m.program.find_plan(s.plan);
    if (!p) return Error{ErrorCode::NotFound, fmt::format("resume: the program has no plan '{}' (the saved intention's)", s.plan)};
    if (!s.frames.is_null()) {
      auto frames = frames_of(m, s.frames);
      if (!frames) return frames.error();
      now.frames = std::move(*frames);
      if (m.plan_of(now.frames.back()).name != s.plan)
        return Error{ErrorCode::Invalid, fmt::format("resume: the last saved frame is plan '{}', not '{}'", m.plan_of(now.frames.back()).name, s.plan)};
    } else {
      // A run.json of one plan without frames: plan, state, the transition's target and its pending cycles.
      Frame f;
      f.plan = static_cast<int>(p - m.program.plans.data());
      auto index = [&](const std::string& name, const char* what) -> Expected<std::int32_t> {
        if (name == "done") return lang::kDone;
        for (std::size_t i = 0; i < p->states.size(); ++i)
          if (p->states[i].name == name) return static_cast<std::int32_t>(i);
        return Error{ErrorCode::NotFound, fmt::format("resume: plan '{}' has no state '{}' (the saved intention's {})", s.plan, name, what)};
      };
      auto st = index(s.state, "state");
      if (!st) return st.error();
      auto tg = index(s.target.empty() ? "done" : s.target, "target");
      if (!tg) return tg.error();
      if (*st == lang::kDone && !s.pending.empty()) return Error{ErrorCode::Invalid, "resume: cycles pending in a plan that is done"};
      f.state = *st;
      if (!s.pending.empty()) {
        // The transition under way: the first of the state's that leads to the target, its steps all run.
        const auto& ts = p->states[static_cast<std::size_t>(*st)].transitions;
        for (std::size_t i = 0; i < ts.size() && f.transition < 0; ++i)
          if (ts[i].target == *tg) f.transition = static_cast<std::int32_t>(i), f.next_step = ts[i].steps.size();
        if (f.transition < 0)
          return Error{ErrorCode::Invalid, fmt::format("resume: state '{}' of plan '{}' has no transition to '{}'", s.state, s.plan, s.target)};
      }
      for (const auto& prm : p->params) {
        if (!prm.fallback) return Error{ErrorCode::Invalid, fmt::format("resume: plan '{}' needs parameter '{}' (saved without frames)", s.plan, prm.name)};
        m.now.frames.assign(1, Frame{});  // operand() reads the innermost frame; defaults need none
        auto v = m.operand(*prm.fallback, prm.type);
        m.now.frames.clear();
        if (!v) return v.error();
        f.params.emplace(prm.name, std::move(*v));
      }
      now.frames.push_back(std::move(f));
    }
    if (!m.options.plan.empty() && m.plan_of(now.frames.front()).name != m.options.plan)
      return Error{ErrorCode::Invalid, fmt::format("resume: the saved intention is plan '{}', not --plan {}", m.plan_of(now.frames.front()).name, m.options.plan)};
    now.queue = s.pending;
    if (!s.goal.empty()) {
      auto g = goal_index(s.goal, m.plan_of(now.frames.front()).name);
      if (!g) return g.error();
      now.goal = *g;
    }
  } else if (!s.pending.empty() || !s.goal.empty()) {
    return Error{ErrorCode::Invalid, "resume: a saved intention without a plan has a goal or pending cycles"};
  }
  std::vector<Intention> suspended;
  if (!s.suspended.is_null()) {
    if (!s.suspended.is_array()) return Error{ErrorCode::Parse, "resume: suspended must be an array"};
    for (const auto& sj : s.suspended) {
      Intention i;
      try {
        auto frames = frames_of(m, sj.at("frames"));
        if (!frames) return frames.error();
        i.frames = std::move(*frames);
        auto g = goal_index(sj.at("goal").get<std::string>(), m.plan_of(i.frames.front()).name);
        if (!g) return g.error();
        i.goal = *g;
      } catch (const std::exception& e) {
        return Error{ErrorCode::Parse, fmt::format("resume: suspended: {}", e.what())};
      }
      suspended.push_back(std::move(i));
    }
  }
  if (s.failures < 0) return Error{ErrorCode::Invalid, fmt::format("resume: failures must be >= 0, got {}", s.failures)};
  m.now = std::move(now);
  m.suspended = std::move(suspended);
  m.forced_plan_started = s.plan_started || (!m.options.plan.empty() && m.now.active());
  m.context.last_bumped = s.bumped;
  m.context.bumped_since_move = s.bumped;
  m.failures = s.failures;
  m.done = s.plans_done;
  m.context.percept = s.percept;
  if (s.bumped)  // the handler the bump chose (found again: the frames are the same)
    for (std::size_t i = m.now.frames.size(); i-- > 0;)
      if (const auto& p = m.plan_of(m.now.frames[i]); p.on_bump) {
        m.bump_goto = std::make_pair(i, *p.on_bump);
        break;
      }
  return std::monostate{};
}

bool Executor::failed_in_ports() const { return impl_->finish == Finish::Failed && impl_->ports_failed; }

const std::string& Executor::why() const { return impl_->why; }
std::uint64_t Executor::next_seq() const { return impl_->seq; }
std::uint64_t Executor::cycles() const { return impl_->cycle_count; }
const std::string& Executor::current_goal() const { return impl_->goal_name(); }
const std::string& Executor::current_plan() const { return impl_->plan_name(); }
const std::vector<std::string>& Executor::plans_done() const { return impl_->done; }
const lang::SkillRegistry& Executor::registry() const { return impl_->registry; }
sharing::CornerMatcher::Decision Executor::match_decision() const {
  if (impl_->matcher) return impl_->matcher->decision();
  sharing::CornerMatcher::Decision d;
  d.reason = "no fleet reference";
  return d;
}
const sharing::CornerMatcher* Executor::matcher() const { return impl_->matcher ? &*impl_->matcher : nullptr; }

}  // namespace wpca::executor

namespace wpca::executor {

Expected<LoadedProgram> load_program(const std::string& path) {
  auto program = lang::load_program(path);  // parsed, imports resolved, checked, lowered once for diagnostics
  if (!program) return program.error();
  auto skills = lang::SkillManifest::from_skills(lang::skill::standard_skills(), "standard skills");
  if (!skills) return skills.error();
  lang::DiagnosticSink sink;
  LoadedProgram loaded{std::move(*program), {}};
  loaded.plans = lang::lower_plans(loaded.program, *skills, {}, sink);
  if (sink.has_errors()) return Error{ErrorCode::Parse, fmt::format("{}: the plans do not lower to the IR", path)};
  return loaded;
}

}  // namespace wpca::executor

// --- the intention as JSON (run.json) ---------------------------------------------

namespace wpca::executor {

namespace {
using nlohmann::json;

// Doubles round-trip through nlohmann's shortest exact form; the non-finite
// ones (an open path ahead is +inf) as strings.
json num(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return x;
}
double num_of(const json& j) {
  if (j.is_string()) {
    const auto s = j.get<std::string>();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
    if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
    throw std::invalid_argument(fmt::format("\"{}\" is not a number", s));
  }
  return j.get<double>();
}
json vec(const Eigen::Vector3d& v) { return json::array({num(v.x()), num(v.y()), num(v.z())}); }
Eigen::Vector3d vec_of(const json& j) {
  if (!j.is_array() || j.size() != 3) throw std::invalid_argument("a vector must have 3 numbers");
  return {num_of(j[0]), num_of(j[1]), num_of(j[2])};
}
json mat(const Eigen::Isometry3d& t) {
  json a = json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(num(t.matrix()(r, c)));
  return a;
}
Eigen::Isometry3d mat_of(const json& j) {
  if (!j.is_array() || j.size() != 16) throw std::invalid_argument("a transform must have 16 numbers (row-major 4x4)");
  Eigen::Isometry3d t;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) t.matrix()(r, c) = num_of(j[static_cast<std::size_t>(4 * r + c)]);
  return t;
}

const char* kind_name(Command::Kind k) {
  switch (k) {
    case Command::Kind::TakeData: return "take_data";
    case Command::Kind::Rotate: return "rotate";
    case Command::Kind::Translate: return "translate";
    case Command::Kind::Store: return "store";
  }
  return "?";
}

json command_json(const Command& c) {
  json j{{"kind", kind_name(c.kind)}};
  if (c.kind == Command::Kind::Rotate) j["radians"] = num(c.value);
  if (c.kind == Command::Kind::Translate) j["metres"] = num(c.value);
  if (c.kind == Command::Kind::Store) j["store"] = beliefs::store_command_name(c.store);
  return j;
}

Command command_of(const json& j) {
  const auto kind = j.at("kind").get<std::string>();
  if (kind == "take_data") return take_data();
  if (kind == "rotate") return rotate(num_of(j.at("radians")));
  if (kind == "translate") return translate(num_of(j.at("metres")));
  if (kind == "store") {
    const auto name = j.at("store").get<std::string>();
    for (int i = 0; i < 256; ++i) {
      const auto c = static_cast<beliefs::StoreCommand>(i);
      if (name == beliefs::store_command_name(c)) return store_command(c);
    }
    throw std::invalid_argument(fmt::format("unknown store command \"{}\"", name));
  }
  throw std::invalid_argument(fmt::format("unknown command kind \"{}\" (take_data, rotate, translate, store)", kind));
}

const char* status_text(wp::Status s) {
  switch (s) {
    case wp::Status::Ok: return "ok";
    case wp::Status::EmptyFrame: return "empty_frame";
    case wp::Status::NoPlanes: return "no_planes";
    case wp::Status::NoFloor: return "no_floor";
  }
  return "?";
}
wp::Status status_of(const std::string& s) {
  for (auto v : {wp::Status::Ok, wp::Status::EmptyFrame, wp::Status::NoPlanes, wp::Status::NoFloor})
    if (s == status_text(v)) return v;
  throw std::invalid_argument(fmt::format("unknown percept status \"{}\"", s));
}
}  // namespace

nlohmann::json to_json(const wp::WpSet& w) {
  json planes = json::array(), cylinders = json::array(), lines = json::array(), points = json::array();
  for (const auto& p : w.planes)
    planes.push_back({{"normal", vec(p.normal)}, {"offset_m", num(p.offset_m)}, {"rms_m", num(p.rms_m)}, {"support", p.support},
                      {"centroid", vec(p.centroid)}, {"area_m2", num(p.area_m2)},
                      {"extent_m", json::array({num(p.extent_m.x()), num(p.extent_m.y())})}, {"extent_axis", vec(p.extent_axis)}});
  for (const auto& c : w.cylinders)
    cylinders.push_back({{"axis_point", vec(c.axis_point)}, {"axis", vec(c.axis)}, {"radius_m", num(c.radius_m)}, {"length_m", num(c.length_m)},
                         {"rms_m", num(c.rms_m)}, {"support", c.support}, {"area_m2", num(c.area_m2)}, {"convex", c.convex}});
  for (const auto& l : w.lines)
    lines.push_back({{"point", vec(l.point)}, {"direction", vec(l.direction)}, {"plane_a", l.plane_a}, {"plane_b", l.plane_b},
                     {"uncertainty", num(l.uncertainty)}, {"t_min", num(l.t_min)}, {"t_max", num(l.t_max)}, {"bounded", l.bounded}});
  for (const auto& p : w.points)
    points.push_back({{"position", vec(p.position)}, {"planes", json::array({p.plane_a, p.plane_b, p.plane_c})}, {"uncertainty", num(p.uncertainty)},
                      {"corner", static_cast<int>(p.corner)}});
  json j{{"status", status_text(w.status)}, {"message", w.message}, {"planes", planes}, {"cylinders", cylinders}, {"lines", lines},
         {"points", points}, {"floor", w.floor}, {"clear_ahead_m", num(w.clear_ahead_m)}, {"floor_ahead_m", num(w.floor_ahead_m)}};
  if (w.world_frame) {
    const auto& f = *w.world_frame;
    j["world_frame"] = {{"robot_T_world", mat(f.robot_T_world)},
                        {"planes", json::array({f.planes[0], f.planes[1], f.planes[2]})},
                        {"score", num(f.score)},
                        {"uncertainty", json::array({num(f.uncertainty[0]), num(f.uncertainty[1]), num(f.uncertainty[2])})}};
  }
  return j;
}

Expected<wp::WpSet> wp_set_from_json(const nlohmann::json& j) {
  try {
    wp::WpSet w;
    w.status = status_of(j.at("status").get<std::string>());
    w.message = j.at("message").get<std::string>();
    for (const auto& p : j.at("planes")) {
      wp::Plane x;
      x.normal = vec_of(p.at("normal"));
      x.offset_m = num_of(p.at("offset_m"));
      x.rms_m = num_of(p.at("rms_m"));
      x.support = p.at("support").get<std::size_t>();
      x.centroid = vec_of(p.at("centroid"));
      x.area_m2 = num_of(p.at("area_m2"));
      const auto& e = p.at("extent_m");
      if (!e.is_array() || e.size() != 2) throw std::invalid_argument("extent_m must have 2 numbers");
      x.extent_m = {num_of(e[0]), num_of(e[1])};
      x.extent_axis = vec_of(p.at("extent_axis"));
      w.planes.push_back(std::move(x));
    }
    for (const auto& c : j.at("cylinders")) {
      wp::Cylinder x;
      x.axis_point = vec_of(c.at("axis_point"));
      x.axis = vec_of(c.at("axis"));
      x.radius_m = num_of(c.at("radius_m"));
      x.length_m = num_of(c.at("length_m"));
      x.rms_m = num_of(c.at("rms_m"));
      x.support = c.at("support").get<std::size_t>();
      x.area_m2 = num_of(c.at("area_m2"));
      x.convex = c.at("convex").get<bool>();
      w.cylinders.push_back(std::move(x));
    }
    for (const auto& l : j.at("lines")) {
      wp::Line x;
      x.point = vec_of(l.at("point"));
      x.direction = vec_of(l.at("direction"));
      x.plane_a = l.at("plane_a").get<int>();
      x.plane_b = l.at("plane_b").get<int>();
      x.uncertainty = num_of(l.at("uncertainty"));
      x.t_min = num_of(l.at("t_min"));
      x.t_max = num_of(l.at("t_max"));
      x.bounded = l.at("bounded").get<bool>();
      w.lines.push_back(std::move(x));
    }
    for (const auto& p : j.at("points")) {
      wp::Point x;
      x.position = vec_of(p.at("position"));
      const auto& planes = p.at("planes");
      if (!planes.is_array() || planes.size() != 3) throw std::invalid_argument("a point's planes must be 3 indices");
      x.plane_a = planes[0].get<int>(), x.plane_b = planes[1].get<int>(), x.plane_c = planes[2].get<int>();
      x.uncertainty = num_of(p.at("uncertainty"));
      const int corner = p.at("corner").get<int>();
      if (corner < 0 || corner > 2) throw std::invalid_argument(fmt::format("corner kind {} (0 unknown, 1 concave, 2 convex)", corner));
      x.corner = static_cast<geom::CornerKind>(corner);
      w.points.push_back(std::move(x));
    }
    w.floor = j.at("floor").get<int>();
    if (w.floor < -1 || w.floor >= static_cast<int>(w.planes.size())) throw std::invalid_argument(fmt::format("floor {} is not a plane's index", w.floor));
    w.clear_ahead_m = num_of(j.at("clear_ahead_m"));
    w.floor_ahead_m = num_of(j.at("floor_ahead_m"));
    if (j.contains("world_frame")) {
      const auto& f = j.at("world_frame");
      wp::WorldFrame x;
      x.robot_T_world = mat_of(f.at("robot_T_world"));
      const auto& planes = f.at("planes");
      const auto& u = f.at("uncertainty");
      if (!planes.is_array() || planes.size() != 3 || !u.is_array() || u.size() != 3)
        throw std::invalid_argument("the world frame's planes and uncertainty must have 3 entries");
      for (std::size_t i = 0; i < 3; ++i) {
        x.planes[i] = planes[i].get<int>();
        x.uncertainty[i] = num_of(u[i]);
      }
      x.score = num_of(f.at("score"));
      w.world_frame = x;
    }
    return w;
  } catch (const std::exception& e) {
    return Error{ErrorCode::Parse, fmt::format("percept: {}", e.what())};
  }
}

nlohmann::json to_json(const IntentionState& s) {
  json pending = json::array();
  for (const auto& c : s.pending) pending.push_back(command_json(c));
  json j{{"goal", s.goal},       {"plan", s.plan},         {"state", s.state},       {"target", s.target},
         {"pending", pending},   {"plan_started", s.plan_started}, {"bumped", s.bumped}, {"failures", s.failures},
         {"plans_done", s.plans_done}};
  j["percept"] = s.percept ? to_json(*s.percept) : json();
  if (!s.frames.is_null()) j["frames"] = s.frames;
  if (!s.suspended.is_null()) j["suspended"] = s.suspended;
  return j;
}

Expected<IntentionState> intention_from_json(const nlohmann::json& j) {
  try {
    IntentionState s;
    s.goal = j.at("goal").get<std::string>();
    s.plan = j.at("plan").get<std::string>();
    s.state = j.at("state").get<std::string>();
    s.target = j.at("target").get<std::string>();
    for (const auto& c : j.at("pending")) s.pending.push_back(command_of(c));
    s.plan_started = j.at("plan_started").get<bool>();
    s.bumped = j.at("bumped").get<bool>();
    s.failures = j.at("failures").get<int>();
    s.plans_done = j.at("plans_done").get<std::vector<std::string>>();
    if (j.contains("frames")) s.frames = j.at("frames");
    if (j.contains("suspended")) s.suspended = j.at("suspended");
    if (const auto& p = j.at("percept"); !p.is_null()) {
      auto w = wp_set_from_json(p);
      if (!w) return w.error();
      s.percept = std::move(*w);
    }
    return s;
  } catch (const std::exception& e) {
    return Error{ErrorCode::Parse, fmt::format("intention: {}", e.what())};
  }
}

}  // namespace wpca::executor
