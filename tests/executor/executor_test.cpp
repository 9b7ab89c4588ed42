// Unit tests of the plan executor (services/executor): the BDI cycle over the
// plan IR against a fake Ports that records every cycle, serves scripted
// percepts and bumps, and applies the store commands to a BeliefView the test
// controls (or, where the beliefs themselves matter, to a real BeliefStore).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "wpca/beliefs/store.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/perception/types.hpp"
#include "wpca/wplang/standard_skills.hpp"

#include "fake_ports.hpp"

namespace {
using namespace wpca_executor_test;

// --- 1. goal choice ---------------------------------------------------------

// Beliefs open (uncertainty inf: uncertain() holds) until the fake closes them.
const char* kGoalBeliefs = R"(
belief a_open : FACT = 0 uncertainty inf;
belief b_open : FACT = 0 uncertainty inf;
belief never  : FACT = 0 uncertainty 0;
)";

TEST(GoalChoice, HigherPriorityGoalRunsFirstAndAFalseGoalIsSkipped) {
  LOAD(p, load_text("goals", std::string(kGoalBeliefs) + R"(
plan pa { start: rotate(1 deg) -> done; }
plan pb { start: rotate(2 deg) -> done; }
plan pc { start: rotate(3 deg) -> done; }
goal gb priority 2 achieve pb when uncertain(b_open);
goal gc priority 0 achieve pc when uncertain(never);
goal ga priority 1 achieve pa when uncertain(a_open);
)"));
  FakePorts ports(p.program);
  ASSERT_EQ(ports.setup_error, "");
  // Each plan closes its goal: pa's rotation a_open, pb's b_open.
  ports.on_command = [](std::uint64_t, const Command& c, executor::BeliefView& v) {
    if (c.kind != Kind::Rotate) return;
    if (std::abs(c.value - deg(1)) < 1e-12) set_uncertainty(v, "a_open", 0.0);
    if (std::abs(c.value - deg(2)) < 1e-12) set_uncertainty(v, "b_open", 0.0);
  };
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::NoGoal);
  ASSERT_EQ(r.reports.size(), 2u);
  EXPECT_EQ(r.reports[0].goal, "ga");
  EXPECT_EQ(r.reports[0].plan, "pa");
  EXPECT_NEAR(r.reports[0].command.value, deg(1), 1e-12);
  EXPECT_EQ(r.reports[1].goal, "gb");
  EXPECT_EQ(r.reports[1].plan, "pb");
  EXPECT_NEAR(r.reports[1].command.value, deg(2), 1e-12);
  EXPECT_EQ(r.done, (std::vector<std::string>{"pa", "pb"}));
}

TEST(GoalChoice, EqualGoalPrioritiesAreOrderedByThePlansOwnPriority) {
  LOAD(p, load_text("goals", std::string(kGoalBeliefs) + R"(
plan p_low  { priority 5; start: rotate(1 deg) -> done; }
plan p_high { priority 2; start: rotate(2 deg) -> done; }
plan p_none { start: rotate(3 deg) -> done; }
goal g_none priority 1 achieve p_none when uncertain(a_open) or uncertain(b_open);
goal g_low  priority 1 achieve p_low  when uncertain(a_open);
goal g_high priority 1 achieve p_high when uncertain(b_open);
)"));
  FakePorts ports(p.program);
  ASSERT_EQ(ports.setup_error, "");
  ports.on_command = [](std::uint64_t, const Command& c, executor::BeliefView& v) {
    if (c.kind != Kind::Rotate) return;
    if (std::abs(c.value - deg(1)) < 1e-12) set_uncertainty(v, "a_open", 0.0);
    if (std::abs(c.value - deg(2)) < 1e-12) set_uncertainty(v, "b_open", 0.0);
  };
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::NoGoal);
  // p_high (2) before p_low (5); a plan without a priority comes last, and
  // by then its goal no longer holds.
  EXPECT_EQ(r.done, (std::vector<std::string>{"p_high", "p_low"}));
  ASSERT_EQ(r.reports.size(), 2u);
  EXPECT_EQ(r.reports[0].goal, "g_high");
  EXPECT_EQ(r.reports[1].goal, "g_low");
}

TEST(GoalChoice, APlanWhoseOwnWhenIsFalseIsFilteredOut) {
  LOAD(p, load_text("goals", std::string(kGoalBeliefs) + R"(
plan p_blocked { priority 0; when uncertain(never); start: rotate(9 deg) -> done; }
plan p_ok { start: rotate(1 deg) -> done; }
goal g_blocked priority 0 achieve p_blocked when uncertain(a_open);
goal g_ok priority 1 achieve p_ok when uncertain(a_open);
)"));
  FakePorts ports(p.program);
  ASSERT_EQ(ports.setup_error, "");
  ports.on_command = [](std::uint64_t, const Command& c, executor::BeliefView& v) {
    if (c.kind == Kind::Rotate) set_uncertainty(v, "a_open", 0.0);
  };
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::NoGoal);
  ASSERT_EQ(r.reports.size(), 1u);
  EXPECT_EQ(r.reports[0].goal, "g_ok");
  EXPECT_EQ(r.reports[0].plan, "p_ok");
  EXPECT_NEAR(r.reports[0].command.value, deg(1), 1e-12);
}

