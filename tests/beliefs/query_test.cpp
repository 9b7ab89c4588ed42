// Shape queries (§3.6.5; idl/wpca.idl ShapeQueryRequest): patterns, Unicode
// spellings, where-constraints, named queries, and their errors.
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <string_view>
#include <set>

#include <fmt/format.h>

#include "scenes.hpp"
#include "wpca/wplang/query_properties.hpp"

namespace wpca::beliefs {
namespace {

using namespace test;

// A room seen from inside, localized at its (0,0) corner, plus a box.
class Queries : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto T = robot_at(1.2, 1.2, 135.0 * M_PI / 180);
    ASSERT_TRUE(store.revise(frame(1, {floor_plane(), west_wall(), south_wall(), east_wall(), north_wall()}, T, true)));
    const WorldPlane top{{0, 0, 1}, 0.3, {3.25, 1.2, 0.3}, 0.2};
    const WorldPlane west{{-1, 0, 0}, -3.0, {3.0, 1.2, 0.15}, 0.12};
    const WorldPlane south{{0, -1, 0}, -1.0, {3.25, 1.0, 0.15}, 0.15};
    ASSERT_TRUE(store.revise(frame(2, {top, west, south}, T)));
  }
  std::vector<BeliefType> types(const QueryResult& r) {
    std::vector<BeliefType> t;
    for (const auto& b : r.matches) t.push_back(b.type);
    return t;
  }
  BeliefStore store = symmbot_store();
};

TEST_F(Queries, CornerPatternFindsCornersAndTheWorldFrame) {
  auto r = store.query("e wr [R x R] wr Z3");
  ASSERT_TRUE(r) << r.error().message;
  std::size_t corners = 0, frames = 0;
  for (const auto& b : r->matches) {
    corners += b.type == BeliefType::Corner;
    frames += b.type == BeliefType::WorldFrame;
  }
  EXPECT_EQ(corners, 6u);  // four room corners, the box's top corner and where it stands on the floor
  EXPECT_EQ(frames, 1u);
  EXPECT_EQ(r->total_matches, r->matches.size());
  EXPECT_TRUE(std::is_sorted(r->matches.begin(), r->matches.end(), [](const Belief& a, const Belief& b) { return a.id < b.id; }));
}

TEST_F(Queries, UnicodeAndAsciiSpellingsAgree) {
  auto ascii = store.query("e wr [R x R] wr Z3"), unicode = store.query("e ≀ [ℜ×ℜ] ≀ Z₃"), plain = store.query("R2 wr Z3");
  ASSERT_TRUE(ascii && unicode && plain) << (unicode ? "" : unicode.error().message);
  EXPECT_EQ(unicode->matches, ascii->matches);
  EXPECT_EQ(plain->matches, ascii->matches);
}

TEST_F(Queries, PairPatternFindsOppositeWalls) {
  auto r = store.query("[RxR] wr Z2");
  ASSERT_TRUE(r);
  std::size_t walls = 0;
  for (const auto& b : r->matches) {
    EXPECT_EQ(b.type, BeliefType::PlanePair);
    walls += std::abs(b.as<PlanePairValue>().separation_m - 5.0) < 1e-6 || std::abs(b.as<PlanePairValue>().separation_m - 4.0) < 1e-6;
  }
  EXPECT_EQ(walls, 2u);  // west-east (5 m) and south-north (4 m)
  EXPECT_EQ(r->total_matches, 4u);  // and each wall with the box face opposite it
}

TEST_F(Queries, PlaneSpellingsAreOneSignature) {
  const std::size_t planes = store.ids_of(BeliefType::Plane).size();
  for (const char* q : {"R2", "[R x R]", "e wr R2", "e ≀ ℜ²"}) {
    auto r = store.query(q);
    ASSERT_TRUE(r) << q;
    EXPECT_EQ(r->total_matches, planes) << q;
  }
}

