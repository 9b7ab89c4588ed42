// The BDI cycle (thesis Algorithm 2, §3.6.2; analyzer §3.6.6; plans §3.6.7).
#include "wpca/executor/executor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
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

struct Executor::Impl {
  lang::PlanProgram program;
  Ports* ports = nullptr;
  ExecutorOptions options;
  lang::SkillRegistry registry;
  SkillContext context;

  // The intention: a plan (and the goal it serves) and where its FSM is.
  int goal = -1, plan = -1;
  std::int32_t state = 0;
  std::vector<Command> queue;  // the cycles of the transition under way
  std::int32_t target = lang::kDone;
  bool forced_plan_started = false;

  std::uint64_t seq = 1, cycle_count = 0;
  Finish finish = Finish::Running;
  std::string why;
  int failures = 0;
  std::vector<std::string> done;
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

  const std::string& goal_name() const { return goal >= 0 ? program.goals[static_cast<std::size_t>(goal)].name : no_goal; }
  const std::string& plan_name() const { return plan >= 0 ? program.plans[static_cast<std::size_t>(plan)].name : no_plan; }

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

  Expected<Value> operand(const lang::Operand& o, lang::ValueType want) {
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
      case K::Wp: return Value{lang::skill::WpRef{o.text}};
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

  // --- the analyzer and the filter (§3.6.6): the next intention
  Expected<bool> select() {
    if (!options.plan.empty()) {
      if (forced_plan_started) return false;
      const auto* p = program.find_plan(options.plan);
      plan = static_cast<int>(p - program.plans.data());
      goal = -1;
      forced_plan_started = true;
      return true;
    }
    std::vector<std::size_t> order(program.goals.size());
    std::iota(order.begin(), order.end(), 0);
    auto plan_priority = [&](std::size_t g) {
      const auto& goal = program.goals[g];
      return goal.plan_index >= 0 ? program.plans[static_cast<std::size_t>(goal.plan_index)].priority.value_or(std::numeric_limits<std::int64_t>::max())
                                  : std::numeric_limits<std::int64_t>::max();
    };
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      const auto pa = program.goals[a].priority, pb = program.goals[b].priority;
      return pa != pb ? pa < pb : plan_priority(a) < plan_priority(b);
    });
    for (std::size_t g : order) {
      const auto& candidate = program.goals[g];
      if (candidate.plan_index < 0) continue;
      auto applies = holds(candidate.when);
      if (!applies) return applies.error();
      if (!*applies) continue;
      auto feasible = holds(program.plans[static_cast<std::size_t>(candidate.plan_index)].when);
      if (!feasible) return feasible.error();
      if (!*feasible) continue;
      goal = static_cast<int>(g);
      plan = candidate.plan_index;
      return true;
    }
    return false;
  }

  // Enters states until one queues at least one cycle (or the plan ends).
  Expected<std::monostate> plan_ahead() {
    const auto& p = program.plans[static_cast<std::size_t>(plan)];
    for (int hops = 0; hops < 64; ++hops) {
      if (state == lang::kDone) return std::monostate{};
      const auto& s = p.states.at(static_cast<std::size_t>(state));
      const lang::Transition* taken = nullptr;
      for (const auto& t : s.transitions) {
        auto ok = holds(t.guard);
        if (!ok) return ok.error();
        if (*ok) {
          taken = &t;
          break;
        }
      }
      if (!taken) return at(s.range, fmt::format("plan {}, state {}: no transition applies", p.name, s.name));
      context.out.clear();
      for (const auto& step : taken->steps) {
        if (step.kind == lang::Step::Kind::Skill) {
          auto r = call(step.skill);
          if (!r) return r.error();
        } else {
          if (step.trace.actuator != lang::Actuator::Base)
            return at(step.trace.range, fmt::format("trace {} with {}: this robot has only its base to move (no {} actuator)",
                                                    step.trace.shape.empty() ? step.trace.wp : step.trace.shape,
                                                    lang::actuator_name(step.trace.actuator), lang::actuator_name(step.trace.actuator)));
          for (const auto& m : step.trace.commands)
            context.out.push_back(m.op == lang::MotionCommand::Op::Rotate ? rotate(m.a) : translate(m.a));
        }
      }
      target = taken->target;
      if (!context.out.empty()) {
        queue = std::move(context.out);
        context.out.clear();
        return std::monostate{};
      }
      state = target;  // a transition without actions (state 13's "-> s5")
    }
    return Error{ErrorCode::Invalid, fmt::format("plan {}: 64 transitions without an action (a loop that never acts)", p.name)};
  }

  // Whether the run may pause now, `deferred` cycles after it was asked to.
  bool pausable(std::uint64_t deferred) const { return !options.may_pause || deferred >= options.max_deferred_cycles || options.may_pause(); }
  std::optional<std::uint64_t> stop_asked_at;  // the cycle count when stop() first said so

  void fail_plan(const std::string& message) {
    ++failures;
    why = fmt::format("plan {} failed: {}", plan_name(), message);
    queue.clear();
    plan = goal = -1;
    if (failures >= options.max_plan_failures || !options.plan.empty()) finish = Finish::Failed;
  }

  Finish step(CycleReport& report) {
    report = {};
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
      bool selected_now = false;  // the intention was chosen in this step (no cycle has run since)
      while (queue.empty()) {
        if (plan < 0) {
          auto chosen = select();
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
          state = program.plans[static_cast<std::size_t>(plan)].start;
          selected_now = true;
        }
        if (auto r = plan_ahead(); !r) {
          fail_plan(r.error().message);
          if (finish != Finish::Running) return finish;
          continue;
        }
        if (queue.empty()) {  // reached `done` without a further action
          done.push_back(plan_name());
          if (selected_now && options.plan.empty()) {
            // Chosen and done without a cycle: nothing changed, so the same
            // goal would choose it again, forever, inside this one step.
            why = fmt::format("plan {} (goal {}) reached done without an action while its goal still holds", plan_name(), goal_name());
            plan = goal = -1;
            return finish = Finish::Failed;
          }
          plan = goal = -1;
        }
      }
      command = queue.front();
      queue.erase(queue.begin());
    }

    report.seq = seq;
    report.goal = reactive ? "reactive" : goal_name();
    report.plan = reactive ? "avoid_obstacle" : plan_name();
    report.state = reactive ? "" : program.plans[static_cast<std::size_t>(plan)].states.at(static_cast<std::size_t>(state)).name;
    report.command = command;
    report.action = describe(command);
    report.reactive = reactive;

    auto result = ports->run(seq, command);
    ++seq;
    ++cycle_count;
    if (!result) {
      why = fmt::format("cycle {} ({}): {}", report.seq, report.action, result.error().message);
      ports_failed = true;
      return finish = Finish::Failed;
    }
    if (command.kind == Command::Kind::TakeData) report.match = match(*result);
    report.result = *result;
    if (command.kind == Command::Kind::TakeData) context.percept = result->percept;
    if (command.kind == Command::Kind::Translate) context.last_bumped = result->bumped;
    if (command.kind == Command::Kind::Rotate) context.last_bumped = false;
    if (reactive) context.last_bumped = false;

    if (!reactive && queue.empty()) {
      failures = 0;
      state = target;
      if (state == lang::kDone) {
        done.push_back(plan_name());
        plan = goal = -1;
      }
    }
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