TEST(GoalChoice, NoGoalWhoseWhenHoldsFinishesWithNoGoal) {
  LOAD(p, load_text("goals", std::string(kGoalBeliefs) + R"(
plan pa { start: rotate(1 deg) -> done; }
goal ga priority 1 achieve pa when uncertain(never);
)"));
  FakePorts ports(p.program);
  const RunLog r = run_all(p.plans, ports);
  EXPECT_EQ(r.finish, Finish::NoGoal) << trace_of(r);
  EXPECT_TRUE(ports.received.empty());
}

TEST(GoalChoice, APlanThatEndsWithoutActingWhileItsGoalHoldsFailsTheRun) {
  // idle reaches `done` without an action; nothing changed, so its goal
  // would be chosen again and again within one step: the run must end, not spin.
  LOAD(p, load_text("goals", std::string(kGoalBeliefs) + R"(
plan idle { start: if known(never) -> done else rotate(1 deg) -> done; }
goal g_idle priority 1 achieve idle when known(never);
)"));
  FakePorts ports(p.program);
  executor::ExecutorOptions o;
  o.max_cycles = 10;
  const RunLog r = run_all(p.plans, ports, o);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::Failed);
  EXPECT_NE(r.why.find("idle"), std::string::npos) << r.why;
  EXPECT_NE(r.why.find("without an action"), std::string::npos) << r.why;
  EXPECT_TRUE(ports.received.empty());
  {
    // Under --plan it is simply done.
    FakePorts forced(p.program);
    executor::ExecutorOptions f;
    f.plan = "idle";
    const RunLog d = run_all(p.plans, forced, f);
    EXPECT_EQ(d.finish, Finish::PlanDone) << trace_of(d);
    EXPECT_EQ(d.done, std::vector<std::string>{"idle"});
    EXPECT_TRUE(forced.received.empty());
  }
}

TEST(GoalChoice, APlanMayEndWithoutActingAfterItHasActed) {
  // The last transition has no action, but the plan acted in an earlier
  // cycle: it is done normally, and the goals choose again.
  LOAD(p, load_text("goals", std::string(kGoalBeliefs) + R"(
plan pa { start: rotate(1 deg) -> s1; s1: if known(never) -> done else rotate(2 deg) -> done; }
goal ga priority 1 achieve pa when uncertain(a_open);
)"));
  FakePorts ports(p.program);
  ports.on_command = [](std::uint64_t, const Command&, executor::BeliefView& v) { set_uncertainty(v, "a_open", 0.0); };
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::NoGoal);
  EXPECT_EQ(r.done, std::vector<std::string>{"pa"});
  ASSERT_EQ(ports.received.size(), 1u);
  EXPECT_NEAR(ports.received[0].second.value, deg(1), 1e-12);
}

// --- 2. --plan ----------------------------------------------------------------

TEST(ForcedPlan, RunsThatPlanOnceAndFinishesWithPlanDone) {
  LOAD(p, load_text("forced", std::string(kGoalBeliefs) + R"(
plan pa { start: rotate(1 deg) -> done; }
plan pb { start: rotate(2 deg) -> s1; s1: translate(1 m) -> done; }
goal ga priority 1 achieve pa when uncertain(a_open);
)"));
  {
    // The goal would run pa again and again.
    FakePorts ports(p.program);
    executor::ExecutorOptions o;
    o.max_cycles = 5;
    const RunLog r = run_all(p.plans, ports, o);
    EXPECT_EQ(r.finish, Finish::MaxCycles) << trace_of(r);
    EXPECT_EQ(ports.received.size(), 5u);
  }
  for (const std::string name : {"pa", "pb"}) {
    FakePorts ports(p.program);
    executor::ExecutorOptions o;
    o.plan = name;
    const RunLog r = run_all(p.plans, ports, o);
    SCOPED_TRACE(trace_of(r));
    EXPECT_EQ(r.finish, Finish::PlanDone);
    EXPECT_EQ(r.done, std::vector<std::string>{name});
    EXPECT_EQ(ports.received.size(), name == "pa" ? 1u : 2u);
    for (const auto& c : r.reports) {
      EXPECT_EQ(c.plan, name);
      EXPECT_EQ(c.goal, "");
    }
  }
}

TEST(ForcedPlan, AnUnknownPlanIsAnErrorNamingItAndListingThePlans) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/drive_square.wp"));
  FakePorts ports(p.program);
  executor::ExecutorOptions o;
  o.plan = "drive_circle";
  auto brain = executor::Executor::create(p.plans, ports, o);
  ASSERT_FALSE(brain);
  const std::string& m = brain.error().message;
  EXPECT_NE(m.find("drive_circle"), std::string::npos) << m;
  for (const char* plan : {"drive_square", "drive_square_ccw", "drive_square_by_hand", "find_floor_plane", "shutdown"})
    EXPECT_NE(m.find(plan), std::string::npos) << plan << " is not listed: " << m;
  EXPECT_TRUE(ports.received.empty());
}

TEST(ForcedPlan, AProgramWithoutGoalsNeedsAPlan) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/drive_square.wp"));
  ASSERT_TRUE(p.plans.goals.empty());
  FakePorts ports(p.program);
  auto brain = executor::Executor::create(p.plans, ports);
  ASSERT_FALSE(brain);
  EXPECT_NE(brain.error().message.find("goal"), std::string::npos) << brain.error().message;
  EXPECT_NE(brain.error().message.find("--plan"), std::string::npos) << brain.error().message;
}

// --- 3. FSM stepping -----------------------------------------------------------

TEST(FsmStepping, DriveSquareByHandIsFourTranslationsAndRotationsInSeqOrder) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/drive_square.wp"));
  FakePorts ports(p.program);
  executor::ExecutorOptions o;
  o.plan = "drive_square_by_hand";
  const RunLog r = run_all(p.plans, ports, o);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  ASSERT_EQ(ports.received.size(), 8u);
  const std::vector<std::string> states{"start", "s1", "s2", "s3", "s4", "s5", "s6", "s7"};
  ASSERT_EQ(r.reports.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    const auto& [seq, c] = ports.received[i];
    EXPECT_EQ(seq, i + 1);
    EXPECT_EQ(r.reports[i].seq, i + 1);
    EXPECT_EQ(r.reports[i].state, states[i]);
    if (i % 2 == 0) {
      EXPECT_EQ(c.kind, Kind::Translate) << i;
      EXPECT_NEAR(c.value, 1.0, 1e-12) << i;
    } else {
      EXPECT_EQ(c.kind, Kind::Rotate) << i;
      EXPECT_NEAR(c.value, M_PI / 2, 1e-12) << i;
    }
  }
}

TEST(FsmStepping, FirstSeqNumbersTheCycles) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/drive_square.wp"));
  FakePorts ports(p.program);
  executor::ExecutorOptions o;
  o.plan = "drive_square_by_hand";
  o.first_seq = 41;
  auto brain = executor::Executor::create(p.plans, ports, o);
  ASSERT_TRUE(brain) << brain.error().message;
  EXPECT_EQ((*brain)->run(), Finish::PlanDone) << (*brain)->why();
  ASSERT_EQ(ports.received.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) EXPECT_EQ(ports.received[i].first, 41 + i);
  EXPECT_EQ((*brain)->next_seq(), 49u);
  EXPECT_EQ((*brain)->cycles(), 8u);
}

TEST(FsmStepping, DriveSquareTraceGivesFourOneMetreSidesAndQuarterTurns) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/drive_square.wp"));
  for (const std::string name : {"drive_square", "drive_square_ccw"}) {
    SCOPED_TRACE(name);
    FakePorts ports(p.program);
    executor::ExecutorOptions o;
    o.plan = name;
    const RunLog r = run_all(p.plans, ports, o);
    SCOPED_TRACE(trace_of(r));
    EXPECT_EQ(r.finish, Finish::PlanDone);
    int translations = 0, rotations = 0;
    for (std::size_t i = 0; i < ports.received.size(); ++i) {
      const auto& [seq, c] = ports.received[i];
      EXPECT_EQ(seq, i + 1);
      EXPECT_EQ(r.reports[i].state, "start");  // one transition, several cycles
      if (c.kind == Kind::Translate) {
        ++translations;
        EXPECT_NEAR(c.value, 1.0, 1e-9) << i;
        if (i > 0) {
          EXPECT_EQ(ports.received[i - 1].second.kind, Kind::Rotate) << "two translations in a row at " << i;
        }
      } else {
        ASSERT_EQ(c.kind, Kind::Rotate) << i;
        ++rotations;
        EXPECT_NEAR(std::abs(c.value), M_PI / 2, 1e-9) << i;
      }
    }
    EXPECT_EQ(translations, 4);
    EXPECT_GE(rotations, 3);
    EXPECT_LE(rotations, 4);
    ASSERT_FALSE(ports.received.empty());
    EXPECT_EQ(ports.received.front().second.kind, Kind::Translate);  // the first side is straight ahead (dir (0,1))
  }
}