TEST_F(Queries, WhereConstraintsFilter) {
  auto walls = store.query("e wr R2 where normal perp gravity");
  ASSERT_TRUE(walls) << walls.error().message;
  EXPECT_EQ(walls->total_matches, 6u);  // four walls, two box sides
  auto horizontal = store.query("e wr R2 where normal parallel gravity");
  ASSERT_TRUE(horizontal);
  EXPECT_EQ(horizontal->total_matches, 2u);  // floor and box top
  auto big = store.query("e wr R2 where normal perp gravity and area > 1");
  ASSERT_TRUE(big);
  EXPECT_EQ(big->total_matches, 4u);
  auto concave = store.query("e wr [R x R] wr Z3 where kind == concave");
  ASSERT_TRUE(concave) << concave.error().message;
  EXPECT_EQ(concave->total_matches, 4u);
  auto convex = store.query("e wr [R x R] wr Z3 where kind == convex");
  ASSERT_TRUE(convex);
  EXPECT_EQ(convex->total_matches, 2u);
  auto low = store.query("R2 where height < 50 cm and normal parallel (0, 0, 1)");
  ASSERT_TRUE(low) << low.error().message;
  EXPECT_EQ(low->total_matches, 2u);
  auto far = store.query("[R x R] wr Z2 where separation >= 4 m and uncertainty < 0.1");
  ASSERT_TRUE(far);
  EXPECT_EQ(far->total_matches, 2u);
}

TEST_F(Queries, NamedQueriesFromTheRobotFile) {
  auto walls = store.query("walls"), same = store.query("e wr R2 where normal perp gravity");
  ASSERT_TRUE(walls && same);
  EXPECT_EQ(walls->matches, same->matches);
  auto opposite = store.query("opposite_walls");
  ASSERT_TRUE(opposite);
  EXPECT_GE(opposite->total_matches, 2u);
  for (const auto& b : opposite->matches) EXPECT_EQ(b.type, BeliefType::PlanePair);
  auto missing = store.query("no_such_query");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::NotFound);
  EXPECT_NE(missing.error().message.find("opposite_walls, walls"), std::string::npos) << missing.error().message;
}

TEST_F(Queries, StarIsEveryBeliefAndMaxResultsBoundsTheReply) {
  auto all = store.query("*");
  ASSERT_TRUE(all);
  EXPECT_EQ(all->total_matches, store.size());
  EXPECT_EQ(all->matches, store.all());
  auto three = store.query("*", 3);
  ASSERT_TRUE(three);
  EXPECT_EQ(three->matches.size(), 3u);
  EXPECT_EQ(three->total_matches, store.size());
  auto walls = store.query("walls", 2);
  ASSERT_TRUE(walls);
  EXPECT_EQ(walls->matches.size(), 2u);
  EXPECT_EQ(walls->total_matches, 6u);
}

