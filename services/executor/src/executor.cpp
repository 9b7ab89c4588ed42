// The BDI cycle (thesis Algorithm 2, §3.6.2; analyzer §3.6.6; plans §3.6.7).
#include "wpca/executor/executor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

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
    if (const auto* pose = ports->beliefs().find("robot_pose"); pose && pose->type == beliefs::BeliefType::Pose && pose->value.size() == 16)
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
    if (cycle_count >= options.max_cycles) {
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

Finish Executor::step(CycleReport& report) { return impl_->step(report); }

Finish Executor::run(const std::function<void(const CycleReport&)>& on_cycle, const std::function<bool()>& stop) {
  CycleReport report;
  for (;;) {
    if (stop && stop()) {
      impl_->why = "stopped (interrupted)";
      return impl_->finish = Finish::Stopped;
    }
    const Finish f = step(report);
    if (report.seq != 0 && on_cycle) on_cycle(report);
    if (f != Finish::Running) return f;
  }
}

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