TEST(FsmStepping, ATransitionWithSeveralStepsIsOneCycleEachInOrder) {
  LOAD(p, load_text("steps", import_symmbot() + R"(
plan steps {
  start: forget_non_floor(), take_data -> s1;
  s1:    rotate(10 deg), translate(0.5 m), set_plan_done() -> done;
}
)"));
  FakePorts ports(p.program);
  executor::ExecutorOptions o;
  o.plan = "steps";
  const RunLog r = run_all(p.plans, ports, o);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  ASSERT_EQ(r.reports.size(), 5u);
  EXPECT_EQ(r.reports[0].command, executor::store_command(beliefs::StoreCommand::ForgetNonFloor));
  EXPECT_EQ(r.reports[1].command, executor::take_data());
  EXPECT_EQ(r.reports[0].state, "start");
  EXPECT_EQ(r.reports[1].state, "start");
  EXPECT_EQ(r.reports[2].command.kind, Kind::Rotate);
  EXPECT_NEAR(r.reports[2].command.value, deg(10), 1e-12);
  EXPECT_EQ(r.reports[3].command.kind, Kind::Translate);
  EXPECT_NEAR(r.reports[3].command.value, 0.5, 1e-12);
  EXPECT_EQ(r.reports[4].command, executor::store_command(beliefs::StoreCommand::SetPlanDone));
  for (std::size_t i = 2; i < 5; ++i) EXPECT_EQ(r.reports[i].state, "s1");
  EXPECT_EQ(r.reports[0].action, "forget_non_floor");
  EXPECT_EQ(r.reports[1].action, "take_data");
  EXPECT_EQ(r.reports[4].action, "set_plan_done");
  // The fake applied it: belief 12 is set.
  ASSERT_NE(ports.view.find("plan_done"), nullptr);
  EXPECT_EQ(ports.view.find("plan_done")->as<beliefs::FactValue>().value, 1.0);
}

// --- 4. Find World Frame against scripted percepts -------------------------------

TEST(FindWorldFrame, WalksTheStatesUntilACornerIsInViewThenAdoptsIt) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/find_world_frame.wp"));
  FakePorts ports(p.program);
  // Seven frames without a world frame (only the floor: rotate_to turns 45°,
  // translate_to stays, distance_to_wall is the 1 m step), then one with it.
  for (int i = 0; i < 7; ++i) ports.percepts.push_back(percept());
  ports.percepts.push_back(percept({plane({1, 0, 0}, -1.0, 4.0), plane({0, 1, 0}, -1.0, 4.0)}, true));
  executor::ExecutorOptions o;
  o.plan = "find_world_frame";
  const RunLog r = run_all(p.plans, ports, o);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  const std::vector<std::pair<std::string, std::string>> expected{
      {"start", "take_data"},
      {"s1", "rotate(45.0 deg)"},
      {"s2", "forget_non_floor"},
      {"s2", "take_data"},
      {"s3", "translate(0.00 m)"},
      {"s4", "forget_non_floor"},
      {"s4", "take_data"},
      {"s5", "rotate(45.0 deg)"},
      {"s6", "forget_non_floor"},
      {"s6", "take_data"},
      {"s7", "rotate(-90.0 deg)"},
      {"s8", "forget_non_floor"},
      {"s8", "take_data"},
      {"s9", "rotate(-45.0 deg)"},
      {"s10", "forget_non_floor"},
      {"s10", "take_data"},
      {"s11", "translate(1.00 m)"},
      {"s12", "forget_non_floor"},
      {"s12", "take_data"},
      {"s5", "rotate(45.0 deg)"},  // s13: no corner, "-> s5" without an action
      {"s6", "forget_non_floor"},
      {"s6", "take_data"},  // the frame with the world frame
      {"s14", "adopt_world_frame"},
      {"s15", "set_plan_done"},  // localized: the first corner is the world frame
  };
  ASSERT_EQ(r.reports.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(r.reports[i].seq, i + 1);
    EXPECT_EQ(r.reports[i].plan, "find_world_frame");
    EXPECT_EQ(r.reports[i].state, expected[i].first) << "cycle " << i + 1;
    EXPECT_EQ(r.reports[i].action, expected[i].second) << "cycle " << i + 1;
  }
  EXPECT_TRUE(ports.percepts.empty());
  EXPECT_TRUE(ports.view.world_frame_known());
  EXPECT_EQ(ports.view.find("plan_done")->as<beliefs::FactValue>().value, 1.0);
  EXPECT_EQ(r.done, std::vector<std::string>{"find_world_frame"});
}

TEST(FindWorldFrame, ACornerInTheFirstFrameGoesStraightToState14) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/find_world_frame.wp"));
  FakePorts ports(p.program);
  ports.percepts.push_back(percept({plane({1, 0, 0}, -1.0, 4.0), plane({0, 1, 0}, -1.0, 4.0)}, true));
  executor::ExecutorOptions o;
  o.plan = "find_world_frame";
  const RunLog r = run_all(p.plans, ports, o);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  ASSERT_EQ(r.reports.size(), 3u);
  EXPECT_EQ(r.reports[0].action, "take_data");
  EXPECT_EQ(r.reports[1].state, "s14");
  EXPECT_EQ(r.reports[1].action, "adopt_world_frame");
  EXPECT_EQ(r.reports[2].state, "s15");
  EXPECT_EQ(r.reports[2].action, "set_plan_done");
}

TEST(FindWorldFrame, GoalsRunFindFloorFirstThenTheWorldFrameThenShutdown) {
  // With a real store: the floor is found from the first frame (find_floor_plane),
  // then find_world_frame (the corner is in its first frame), then shutdown.
  LOAD(p, executor::load_program(kSource + "/examples/plans/find_world_frame.wp"));
  FakePorts ports(p.program, /*real_store=*/true);
  ASSERT_EQ(ports.setup_error, "");
  ports.percepts.push_back(percept());
  wp::WpSet corner = percept({plane({1, 0, 0}, -1.0, 4.0), plane({0, 1, 0}, -1.0, 4.0)}, true);
  corner.world_frame->robot_T_world.translation() = Eigen::Vector3d(-1, -1, 0);
  ports.percepts.push_back(corner);
  const RunLog r = run_all(p.plans, ports);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::Terminated);
  EXPECT_EQ(r.done, (std::vector<std::string>{"find_floor_plane", "find_world_frame", "shutdown"}));
  ASSERT_FALSE(r.reports.empty());
  EXPECT_EQ(r.reports.front().goal, "gravity_vector");
  EXPECT_EQ(r.reports.back().goal, "finish");
  EXPECT_EQ(r.reports.back().action, "terminate");
  EXPECT_TRUE(ports.store->world_frame_known());
}