TEST_F(Queries, SyntaxErrorsCarryTheCompilersDiagnostic) {
  for (const char* bad : {"e wr wr R2", "e wr R2 where normal perp", "e wr [R x"}) {
    auto r = store.query(bad);
    ASSERT_FALSE(r) << bad;
    EXPECT_EQ(r.error().code, ErrorCode::Parse) << bad;
    EXPECT_NE(r.error().message.find("<query>:1:"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("error:"), std::string::npos) << r.error().message;
  }
}

// One table (issue 21 §5): every property the compiler lets a declared
// query use, the store evaluates; every one the store evaluates, the
// compiler knows (lang::query_properties()).
TEST_F(Queries, TheStoreEvaluatesEveryPropertyTheCompilerKnowsAndNoOther) {
  using T = lang::QueryProperty::Type;
  std::set<std::string> compiler;
  for (const auto& p : lang::query_properties()) {
    compiler.insert(std::string(p.name));
    std::string where;
    switch (p.type) {
      case T::Direction: where = fmt::format("{} perp (0, 0, 1)", p.name); break;
      case T::Length: where = fmt::format("{} < 10 m", p.name); break;
      case T::Number: where = fmt::format("{} < 10", p.name); break;
      case T::Point: where = fmt::format("{} == (0, 0, 0) m", p.name); break;
      case T::CornerKind: where = fmt::format("{} == concave", p.name); break;
      case T::PointDistance: where = fmt::format("{}((0, 0, 0) m) < 10 m", p.name); break;
    }
    auto r = store.query("e wr R2 where " + where);
    EXPECT_TRUE(r) << where << ": " << (r ? "" : r.error().message);
  }
  // The store names what it knows in its error: the same list.
  auto r = store.query("e wr R2 where colour < 3");
  ASSERT_FALSE(r);
  const std::string& m = r.error().message;
  const auto known = m.substr(m.find("(known: ") + 8);
  std::set<std::string> store_names;
  for (std::size_t at = 0; at < known.size();) {
    const std::size_t end = std::min(known.find_first_of(",)", at), known.size());
    store_names.insert(known.substr(at, end - at));
    at = known.find_first_not_of(", ", end + 1);
    if (known[end] == ')') break;
  }
  EXPECT_EQ(store_names, compiler) << m;
}

TEST_F(Queries, UnknownPropertyIsUnsupportedAndNamesTheKnownOnes) {
  auto r = store.query("e wr R2 where colour < 3");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::Unsupported);
  EXPECT_NE(r.error().message.find("unknown query property 'colour'"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("normal"), std::string::npos);
  auto name = store.query("e wr R2 where normal perp levity");
  ASSERT_FALSE(name);
  EXPECT_EQ(name.error().code, ErrorCode::NotFound);
  auto vec = store.query("e wr R2 where normal < 3");
  ASSERT_FALSE(vec);
  EXPECT_EQ(vec.error().code, ErrorCode::Unsupported);
}

// The store keeps each text's parse (a per-text cache): what comes back must
// still be this store's answer now, and errors must stay errors.
TEST_F(Queries, ARepeatedTextIsAnsweredAfreshByEachStore) {
  const char* text = "e wr R2 where normal perp gravity";
  auto first = store.query(text), again = store.query(text);
  ASSERT_TRUE(first && again);
  EXPECT_EQ(again->matches, first->matches);
  EXPECT_EQ(again->total_matches, 6u);
  const BeliefStore fresh = symmbot_store();  // no walls yet; gravity is innate
  auto none = fresh.query(text);
  ASSERT_TRUE(none) << none.error().message;
  EXPECT_EQ(none->total_matches, 0u);
  for (int i = 0; i < 2; ++i) {
    auto bad = store.query("e wr R2 where normal perp levity");
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.error().code, ErrorCode::NotFound);
    auto syntax = store.query("e wr wr R2");
    ASSERT_FALSE(syntax);
    EXPECT_EQ(syntax.error().code, ErrorCode::Parse);
  }
}