IntentionState Executor::intention() const {
  const Impl& m = *impl_;
  IntentionState s;
  s.goal = m.goal >= 0 ? m.program.goals[static_cast<std::size_t>(m.goal)].name : "";
  if (m.plan >= 0) {
    const auto& p = m.program.plans[static_cast<std::size_t>(m.plan)];
    s.plan = p.name;
    if (m.state >= 0 && static_cast<std::size_t>(m.state) < p.states.size()) s.state = p.states[static_cast<std::size_t>(m.state)].name;
    else if (m.state == lang::kDone) s.state = "done";
    s.target = m.target >= 0 && static_cast<std::size_t>(m.target) < p.states.size() ? p.states[static_cast<std::size_t>(m.target)].name : "done";
    s.pending = m.queue;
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
  int plan = -1, goal = -1;
  std::int32_t state = 0, target = lang::kDone;
  if (!s.plan.empty()) {
    const auto* p = m.program.find_plan(s.plan);
    if (!p) return Error{ErrorCode::NotFound, fmt::format("resume: the program has no plan '{}' (the saved intention's)", s.plan)};
    if (!m.options.plan.empty() && m.options.plan != s.plan)
      return Error{ErrorCode::Invalid, fmt::format("resume: the saved intention is plan '{}', not --plan {}", s.plan, m.options.plan)};
    plan = static_cast<int>(p - m.program.plans.data());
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
    state = *st;
    target = *tg;
    if (!s.goal.empty()) {
      for (std::size_t g = 0; g < m.program.goals.size(); ++g)
        if (m.program.goals[g].name == s.goal) goal = static_cast<int>(g);
      if (goal < 0) return Error{ErrorCode::NotFound, fmt::format("resume: the program has no goal '{}' (the saved intention's)", s.goal)};
      if (m.program.goals[static_cast<std::size_t>(goal)].plan_index != plan)
        return Error{ErrorCode::Invalid, fmt::format("resume: goal '{}' does not achieve plan '{}'", s.goal, s.plan)};
    }
  } else if (!s.pending.empty() || !s.goal.empty()) {
    return Error{ErrorCode::Invalid, "resume: a saved intention without a plan has a goal or pending cycles"};
  }
  if (s.failures < 0) return Error{ErrorCode::Invalid, fmt::format("resume: failures must be >= 0, got {}", s.failures)};
  m.plan = plan;
  m.goal = goal;
  m.state = state;
  m.target = target;
  m.queue = s.pending;
  m.forced_plan_started = s.plan_started || (!m.options.plan.empty() && plan >= 0);
  m.context.last_bumped = s.bumped;
  m.failures = s.failures;
  m.done = s.plans_done;
  m.context.percept = s.percept;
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