// --- 5. rotate_to / translate_to -----------------------------------------------

struct Facing {
  Eigen::Vector3d normal;
  double expected_rad;
};

TEST(Skills, RotateToLargestPlaneFacesIt) {
  LOAD(p, load_text("rotate_to", import_symmbot() + R"(
plan face { start: take_data -> s1; s1: rotate_to(largest_plane()) -> done; }
)"));
  // The plane's normal points back at the robot; the robot must face -normal.
  // A CCW turn θ takes +Y to (-sin θ, cos θ).
  const std::vector<Facing> cases{
      {{1, 0, 0}, M_PI / 2},                         // a wall on the left (-X): turn left 90°
      {{-1, 0, 0}, -M_PI / 2},                       // on the right: turn right 90°
      {{0, -1, 0}, 0.0},                             // straight ahead: no turn
      {{1, -1, 0}, M_PI / 4},                        // ahead on the left
      {{-std::sqrt(3.0), -1, 0}, -M_PI / 3},         // 60° to the right
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(fmt::format("normal ({}, {}, {})", c.normal.x(), c.normal.y(), c.normal.z()));
    FakePorts ports(p.program);
    // The floor is larger but is not a candidate; a smaller plane straight ahead loses.
    ports.percepts.push_back(percept({plane({0, -1, 0}, -3.0, 1.0), plane(c.normal, -2.0, 6.0)}));
    executor::ExecutorOptions o;
    o.plan = "face";
    const RunLog r = run_all(p.plans, ports, o);
    SCOPED_TRACE(trace_of(r));
    EXPECT_EQ(r.finish, Finish::PlanDone);
    ASSERT_EQ(ports.received.size(), 2u);
    const Command& turn = ports.received[1].second;
    EXPECT_EQ(turn.kind, Kind::Rotate);
    EXPECT_NEAR(turn.value, c.expected_rad, 1e-9);
    // The turn does take +Y to -normal.
    const Eigen::Vector2d forward(-std::sin(turn.value), std::cos(turn.value));
    const Eigen::Vector2d want = -Eigen::Vector2d(c.normal.x(), c.normal.y()).normalized();
    EXPECT_NEAR((forward - want).norm(), 0.0, 1e-9);
  }
}

TEST(Skills, RotateToWithOnlyTheFloorInViewTurns45Degrees) {
  LOAD(p, load_text("rotate_to", import_symmbot() + R"(
plan face { start: take_data -> s1; s1: rotate_to(largest_plane()) -> done; }
)"));
  FakePorts ports(p.program);
  ports.percepts.push_back(percept());
  executor::ExecutorOptions o;
  o.plan = "face";
  const RunLog r = run_all(p.plans, ports, o);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  ASSERT_EQ(ports.received.size(), 2u);
  EXPECT_EQ(ports.received[1].second.kind, Kind::Rotate);
  EXPECT_NEAR(ports.received[1].second.value, M_PI / 4, 1e-12);
}

TEST(Skills, TranslateToStopsAtTheStandOff) {
  LOAD(p, load_text("translate_to", import_symmbot() + R"(
plan approach { start: take_data -> s1; s1: translate_to(largest_plane()) -> done; }
plan approach_wall { start: take_data -> s1; s1: translate(distance_to_wall()) -> done; }
)"));
  for (const std::string name : {"approach", "approach_wall"}) {
    SCOPED_TRACE(name);
    FakePorts ports(p.program);
    // A wall straight ahead at 4 m: n = (0,-1,0), n·x = d at y = 4: d = -4.
    ports.percepts.push_back(percept({plane({0, -1, 0}, -4.0, 8.0)}));
    executor::ExecutorOptions o;
    o.plan = name;
    const RunLog r = run_all(p.plans, ports, o);
    SCOPED_TRACE(trace_of(r));
    EXPECT_EQ(r.finish, Finish::PlanDone);
    ASSERT_EQ(ports.received.size(), 2u);
    EXPECT_EQ(ports.received[1].second.kind, Kind::Translate);
    EXPECT_NEAR(ports.received[1].second.value, 2.5, 1e-9);
  }
  {
    // Nearer than the stand-off: no move (never backwards).
    FakePorts ports(p.program);
    ports.percepts.push_back(percept({plane({0, -1, 0}, -1.0, 8.0)}));
    executor::ExecutorOptions o;
    o.plan = "approach";
    const RunLog r = run_all(p.plans, ports, o);
    ASSERT_EQ(ports.received.size(), 2u) << trace_of(r);
    EXPECT_NEAR(ports.received[1].second.value, 0.0, 1e-12);
  }
}

// Issue 19: a plane almost parallel to the heading meets +Y 38 m ahead;
// translate_to asked motion for all of it. It has distance_to_wall's range
// cap: beyond the Kinect's 4.5 m, one 1 m step.
TEST(Skills, TranslateToAPlaneBeyondTheSensorRangeTakesOneWallStep) {
  LOAD(p, load_text("translate_to", import_symmbot() + R"(
plan approach { start: take_data -> s1; s1: translate_to(largest_plane()) -> done; }
plan approach_wall { start: take_data -> s1; s1: translate(distance_to_wall()) -> done; }
)"));
  // A wall 2 m to the left, turned 3° towards the heading: n·(0, t, 0) = d meets +Y at t = 2 / sin 3° = 38.2 m.
  const double tilt = 3.0 * M_PI / 180.0;
  const Eigen::Vector3d n(std::cos(tilt), -std::sin(tilt), 0.0);
  for (const std::string name : {"approach", "approach_wall"}) {
    SCOPED_TRACE(name);
    FakePorts ports(p.program);
    ports.percepts.push_back(percept({plane(n, -2.0, 8.0)}));
    executor::ExecutorOptions o;
    o.plan = name;
    const RunLog r = run_all(p.plans, ports, o);
    SCOPED_TRACE(trace_of(r));
    ASSERT_EQ(ports.received.size(), 2u);
    EXPECT_EQ(ports.received[1].second.kind, Kind::Translate);
    EXPECT_NEAR(ports.received[1].second.value, executor::SkillConfig{}.wall_step_m, 1e-9);
  }
}

// --- 6. the reactive check ---------------------------------------------------

TEST(Reactive, ABumpIsFollowedByABackOffAndThePlanContinues) {
  LOAD(p, load_text("reactive", import_symmbot() + R"(
plan drive {
  start: translate(1 m) -> s1;
  s1:    rotate(90 deg) -> s2;
  s2:    translate(2 m), translate(3 m) -> s3;
  s3:    rotate(-90 deg) -> done;
}
)"));
  FakePorts ports(p.program);
  // The first translation bumps (end of a transition), and the first of s2's
  // two (in the middle of one). The back-offs are translations too: they
  // take the script's entries in between.
  ports.bumps = {true, false, true, false};
  executor::ExecutorOptions o;
  o.plan = "drive";
  const RunLog r = run_all(p.plans, ports, o);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  struct Want {
    Kind kind;
    double value;
    bool reactive;
    std::string state;
  };
  const std::vector<Want> want{
      {Kind::Translate, 1.0, false, "start"}, {Kind::Translate, -0.3, true, ""},  {Kind::Rotate, M_PI / 2, false, "s1"},
      {Kind::Translate, 2.0, false, "s2"},    {Kind::Translate, -0.3, true, ""},  {Kind::Translate, 3.0, false, "s2"},
      {Kind::Rotate, -M_PI / 2, false, "s3"},
  };
  ASSERT_EQ(r.reports.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(r.reports[i].seq, i + 1);
    EXPECT_EQ(r.reports[i].command.kind, want[i].kind);
    EXPECT_NEAR(r.reports[i].command.value, want[i].value, 1e-12);
    EXPECT_EQ(r.reports[i].reactive, want[i].reactive);
    if (want[i].reactive) {
      EXPECT_EQ(r.reports[i].plan, "avoid_obstacle");
      EXPECT_EQ(r.reports[i].action, "translate(-0.30 m)");
    } else {
      EXPECT_EQ(r.reports[i].plan, "drive");
      EXPECT_EQ(r.reports[i].state, want[i].state);
    }
  }
  EXPECT_TRUE(r.reports[0].result.bumped);
  EXPECT_EQ(r.done, std::vector<std::string>{"drive"});
}

TEST(Reactive, NoBumpNoBackOff) {
  LOAD(p, load_text("reactive", import_symmbot() + R"(
plan drive { start: translate(1 m) -> s1; s1: translate(1 m) -> done; }
)"));
  FakePorts ports(p.program);
  executor::ExecutorOptions o;
  o.plan = "drive";
  const RunLog r = run_all(p.plans, ports, o);
  EXPECT_EQ(r.finish, Finish::PlanDone);
  ASSERT_EQ(r.reports.size(), 2u) << trace_of(r);
  for (const auto& c : r.reports) EXPECT_FALSE(c.reactive);
}

// --- 7. how a run ends --------------------------------------------------------

TEST(RunEnd, APortsErrorFailsTheRunNamingTheCycle) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/drive_square.wp"));
  FakePorts ports(p.program);
  ports.fail_at[3] = "motion service is gone";
  executor::ExecutorOptions o;
  o.plan = "drive_square_by_hand";
  auto brain = executor::Executor::create(p.plans, ports, o);
  ASSERT_TRUE(brain) << brain.error().message;
  EXPECT_EQ((*brain)->run(), Finish::Failed);
  const std::string& why = (*brain)->why();
  EXPECT_NE(why.find("cycle 3"), std::string::npos) << why;
  EXPECT_NE(why.find("motion service is gone"), std::string::npos) << why;
  EXPECT_EQ(ports.received.size(), 3u);
  // Finished: a further step does nothing.
  CycleReport report;
  EXPECT_EQ((*brain)->step(report), Finish::Failed);
  EXPECT_EQ(ports.received.size(), 3u);
}

TEST(RunEnd, MaxCyclesEndsTheRun) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/find_world_frame.wp"));
  FakePorts ports(p.program, /*real_store=*/true);
  ASSERT_EQ(ports.setup_error, "");
  // The floor is found, then the world frame never: find_world_frame loops.
  executor::ExecutorOptions o;
  o.max_cycles = 50;
  for (int i = 0; i < 100; ++i) ports.percepts.push_back(percept());
  const RunLog r = run_all(p.plans, ports, o);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::MaxCycles);
  EXPECT_EQ(ports.received.size(), 50u);
  EXPECT_NE(r.why.find("50"), std::string::npos) << r.why;
  EXPECT_EQ(r.reports.back().plan, "find_world_frame");
}

TEST(RunEnd, TheStopCallbackStopsTheRun) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/drive_square.wp"));
  FakePorts ports(p.program);
  executor::ExecutorOptions o;
  o.plan = "drive_square_by_hand";
  auto brain = executor::Executor::create(p.plans, ports, o);
  ASSERT_TRUE(brain) << brain.error().message;
  int seen = 0;
  const Finish f = (*brain)->run([&](const CycleReport&) { ++seen; }, [&] { return seen >= 3; });
  EXPECT_EQ(f, Finish::Stopped);
  EXPECT_EQ(seen, 3);
  EXPECT_EQ(ports.received.size(), 3u);
  EXPECT_FALSE((*brain)->why().empty());
  CycleReport report;
  EXPECT_EQ((*brain)->step(report), Finish::Stopped);
  EXPECT_EQ(ports.received.size(), 3u);
}

TEST(RunEnd, TerminateEndsTheRun) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/find_world_frame.wp"));
  FakePorts ports(p.program);
  executor::ExecutorOptions o;
  o.plan = "shutdown";
  const RunLog r = run_all(p.plans, ports, o);
  EXPECT_EQ(r.finish, Finish::Terminated) << trace_of(r);
  ASSERT_EQ(ports.received.size(), 1u);
  EXPECT_EQ(ports.received[0].second, executor::store_command(beliefs::StoreCommand::Terminate));
  EXPECT_EQ(ports.view.find("terminate")->as<beliefs::ActionValue>().state, 1.0);
}

// --- 8. a trace with an actuator the robot lacks --------------------------------

// (A program that declares its robot cannot trace an actuator it lacks: a
// compile error. One without a robot compiles; the executor refuses at the step.)
TEST(Actuators, ACameraTraceFailsTheRobotHasNoCamera) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/straight_line_watching.wp"));
  {
    FakePorts ports(p.program);
    executor::ExecutorOptions o;
    o.plan = "scan_path";
    const RunLog r = run_all(p.plans, ports, o);
    SCOPED_TRACE(trace_of(r));
    EXPECT_EQ(r.finish, Finish::Failed);
    EXPECT_NE(r.why.find("scan_path"), std::string::npos) << r.why;
    EXPECT_NE(r.why.find("no camera actuator"), std::string::npos) << r.why;
    EXPECT_TRUE(ports.received.empty());  // nothing reached the robot
  }
  {
    // go_then_scan drives the base first, then fails at the camera trace.
    FakePorts ports(p.program);
    executor::ExecutorOptions o;
    o.plan = "go_then_scan";
    const RunLog r = run_all(p.plans, ports, o);
    SCOPED_TRACE(trace_of(r));
    EXPECT_EQ(r.finish, Finish::Failed);
    EXPECT_NE(r.why.find("no camera actuator"), std::string::npos) << r.why;
    ASSERT_EQ(ports.received.size(), 2u);
    EXPECT_EQ(ports.received[0].second.kind, Kind::Rotate);
    EXPECT_NEAR(ports.received[0].second.value, -M_PI / 4, 1e-9);  // dir (1,1): 45° right of forward
    EXPECT_EQ(ports.received[1].second.kind, Kind::Translate);
    EXPECT_NEAR(ports.received[1].second.value, 2.0, 1e-9);
  }
}