// query_beliefs (the executor's copy of the store, issue 21 §2): the same
// texts give the same matches, totals and errors as the store they came from.
TEST_F(Queries, QueryBeliefsOverACopyAnswersAsTheStore) {
  std::map<BeliefId, Belief> copy;
  for (auto& b : store.all()) copy.emplace(b.id, b);
  for (const char* text :
       {"*", "e wr [R x R] wr Z3", "e ≀ [ℜ×ℜ] ≀ Z₃", "R2", "[RxR] wr Z2", "e wr R2 where normal perp gravity",
        "e wr R2 where normal perp gravity and area > 1", "e wr [R x R] wr Z3 where kind == concave",
        "R2 where height < 50 cm and normal parallel (0, 0, 1)", "[R x R] wr Z2 where separation >= 4 m and uncertainty < 0.1",
        "e wr R2 where not (offset < 0 m) or position == (0, 0, 0) m", "e wr Z2 wr R wr Z4", "  e wr R2 ;"}) {
    for (std::size_t max : {std::size_t{0}, std::size_t{2}}) {
      auto want = store.query(text, max);
      auto got = query_beliefs(copy, text, store.config(), max);
      ASSERT_TRUE(want) << text << ": " << want.error().message;
      ASSERT_TRUE(got) << text << ": " << got.error().message;
      EXPECT_EQ(got->matches, want->matches) << text;
      EXPECT_EQ(got->total_matches, want->total_matches) << text;
    }
  }
  // Errors as the store gives them.
  for (const char* bad : {"e wr wr R2", "e wr R2 where normal perp", "e wr R2 where normal perp levity", "e wr R2 where colour < 3",
                          "e wr R2 where normal < 3"}) {
    auto want = store.query(bad);
    auto got = query_beliefs(copy, bad, store.config());
    ASSERT_FALSE(want) << bad;
    ASSERT_FALSE(got) << bad;
    EXPECT_EQ(got.error().code, want.error().code) << bad;
    EXPECT_EQ(got.error().message, want.error().message) << bad;
  }
  auto syntax = query_beliefs(copy, "e wr [R x");
  ASSERT_FALSE(syntax);
  EXPECT_EQ(syntax.error().code, ErrorCode::Parse);
  EXPECT_NE(syntax.error().message.find("<query>:1:"), std::string::npos) << syntax.error().message;
  // No query is registered outside a store.
  auto named = query_beliefs(copy, "walls");
  ASSERT_FALSE(named);
  EXPECT_EQ(named.error().code, ErrorCode::NotFound);
  EXPECT_NE(named.error().message.find("registered: none"), std::string::npos) << named.error().message;
  // Names in `where` are resolved among the given beliefs: without gravity, an error.
  std::map<BeliefId, Belief> planes;
  for (BeliefId id : store.ids_of(BeliefType::Plane)) planes.emplace(id, *store.find(id));
  auto unknown = query_beliefs(planes, "e wr R2 where normal perp gravity");
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().code, ErrorCode::NotFound);
  auto vertical = query_beliefs(planes, "e wr R2 where normal perp (0, 0, 1)");
  ASSERT_TRUE(vertical) << vertical.error().message;
  EXPECT_EQ(vertical->total_matches, 6u);
}

TEST_F(Queries, AnUnknownStructureMatchesNothing) {
  auto r = store.query("e wr Z2 wr R wr Z4");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->total_matches, 0u);
}

// ---- queries on the map (issue 23 §4): distance_from and nearest_to ------------

// A store of walls and pillars placed by hand (world frame, the floor at
// z = 0), beside the innate beliefs: every distance below is worked out from
// these numbers. A wall's extent is its centroid and area (seen from the
// floor up: height 2 x the centroid's z, width area / height).
class MapQueries : public ::testing::Test {
 protected:
  void SetUp() override {
    std::vector<Belief> all = symmbot_store().all();
    BeliefId id = 100;
    const auto wall = [&](const char* name, Eigen::Vector3d n, const Eigen::Vector3d& centroid, double width_m) {
      n.normalize();
      Belief b;
      b.id = id++;
      b.type = BeliefType::Plane;
      b.name = name;
      b.set(PlaneValue{n, n.dot(centroid), centroid, width_m * 2 * centroid.z()});
      b.set_sigma(PlaneSigma{0.01, 0.002});
      b.observations = 3;
      all.push_back(b);
      ids[name] = b.id;
    };
    const auto pillar = [&](const char* name, double x, double y, double radius_m) {
      Belief b;
      b.id = id++;
      b.type = BeliefType::Cylinder;
      b.name = name;
      b.set(CylinderValue{{x, y, 1.0}, {0, 0, 1}, radius_m, 2.0, 1000});
      b.observations = 3;
      all.push_back(b);
      ids[name] = b.id;
    };
    // From the point P = (1, 1):
    wall("west", {1, 0, 0}, {0, 1.5, 1.25}, 3.0);      // x = 0, y in [0, 3]: 1 m
    wall("north", {0, -1, 0}, {1.5, 2.5, 1.25}, 2.0);  // y = 2.5, x in [0.5, 2.5]: 1.5 m
    wall("stub", {0, 1, 0}, {3.0, -0.5, 1.25}, 2.0);   // y = -0.5, x in [2, 4]: to its end (2, -0.5), 1.80 m
    // x = 2.5, y in [7, 9]: its infinite plane is 1.5 m from P, its extent 6.18 m.
    wall("far_end", {-1, 0, 0}, {2.5, 8.0, 1.25}, 2.0);
    wall("beyond", {0, 1, 0}, {1.0, -1.2, 1.0}, 2.0);  // y = -1.2: 2.2 m
    wall("east", {-1, 0, 0}, {6.0, 1.0, 1.25}, 4.0);   // x = 6: 5 m
    Belief floor;
    floor.id = id++;
    floor.type = BeliefType::Plane;
    floor.name = "floor_plane";
    floor.set(PlaneValue{{0, 0, 1}, 0.0, {2.5, 2.0, 0.0}, 20.0});
    all.push_back(floor);
    pillar("pillar_a", 4.0, 1.0, 0.2);     // 3.0 m from P
    pillar("pillar_b", 1.5, 3.5, 0.2);     // 2.55 m
    pillar("pillar_c", -2.0, -1.0, 0.25);  // 3.61 m
    pillar("tank", 1.0, 0.0, 1.0);         // 1 m, but no pillar (radius < 0.5 m)
    StoreState state;
    state.next_id = id;
    state.world_frame_known = true;
    ASSERT_TRUE(store.restore(all, state));
    for (const auto& b : all) copy.emplace(b.id, b);
  }
  std::set<std::string> names(const Expected<QueryResult>& r) const {
    std::set<std::string> out;
    if (r)
      for (const auto& b : r->matches) out.insert(b.name);
    return out;
  }
  BeliefStore store = symmbot_store();
  std::map<BeliefId, Belief> copy;  // the same beliefs outside a store (query_beliefs)
  std::map<std::string, BeliefId> ids;
};