// --- 9. every standard skill is bound -------------------------------------------

TEST(Registry, EveryStandardSkillIsBound) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/find_world_frame.wp"));
  FakePorts ports(p.program);
  auto brain = executor::Executor::create(p.plans, ports);
  ASSERT_TRUE(brain) << brain.error().message;
  const auto& registry = (*brain)->registry();
  EXPECT_TRUE(registry.unbound().empty()) << fmt::format("{}", fmt::join(registry.unbound(), ", "));
  ASSERT_EQ(lang::skill::kStandardSkillNames.size(), lang::skill::kStandardSkillCount);
  for (const auto name : lang::skill::kStandardSkillNames) EXPECT_TRUE(registry.is_bound(name)) << name;
  EXPECT_FALSE(registry.is_bound("fly"));
}

// --- 10. uncertain() / known() ---------------------------------------------------

TEST(Beliefs, UncertainUntilFindFloorThenKnown) {
  LOAD(p, load_text("known", import_symmbot() + R"(
plan probe {
  start: if uncertain(floor) and not known(floor) take_data -> s1 else rotate(-1 deg) -> done;
  s1:    find_floor() -> s2;
  s2:    if known(floor) and not uncertain(floor) and known(gravity) rotate(1 deg) -> done else rotate(2 deg) -> done;
}
)"));
  FakePorts ports(p.program, /*real_store=*/true);
  ASSERT_EQ(ports.setup_error, "");
  ASSERT_NE(ports.view.find("floor"), nullptr);
  EXPECT_TRUE(std::isinf(beliefs::BeliefStore::uncertainty_level(*ports.view.find("floor"))));
  wp::WpSet w;
  w.planes.push_back(floor_plane(0.005));
  w.floor = 0;
  ports.percepts.push_back(w);
  executor::ExecutorOptions o;
  o.plan = "probe";
  const RunLog r = run_all(p.plans, ports, o);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  ASSERT_EQ(r.reports.size(), 3u);
  EXPECT_EQ(r.reports[0].action, "take_data");  // uncertain(floor) held
  EXPECT_EQ(r.reports[1].action, "find_floor");
  EXPECT_EQ(r.reports[2].command.kind, Kind::Rotate);
  EXPECT_NEAR(r.reports[2].command.value, deg(1), 1e-12);  // known(floor) held
  const auto* floor = ports.view.find("floor");
  ASSERT_NE(floor, nullptr);
  EXPECT_NEAR(beliefs::BeliefStore::uncertainty_level(*floor), 0.005, 1e-9);
}

TEST(Beliefs, WithoutAFloorInViewItStaysUncertain) {
  LOAD(p, load_text("known", import_symmbot() + R"(
plan probe {
  start: take_data -> s1;
  s1:    find_floor() -> s2;
  s2:    if known(floor) rotate(1 deg) -> done else rotate(2 deg) -> done;
}
)"));
  FakePorts ports(p.program, /*real_store=*/true);
  ASSERT_EQ(ports.setup_error, "");
  wp::WpSet w;
  w.planes.push_back(plane({0, -1, 0}, -3.0, 8.0));  // a wall, no floor
  ports.percepts.push_back(w);
  executor::ExecutorOptions o;
  o.plan = "probe";
  const RunLog r = run_all(p.plans, ports, o);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::PlanDone);
  ASSERT_EQ(r.reports.size(), 3u);
  EXPECT_NEAR(r.reports[2].command.value, deg(2), 1e-12);
}

TEST(Beliefs, KnownThresholdComesFromTheOptions) {
  LOAD(p, load_text("threshold", R"(
belief half : FACT = 0 uncertainty 0.05;
plan probe { start: if known(half) rotate(1 deg) -> done else rotate(2 deg) -> done; }
)"));
  for (const double threshold : {0.1, 0.01}) {
    FakePorts ports(p.program);
    ASSERT_EQ(ports.setup_error, "");
    executor::ExecutorOptions o;
    o.plan = "probe";
    o.skills.known_threshold = threshold;
    const RunLog r = run_all(p.plans, ports, o);
    ASSERT_EQ(r.reports.size(), 1u) << trace_of(r);
    EXPECT_NEAR(r.reports[0].command.value, threshold > 0.05 ? deg(1) : deg(2), 1e-12) << threshold;
  }
}


// --- 11. resuming exactly (issue 19 §4) -------------------------------------------


TEST(Resume, AHalfDoneTraceRunsOnlyItsPendingCommands) {
  // drive_square is one transition: a trace of 7 commands (4 sides, 3 turns between them).
  LOAD(p, executor::load_program(kSource + "/examples/plans/drive_square.wp"));
  executor::ExecutorOptions o;
  o.plan = "drive_square";
  FakePorts whole_ports(p.program);
  const RunLog whole = run_all(p.plans, whole_ports, o);
  ASSERT_EQ(whole.finish, Finish::PlanDone) << trace_of(whole);
  ASSERT_EQ(whole.reports.size(), 7u);

  FakePorts ports(p.program);
  const CutRun r = run_cut(p.plans, ports, o, 3);
  EXPECT_EQ(r.first, Finish::MaxCycles);
  EXPECT_EQ(r.intention.plan, "drive_square");
  EXPECT_EQ(r.intention.state, "start");
  EXPECT_EQ(r.intention.target, "done");
  EXPECT_EQ(r.intention.pending.size(), 4u) << r.saved;
  EXPECT_TRUE(r.intention.plan_started);
  EXPECT_EQ(r.finish, Finish::PlanDone) << r.why;
  // Seven cycles in all, numbered 1..7, the same commands as the run without a cut.
  EXPECT_EQ(cycles_text(r.reports), cycles_text(whole.reports));
  EXPECT_EQ(ports.commands(), whole_ports.commands());
  EXPECT_EQ(r.done, std::vector<std::string>{"drive_square"});
}

TEST(Resume, EveryCutOfFindWorldFrameByGoalsResumesToTheSameRun) {
  // Goals choose (find the floor, the world frame, shutdown) over a real
  // store; a cut after any cycle, resumed, gives the same cycles: the goal,
  // the plan, the FSM state, the queued actions and the last percept (which
  // the next state's guards read) all come back.
  LOAD(p, executor::load_program(kSource + "/examples/plans/find_world_frame.wp"));
  const auto script = [] {
    std::deque<wp::WpSet> s;
    for (int i = 0; i < 8; ++i) s.push_back(percept({plane({0, -1, 0}, -3.0, 6.0)}));
    wp::WpSet corner = percept({plane({1, 0, 0}, -1.0, 4.0), plane({0, 1, 0}, -1.0, 4.0)}, true);
    corner.world_frame->robot_T_world.translation() = Eigen::Vector3d(-1, -1, 0);
    s.push_back(corner);
    return s;
  };
  FakePorts whole_ports(p.program, /*real_store=*/true);
  ASSERT_EQ(whole_ports.setup_error, "");
  whole_ports.percepts = script();
  const RunLog whole = run_all(p.plans, whole_ports);
  ASSERT_EQ(whole.finish, Finish::Terminated) << trace_of(whole);
  ASSERT_GT(whole.reports.size(), 20u) << trace_of(whole);
  const auto want = cycles_text(whole.reports);
  for (std::uint64_t cut = 1; cut < whole.reports.size(); ++cut) {
    SCOPED_TRACE(fmt::format("cut after cycle {}", cut));
    FakePorts ports(p.program, /*real_store=*/true);
    ports.percepts = script();
    const CutRun r = run_cut(p.plans, ports, {}, cut);
    EXPECT_EQ(r.first, Finish::MaxCycles);
    EXPECT_EQ(r.finish, Finish::Terminated) << r.why << "\n" << r.saved;
    EXPECT_EQ(cycles_text(r.reports), want) << r.saved;
    EXPECT_EQ(r.done, whole.done);
    EXPECT_EQ(ports.store->world_frame_known(), whole_ports.store->world_frame_known());
  }
}

TEST(Resume, ACutBetweenABumpAndItsBackOffBacksOffFirst) {
  LOAD(p, load_text("reactive", import_symmbot() + R"(
plan drive {
  start: translate(1 m) -> s1;
  s1:    rotate(90 deg) -> s2;
  s2:    translate(2 m), translate(3 m) -> s3;
  s3:    rotate(-90 deg) -> done;
}
)"));
  executor::ExecutorOptions o;
  o.plan = "drive";
  FakePorts whole_ports(p.program);
  whole_ports.bumps = {true, false, true, false};
  const RunLog whole = run_all(p.plans, whole_ports, o);
  ASSERT_EQ(whole.finish, Finish::PlanDone) << trace_of(whole);
  ASSERT_EQ(whole.reports.size(), 7u);
  for (std::uint64_t cut = 1; cut < whole.reports.size(); ++cut) {
    SCOPED_TRACE(fmt::format("cut after cycle {}", cut));
    FakePorts ports(p.program);
    ports.bumps = {true, false, true, false};
    const CutRun r = run_cut(p.plans, ports, o, cut);
    // Cycles 1 and 4 bump: cut right after one, the resumed run backs off first.
    EXPECT_EQ(r.intention.bumped, cut == 1 || cut == 4) << r.saved;
    EXPECT_EQ(r.finish, Finish::PlanDone) << r.why;
    EXPECT_EQ(cycles_text(r.reports), cycles_text(whole.reports));
  }
}

TEST(Resume, AFinishedForcedPlanStaysFinished) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/drive_square.wp"));
  executor::ExecutorOptions o;
  o.plan = "drive_square_by_hand";
  FakePorts ports(p.program);
  auto first = executor::Executor::create(p.plans, ports, o);
  ASSERT_TRUE(first) << first.error().message;
  ASSERT_EQ((*first)->run(), Finish::PlanDone);
  const auto saved = (*first)->intention();
  EXPECT_TRUE(saved.plan.empty());
  EXPECT_TRUE(saved.plan_started);
  auto again = executor::Executor::create(p.plans, ports, o);
  ASSERT_TRUE(again) << again.error().message;
  ASSERT_TRUE((*again)->resume(saved));
  EXPECT_EQ((*again)->run(), Finish::PlanDone);
  EXPECT_EQ(ports.received.size(), 8u);  // not one cycle more
}

TEST(Resume, AnIntentionTheProgramLacksIsRefusedAndChangesNothing) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/drive_square.wp"));
  executor::ExecutorOptions o;
  o.plan = "drive_square_by_hand";
  FakePorts ports(p.program);
  auto brain = executor::Executor::create(p.plans, ports, o);
  ASSERT_TRUE(brain) << brain.error().message;
  executor::IntentionState bad;
  bad.plan = "drive_square_by_hand";
  bad.state = "s99";
  bad.target = "done";
  auto r = (*brain)->resume(bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("s99"), std::string::npos) << r.error().message;
  bad.plan = "no_such_plan";
  r = (*brain)->resume(bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("no_such_plan"), std::string::npos) << r.error().message;
  bad.plan = "drive_square";  // not the --plan this executor runs
  bad.state = "start";
  r = (*brain)->resume(bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("--plan drive_square_by_hand"), std::string::npos) << r.error().message;
  // check() asks the same without ports.
  EXPECT_FALSE(executor::Executor::check(p.plans, o, &bad));
  // Unchanged: it runs the plan from its start.
  EXPECT_EQ((*brain)->run(), Finish::PlanDone);
  EXPECT_EQ(ports.received.size(), 8u);
}

TEST(Resume, TheIntentionRoundTripsThroughJsonExactly) {
  executor::IntentionState s;
  s.goal = "world_frame";
  s.plan = "find_world_frame";
  s.state = "s3";
  s.target = "s4";
  s.pending = {executor::rotate(0.1 + 0.2), executor::translate(-1.0 / 3.0), executor::take_data(),
               executor::store_command(beliefs::StoreCommand::ForgetNonFloor)};
  s.plan_started = false;
  s.bumped = true;
  s.failures = 2;
  s.plans_done = {"find_floor_plane"};
  wp::WpSet w = percept({plane({1, 0.3, 0}, -1.0 / 7.0, 4.25, 0.0123456789)}, true);
  w.world_frame->robot_T_world.translation() = Eigen::Vector3d(-1.0 / 3.0, 2.0 / 3.0, 1e-17);
  w.world_frame->score = 0.7;
  w.planes[1].extent_m = {2.5, 1.0 / 9.0};
  w.lines.push_back({});
  w.lines.back().point = Eigen::Vector3d(0.1, 0.2, 0.3);
  w.lines.back().bounded = true;
  w.points.push_back({Eigen::Vector3d(1, 2, 3), 0, 1, 2, 0.01, geom::CornerKind::Concave});
  w.clear_ahead_m = std::numeric_limits<double>::infinity();
  w.floor_ahead_m = 2.0 / 3.0;
  s.percept = w;
  const std::string text = executor::to_json(s).dump();
  auto back = executor::intention_from_json(nlohmann::json::parse(text));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(executor::to_json(*back).dump(), text);
  EXPECT_EQ(back->pending, s.pending);
  ASSERT_TRUE(back->percept);
  EXPECT_EQ(back->percept->clear_ahead_m, std::numeric_limits<double>::infinity());
  EXPECT_EQ(back->percept->planes[1].offset_m, -1.0 / 7.0);  // bit for bit
  EXPECT_EQ(back->percept->planes[1].normal, w.planes[1].normal);
  EXPECT_EQ(back->percept->world_frame->robot_T_world.matrix(), w.world_frame->robot_T_world.matrix());
  EXPECT_EQ(back->percept->points.at(0).corner, geom::CornerKind::Concave);
  EXPECT_TRUE(back->bumped);
  EXPECT_EQ(back->failures, 2);
  // A malformed one is an Error naming the problem, not an exception.
  auto broken = executor::intention_from_json(nlohmann::json::parse(R"({"goal": "", "plan": "p"})"));
  EXPECT_FALSE(broken);
  auto wrong = nlohmann::json::parse(text);
  wrong["pending"][0]["kind"] = "jump";
  broken = executor::intention_from_json(wrong);
  ASSERT_FALSE(broken);
  EXPECT_NE(broken.error().message.find("jump"), std::string::npos) << broken.error().message;
}

TEST(Resume, ARunPausesOnlyWhereMayPauseSaysSoAndAtMostSoManyCyclesLater) {
  // may_pause: false while the services hold what a saved run would lose (wpca
  // run: the store's world-frame candidate in memory). Ctrl-C and
  // --max-cycles wait for it, up to max_deferred_cycles.
  LOAD(p, executor::load_program(kSource + "/examples/plans/drive_square.wp"));
  executor::ExecutorOptions o;
  o.plan = "drive_square_by_hand";  // 8 cycles
  {
    FakePorts ports(p.program);
    o.max_cycles = 3;
    o.may_pause = [&ports] { return ports.received.size() >= 5; };
    const RunLog r = run_all(p.plans, ports, o);
    EXPECT_EQ(r.finish, Finish::MaxCycles) << trace_of(r);
    EXPECT_EQ(ports.received.size(), 5u);
  }
  {
    FakePorts ports(p.program);
    o.max_cycles = 400;
    o.may_pause = [&ports] { return ports.received.size() >= 4; };
    auto brain = executor::Executor::create(p.plans, ports, o);
    ASSERT_TRUE(brain) << brain.error().message;
    EXPECT_EQ((*brain)->run({}, [&ports] { return ports.received.size() >= 2; }), Finish::Stopped);
    EXPECT_EQ(ports.received.size(), 4u);
  }
  {
    FakePorts ports(p.program);
    o.max_cycles = 3;
    o.max_deferred_cycles = 2;
    o.may_pause = [] { return false; };
    const RunLog r = run_all(p.plans, ports, o);
    EXPECT_EQ(r.finish, Finish::MaxCycles) << trace_of(r);
    EXPECT_EQ(ports.received.size(), 5u);
  }
}

// --- 12. checks before anything runs, and why a run failed --------------------------

TEST(Check, RefusesAMissingPlanWithoutPorts) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/find_world_frame.wp"));
  executor::ExecutorOptions o;
  o.plan = "nosuchplan";
  auto r = executor::Executor::check(p.plans, o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("--plan nosuchplan"), std::string::npos) << r.error().message;
  o.plan = "find_world_frame";
  EXPECT_TRUE(executor::Executor::check(p.plans, o));
  EXPECT_TRUE(executor::Executor::check(p.plans, {}));
}

TEST(RunEnd, APortsErrorIsTheServicesAPlanErrorIsTheProgram) {
  LOAD(p, executor::load_program(kSource + "/examples/plans/drive_square.wp"));
  {
    FakePorts ports(p.program);
    ports.fail_at[2] = "service 'motion' of robot 'fake' is gone";
    executor::ExecutorOptions o;
    o.plan = "drive_square_by_hand";
    auto brain = executor::Executor::create(p.plans, ports, o);
    ASSERT_TRUE(brain) << brain.error().message;
    EXPECT_EQ((*brain)->run(), Finish::Failed);
    EXPECT_TRUE((*brain)->failed_in_ports());
  }
  {
    LOAD(q, executor::load_program(kSource + "/examples/plans/straight_line_watching.wp"));
    FakePorts ports(q.program);
    executor::ExecutorOptions o;
    o.plan = "scan_path";  // a camera trace on a robot without a camera: the program's fault
    auto brain = executor::Executor::create(q.plans, ports, o);
    ASSERT_TRUE(brain) << brain.error().message;
    EXPECT_EQ((*brain)->run(), Finish::Failed);
    EXPECT_FALSE((*brain)->failed_in_ports());
  }
}

}  // namespace

// --- quantities (issue 21 §1) --------------------------------------------------