TEST_F(MapQueries, WallsWithinTwoMetresOfAPointAreMeasuredToTheirExtentNotTheirPlane) {
  const std::set<std::string> want{"west", "north", "stub"};
  for (const char* text : {"e wr R2 where normal perp gravity and distance_from((1, 1) m) < 2 m",
                           "e wr R2 where normal perp gravity and distance_from((1, 1, 0) m) < 2 m",
                           "e wr R2 where normal perp gravity and distance_from((100, 100, 0) cm) <= 200 cm",
                           "walls where distance_from((1, 1) m) < 2 m"}) {
    auto r = store.query(text);
    ASSERT_TRUE(r) << text << ": " << r.error().message;
    EXPECT_EQ(names(r), want) << text;
    EXPECT_EQ(r->total_matches, 3u) << text;
    if (std::string_view(text).starts_with("walls")) continue;  // a registered query: the store's own
    auto outside = query_beliefs(copy, text);
    ASSERT_TRUE(outside) << outside.error().message;
    EXPECT_EQ(outside->matches, r->matches) << "query_beliefs answers as the store: " << text;
  }
  // The trap by itself: near by its plane, far by its extent.
  auto far_end = store.query("e wr R2 where distance_from((1, 1) m) < 6 m and normal parallel (1, 0, 0)");
  ASSERT_TRUE(far_end) << far_end.error().message;
  EXPECT_EQ(names(far_end), (std::set<std::string>{"west", "east"}));  // east: 5 m; far_end: 6.18 m
  auto around = store.query("e wr R2 where distance_from((1, 1) m) > 6.1 m and distance_from((1, 1) m) < 6.3 m");
  ASSERT_TRUE(around);
  EXPECT_EQ(names(around), (std::set<std::string>{"far_end"}));
  // Without `perp gravity` the floor is a plane too: P lies on it.
  auto planes = store.query("e wr R2 where distance_from((1, 1) m) < 2 m");
  ASSERT_TRUE(planes);
  EXPECT_EQ(names(planes), (std::set<std::string>{"west", "north", "stub", "floor_plane"}));
  auto above = store.query("e wr R2 where normal parallel gravity and distance_from((1, 1, 0.5) m) == 0.5 m");
  ASSERT_TRUE(above) << above.error().message;
  EXPECT_EQ(names(above), (std::set<std::string>{"floor_plane"}));
}

TEST_F(MapQueries, TheNearestPillarIsTheOneNearestThePoint) {
  const auto nearest = [&](const std::string& text) {
    auto r = store.query(text);
    EXPECT_TRUE(r) << text << ": " << (r ? "" : r.error().message);
    if (!r || r->matches.size() != 1) return std::string("(") + std::to_string(r ? r->matches.size() : 0) + " matches)";
    EXPECT_EQ(r->total_matches, 1u);
    if (!text.starts_with("walls")) {  // a registered query is the store's own
      auto outside = query_beliefs(copy, text);
      EXPECT_TRUE(outside && outside->matches == r->matches) << text;
    }
    return r->matches.front().name;
  };
  EXPECT_EQ(nearest("O wr R where radius < 0.5 m and nearest_to((1, 1) m)"), "pillar_b");
  EXPECT_EQ(nearest("O wr R where nearest_to((1, 1) m) and radius < 0.5 m"), "pillar_b");
  EXPECT_EQ(nearest("O wr R where nearest_to((1, 1) m)"), "tank");  // no radius bound: the tank is nearer
  EXPECT_EQ(nearest("O wr R where radius < 0.5 m and nearest_to((3.5, 0.5, 0) m)"), "pillar_a");
  EXPECT_EQ(nearest("O wr R where radius < 0.5 m and nearest_to((-1, -1) m)"), "pillar_c");
  EXPECT_EQ(nearest("O wr R where (radius < 0.5 m or radius > 0.9 m) and nearest_to((1, 3) m)"), "pillar_b");
  // Walls, by their extent: stub 0.7 m, beyond 1.41 m (past its end), west 2.2 m, north 2.3 m.
  EXPECT_EQ(nearest("walls where nearest_to((2.2, 0.2) m)"), "stub");
  // On far_end's plane, 1 m past its end; north 3.5 m, west 3.9 m.
  EXPECT_EQ(nearest("walls where nearest_to((2.5, 6) m)"), "far_end");
  // Nothing matches: no belief, no error.
  auto none = store.query("O wr R where radius > 5 m and nearest_to((1, 1) m)");
  ASSERT_TRUE(none) << none.error().message;
  EXPECT_EQ(none->total_matches, 0u);
  EXPECT_TRUE(none->matches.empty());
}

TEST_F(MapQueries, NearestToAndDistanceFromRefuseWhatTheyCannotMean) {
  const auto refused = [&](const char* text, const char* words) {
    auto r = store.query(text);
    ASSERT_FALSE(r) << text;
    EXPECT_EQ(r.error().code, ErrorCode::Unsupported) << text;
    EXPECT_NE(r.error().message.find(words), std::string::npos) << text << ": " << r.error().message;
  };
  refused("O wr R where radius < 0.5 m or nearest_to((1, 1) m)", "not inside `or` or `not`");
  refused("O wr R where not nearest_to((1, 1) m)", "not inside `or` or `not`");
  refused("O wr R where nearest_to((1, 1) m) and nearest_to((2, 2) m)", "one nearest_to()");
  refused("O wr R where nearest_to(1 m)", "takes one point");
  refused("O wr R where nearest_to((1, 2, 3, 4) m)", "takes one point");
  refused("O wr R where distance_from < 2 m", "measured from a point");
  refused("O wr R where distance_from((1, 1) m) perp (0, 0, 1)", "direction property");
  refused("O wr R where distance_from(3 m) < 2 m", "takes one point");
  refused("O wr R where distance_from((1, 2) deg) < 2 m", "takes one point of lengths");
  refused("O wr R where nearest_to((1, 2))", "takes one point of lengths");
  auto missing = store.query("pillars where nearest_to((1, 1) m)");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::NotFound);
  EXPECT_NE(missing.error().message.find("no query named 'pillars'"), std::string::npos) << missing.error().message;
}

}  // namespace
}  // namespace wpca::beliefs