namespace {

// Arithmetic operands are evaluated when the step runs, in SI units: the
// distance to the plane in view minus 1 m, twice a length, an angle halved.
TEST(Quantities, ArithmeticArgumentsAreEvaluatedWhenTheStepRuns) {
  LOAD(p, load_text("arith", import_symmbot() + R"(
plan approach {
  start: take_data -> s1;
  s1: translate(distance_to(largest_plane()) - 1 m), translate(2 * 0.3 m - 10 cm), rotate((90 deg - 10 deg) / 2) -> s2;
  s2: if distance_to(largest_plane()) * 2 > 3 m -> done else rotate(1 deg) -> done;
}
)"));
  FakePorts ports(p.program);
  ports.percepts.push_back(percept({plane({0, -1, 0}, -2.5, 6.0)}));  // a wall 2.5 m ahead
  executor::ExecutorOptions o;
  o.plan = "approach";
  const RunLog r = run_all(p.plans, ports, o);
  SCOPED_TRACE(trace_of(r));
  ASSERT_EQ(r.finish, Finish::PlanDone) << r.why;
  const auto cmds = ports.commands();
  ASSERT_EQ(cmds.size(), 4u);
  EXPECT_EQ(cmds[1].kind, Kind::Translate);
  EXPECT_NEAR(cmds[1].value, 1.5, 1e-12);
  EXPECT_NEAR(cmds[2].value, 0.5, 1e-12);
  EXPECT_EQ(cmds[3].kind, Kind::Rotate);
  EXPECT_NEAR(cmds[3].value, deg(40), 1e-12);
}

// A division by zero at run time is an error naming the step's place in the
// file, never a silent infinity handed to the motors.
TEST(Quantities, ADivisionByZeroIsAnErrorNamingTheStep) {
  LOAD(p, load_text("divide", import_symmbot() + R"(
plan divide {
  start: translate(1 m / (2 - 2)) -> done;
}
)"));
  FakePorts ports(p.program);
  executor::ExecutorOptions o;
  o.plan = "divide";
  const RunLog r = run_all(p.plans, ports, o);
  SCOPED_TRACE(trace_of(r));
  EXPECT_EQ(r.finish, Finish::Failed);
  EXPECT_NE(r.why.find("division by zero"), std::string::npos) << r.why;
  EXPECT_NE(r.why.find("line 4:"), std::string::npos) << r.why;  // the import, the plan, its start state
  EXPECT_TRUE(ports.commands().empty()) << "a command went out";
}

}  // namespace
