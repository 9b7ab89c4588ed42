// Shape queries over the belief store (§3.6.5; DESIGN §3 "Queries from other
// DDS apps"; idl/wpca.idl ShapeQueryRequest): the pattern's group structure
// is looked up in the signature index, then `where` constraints filter.

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cctype>
#include <functional>
#include <memory>
#include <unordered_map>

#include "store_impl.hpp"
#include "wpca/wplang/frontend.hpp"
#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/query_properties.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::beliefs {

namespace {

const std::string kQueryFile = "<query>";

// Property -> what it is; the known list is named in Unsupported errors.
enum class Prop { Normal, Offset, Distance, Separation, Uncertainty, Area, Support, Kind, Position, Height, Radius, Length, DistanceFrom };
const std::map<std::string, Prop>& properties() {
  static const std::map<std::string, Prop> p{
      {"normal", Prop::Normal},       {"dir", Prop::Normal},         {"axis", Prop::Normal},      {"offset", Prop::Offset},
      {"distance", Prop::Distance},   {"separation", Prop::Separation}, {"uncertainty", Prop::Uncertainty},
      {"area", Prop::Area},           {"support", Prop::Support},    {"observations", Prop::Support}, {"count", Prop::Support},
      {"kind", Prop::Kind},           {"position", Prop::Position},  {"at", Prop::Position},      {"height", Prop::Height},
      {"radius", Prop::Radius},       {"length", Prop::Length},      {"distance_from", Prop::DistanceFrom}};
  return p;
}
std::string known_properties() {
  std::vector<std::string> names;
  for (const auto& [k, _] : properties()) names.push_back(k);
  return fmt::format("{}", fmt::join(names, ", "));
}

std::optional<Eigen::Vector3d> vector_of(const Belief& b, Prop p) {
  using T = BeliefType;
  if (p == Prop::Normal) {
    switch (b.type) {
      case T::Plane: return b.as<PlaneValue>().normal;
      case T::PlanePair: return b.as<PlanePairValue>().normal;
      case T::Line: return b.as<LineValue>().direction;
      case T::Cylinder: return b.as<CylinderValue>().axis;
      case T::Vector: return b.as<VectorValue>().v;
      default: return std::nullopt;
    }
  }
  switch (b.type) {
    case T::Plane: return b.as<PlaneValue>().centroid;
    case T::Line: return b.as<LineValue>().point;
    case T::Point: return b.as<PointValue>().position;
    case T::Corner: return b.as<CornerValue>().position;
    case T::Cube: return b.as<CubeValue>().centre;
    case T::Cylinder: return b.as<CylinderValue>().axis_point;
    case T::Pose:
    case T::WorldFrame: return pose(b).translation();
    default: return std::nullopt;
  }
}

std::optional<double> scalar_of(const Belief& b, Prop p) {
  using T = BeliefType;
  switch (p) {
    case Prop::Offset:
      if (b.type == T::Plane) return b.as<PlaneValue>().offset_m;
      return std::nullopt;
    case Prop::Distance:
      if (b.type == T::Plane) return std::abs(b.as<PlaneValue>().offset_m);
      if (b.type == T::PlanePair) return b.as<PlanePairValue>().separation_m;
      if (b.type == T::Line) return geom::Line{b.as<LineValue>().point, b.as<LineValue>().direction}.distance(Eigen::Vector3d::Zero());
      if (b.type == T::Cylinder)
        return geom::Line{b.as<CylinderValue>().axis_point, b.as<CylinderValue>().axis}.distance(Eigen::Vector3d::Zero());
      if (auto v = vector_of(b, Prop::Position)) return v->norm();
      return std::nullopt;
    case Prop::Separation:
      if (b.type == T::PlanePair) return b.as<PlanePairValue>().separation_m;
      return std::nullopt;
    case Prop::Uncertainty: return b.largest_sigma();
    case Prop::Area:
      if (b.type == T::Plane) return b.as<PlaneValue>().area_m2;
      return std::nullopt;
    case Prop::Support: return static_cast<double>(b.observations);
    case Prop::Kind:
      if (b.type == T::Corner) return b.as<CornerValue>().kind;
      if (b.type == T::Point) return b.as<PointValue>().kind;
      return std::nullopt;
    case Prop::Radius:
      if (b.type == T::Cylinder) return b.as<CylinderValue>().radius_m;
      return std::nullopt;
    case Prop::Length:
      if (b.type == T::Cylinder) return b.as<CylinderValue>().length_m;
      return std::nullopt;
    case Prop::Height:
      if (auto v = vector_of(b, Prop::Position)) return v->z();
      return std::nullopt;
    default: return std::nullopt;
  }
}

// distance_from(P) (issue 23 §4): how far a belief is from the point p.
// A plane belief keeps its normal, centroid and area, not its outline
// (PlaneValue), so its extent is modelled as a rectangle in the plane,
// centred on the centroid; the distance is to that rectangle, never to the
// infinite plane. A wall (a plane within tau of vertical, tau the store's
// combine angle as for `perp gravity`) is taken as seen from the floor up:
// its rectangle spans heights 0 to twice the centroid's (at least 0.2 m),
// and its width along the floor is the area over that height. So a point on
// the floor is measured to the wall's segment on the floor. Another plane
// (a floor, a table top) is a square of the same area. Lines and cylinders:
// to their axis; points, corners, cubes, poses: to their position.
std::optional<double> distance_from(const Belief& b, const Eigen::Vector3d& p, const RevisionConfig& config) {
  using T = BeliefType;
  switch (b.type) {
    case T::Plane: {
      const PlaneValue v = b.as<PlaneValue>();
      const Eigen::Vector3d n = v.normal.normalized();
      const bool wall = std::abs(n.z()) < std::sin(deg(config.combine_angle_deg));
      Eigen::Vector3d u = Eigen::Vector3d::UnitZ().cross(n);  // along the floor, in the plane
      if (u.norm() < 1e-9) u = Eigen::Vector3d::UnitX();      // a horizontal plane: any in-plane axis
      u = (u - u.dot(n) * n).normalized();
      const Eigen::Vector3d w = n.cross(u);  // the plane's other axis (up, for a wall)
      const double area = std::max(0.0, v.area_m2);
      double half_u = 0.5 * std::sqrt(area), half_w = half_u;
      if (wall) {
        half_w = std::max(0.1, v.centroid.z());  // seen height 2 * centroid z: from the floor up
        half_u = area / (4.0 * half_w);
      }
      const Eigen::Vector3d d = p - v.centroid;
      const double along_n = d.dot(n);
      const double beyond_u = std::max(0.0, std::abs(d.dot(u)) - half_u), beyond_w = std::max(0.0, std::abs(d.dot(w)) - half_w);
      return std::sqrt(along_n * along_n + beyond_u * beyond_u + beyond_w * beyond_w);
    }
    case T::Line: return geom::Line{b.as<LineValue>().point, b.as<LineValue>().direction.normalized()}.distance(p);
    case T::Cylinder: return geom::Line{b.as<CylinderValue>().axis_point, b.as<CylinderValue>().axis.normalized()}.distance(p);
    default:
      if (auto v = vector_of(b, Prop::Position)) return (*v - p).norm();
      return std::nullopt;  // a plane pair, the innate kinds
  }
}

// A constraint resolved once per query: property, operator, target.
struct Constraint {
  Prop prop = Prop::Uncertainty;
  std::string op;
  double number = 0;
  Eigen::Vector3d vector = Eigen::Vector3d::Zero();
};

struct Condition {
  lang::Expr::Kind kind = lang::Expr::Kind::Compare;
  Constraint c;
  std::vector<Condition> args;
};

// What a query reads: a store's indexes (StoreSource), or beliefs held
// outside a store (MapSource: query_beliefs). One evaluation (run_query)
// over either, so that both answer a text alike.
class Source {
 public:
  virtual ~Source() = default;
  // The belief a `where` names (a VECTOR, a FACT, ...); nullptr: none.
  [[nodiscard]] virtual const Belief* named(const std::string& name) const = 0;
  // Calls `visit` on each belief whose type's signature is `*signature`
  // (nullptr: every belief), by id, until it returns false; returns how
  // many there are, visited or not.
  virtual std::size_t scan(const std::string* signature, const std::function<bool(const Belief&)>& visit) const = 0;
  [[nodiscard]] virtual const NamedQuery* named_query(const std::string& name) const = 0;
  [[nodiscard]] virtual std::vector<std::string> query_names() const = 0;
  [[nodiscard]] virtual const RevisionConfig& config() const = 0;
};

struct Resolver {
  const Source& s;

  Error unsupported(const lang::SourceRange& r, std::string m) const { return Error{ErrorCode::Unsupported, std::move(m), lang::to_location(r)}; }

  Expected<Condition> resolve(const lang::Expr& e) const {
    using K = lang::Expr::Kind;
    Condition out;
    out.kind = e.kind;
    if (e.kind == K::And || e.kind == K::Or || e.kind == K::Not) {
      for (const auto& a : e.args) {
        auto r = resolve(a);
        if (!r) return r.error();
        out.args.push_back(std::move(*r));
      }
      return out;
    }
    if (e.kind == K::Value && e.value().text == lang::kNearestTo)
      return unsupported(e.range, fmt::format("{}() picks one belief of those the rest matches: put it alone in `where` or join it to "
                                              "the rest with a top-level `and`, not inside `or` or `not` (and only once)",
                                              lang::kNearestTo));
    if (e.kind == K::Value) return unsupported(e.range, fmt::format("'{}' is not a constraint: write PROPERTY OP TARGET", lang::print(e)));
    Constraint& c = out.c;
    c.op = e.op;
    const lang::Value& rhs = e.rhs();
    if (e.lhs().kind == lang::Value::Kind::Call && e.lhs().text == "distance_from") {
      c.prop = Prop::DistanceFrom;
      if (e.op == "perp" || e.op == "parallel")
        return unsupported(e.range, fmt::format("'{}' needs a direction property (normal, dir, axis), not 'distance_from'", e.op));
      auto p = point_argument(e.lhs());
      if (!p) return p.error();
      c.vector = *p;
      auto x = target_number(rhs);
      if (!x) return x.error();
      c.number = *x;
      return out;
    }
    if (e.lhs().kind != lang::Value::Kind::Name)
      return unsupported(e.range, fmt::format("'{}': the left side must be a property ({})", lang::print(e), known_properties()));
    const auto it = properties().find(e.lhs().text);
    if (it == properties().end())
      return unsupported(e.lhs().range, fmt::format("unknown query property '{}' (known: {})", e.lhs().text, known_properties()));
    c.prop = it->second;
    if (c.prop == Prop::DistanceFrom)
      return unsupported(e.lhs().range, fmt::format("'distance_from' is measured from a point: write distance_from((x, y, z) m) {} ...", e.op));
    const bool geometric = e.op == "perp" || e.op == "parallel";
    if (geometric) {
      if (c.prop != Prop::Normal)
        return unsupported(e.range, fmt::format("'{}' needs a direction property (normal, dir, axis), not '{}'", e.op, e.lhs().text));
      auto v = target_vector(rhs, e.op);
      if (!v) return v.error();
      if (v->norm() < 1e-12) return unsupported(rhs.range, fmt::format("the target of '{}' is the zero vector", e.op));
      c.vector = v->normalized();
      return out;
    }
    if (c.prop == Prop::Normal)
      return unsupported(e.range, fmt::format("'{}' is a direction; compare it with perp or parallel", e.lhs().text));
    if (c.prop == Prop::Position) {
      if (e.op != "==" && e.op != "!=") return unsupported(e.range, fmt::format("'{}' is a point: compare it with == or != (within the point match distance)", e.lhs().text));
      auto v = target_vector(rhs, e.op);
      if (!v) return v.error();
      c.vector = *v;
      return out;
    }
    if (c.prop == Prop::Kind) {
      if (e.op != "==" && e.op != "!=") return unsupported(e.range, "'kind' is concave, convex or unknown: compare it with == or !=");
      if (rhs.kind == lang::Value::Kind::Name && (rhs.text == "concave" || rhs.text == "convex" || rhs.text == "unknown")) {
        c.number = static_cast<double>(rhs.text == "concave" ? CornerKind::Concave : rhs.text == "convex" ? CornerKind::Convex : CornerKind::Unknown);
        return out;
      }
      return unsupported(rhs.range, fmt::format("'kind' is concave, convex or unknown, not '{}'", lang::print(rhs)));
    }
    auto x = target_number(rhs);
    if (!x) return x.error();
    c.number = *x;
    return out;
  }

  // The point of distance_from(P) or nearest_to(P): (x, y) m (z = 0) or (x, y, z) m.
  Expected<Eigen::Vector3d> point_argument(const lang::Value& call) const {
    if (call.items.size() == 1 && call.items.front().kind == lang::Value::Kind::Tuple &&
        (call.items.front().items.size() == 2 || call.items.front().items.size() == 3)) {
      const lang::Value& t = call.items.front();
      const lang::Unit unit = lang::collective_unit(t);
      Eigen::Vector3d out = Eigen::Vector3d::Zero();
      bool ok = true;
      for (std::size_t i = 0; i < t.items.size(); ++i) {
        const lang::Value& item = t.items[i];
        auto x = lang::number_si(item, unit);
        // Lengths, as the compiler checks a declared query (PropertyType::Point): (1, 2) m, (1 m, 20 cm).
        ok = ok && item.kind == lang::Value::Kind::Number && units::is_length(item.unit != lang::Unit::None ? item.unit : unit) &&
             x.has_value() && std::isfinite(*x);
        if (x) out(static_cast<Eigen::Index>(i)) = *x;
      }
      if (ok) return out;
    }
    return unsupported(call.range, fmt::format("{}() takes one point of lengths, like {}((1, 2, 0) m), not '{}'", call.text, call.text,
                                               lang::print(call)));
  }

  Expected<double> target_number(const lang::Value& v) const {
    if (v.kind == lang::Value::Kind::Inf) return std::numeric_limits<double>::infinity();
    if (auto x = lang::number_si(v)) return *x;
    if (v.kind == lang::Value::Kind::Name) {
      const Belief* b = s.named(v.text);
      if (!b) return Error{ErrorCode::NotFound, fmt::format("unknown name '{}' (not a belief of this store)", v.text), lang::to_location(v.range)};
      if (b->type == BeliefType::Fact) return b->as<FactValue>().value;
      if (b->type == BeliefType::Action) return b->as<ActionValue>().state;
      return unsupported(v.range, fmt::format("'{}' is a {}, not a number", v.text, type_name(b->type)));
    }
    return unsupported(v.range, fmt::format("'{}' is not a number", lang::print(v)));
  }

  Expected<Eigen::Vector3d> target_vector(const lang::Value& v, const std::string& op) const {
    if (v.kind == lang::Value::Kind::Tuple && v.items.size() == 3) {
      const lang::Unit unit = lang::collective_unit(v);
      Eigen::Vector3d out;
      for (int i = 0; i < 3; ++i) {
        auto x = lang::number_si(v.items[static_cast<std::size_t>(i)], unit);
        if (!x) return unsupported(v.range, fmt::format("'{}' is not a 3-vector of numbers", lang::print(v)));
        out(i) = *x;
      }
      return out;
    }
    if (v.kind == lang::Value::Kind::Name) {
      const Belief* named = s.named(v.text);
      if (!named)
        return Error{ErrorCode::NotFound, fmt::format("unknown name '{}': '{}' needs a VECTOR belief or a direction", v.text, op), lang::to_location(v.range)};
      const Belief& b = *named;
      if (auto x = vector_of(b, op == "perp" || op == "parallel" ? Prop::Normal : Prop::Position)) return *x;
      return unsupported(v.range, fmt::format("'{}' is a {} belief, but '{}' needs a direction or a point", v.text, type_name(b.type), op));
    }
    return unsupported(v.range, fmt::format("'{}' needs a VECTOR belief or a 3-tuple, got '{}'", op, lang::print(v)));
  }
};

bool holds(const Condition& c, const Belief& b, const RevisionConfig& config) {
  using K = lang::Expr::Kind;
  switch (c.kind) {
    case K::And:
      for (const auto& a : c.args)
        if (!holds(a, b, config)) return false;
      return true;
    case K::Or:
      for (const auto& a : c.args)
        if (holds(a, b, config)) return true;
      return false;
    case K::Not: return !holds(c.args.at(0), b, config);
    default: break;
  }
  const Constraint& k = c.c;
  const double tau = deg(config.combine_angle_deg);
  if (k.op == "perp" || k.op == "parallel") {
    const auto v = vector_of(b, Prop::Normal);
    if (!v) return false;
    const double cosine = std::abs(v->normalized().dot(k.vector));
    return k.op == "perp" ? cosine < std::sin(tau) : cosine > std::cos(tau);
  }
  if (k.prop == Prop::DistanceFrom) {
    const auto x = distance_from(b, k.vector, config);
    if (!x) return false;
    if (k.op == "<") return *x < k.number;
    if (k.op == "<=") return *x <= k.number;
    if (k.op == ">") return *x > k.number;
    if (k.op == ">=") return *x >= k.number;
    if (k.op == "==") return std::abs(*x - k.number) < 1e-9 + 1e-6 * std::abs(k.number);
    if (k.op == "!=") return *x != k.number;
    return false;
  }
  if (k.prop == Prop::Position) {
    const auto v = vector_of(b, Prop::Position);
    if (!v) return false;
    const bool near = (*v - k.vector).norm() < config.point_distance_m;
    return k.op == "==" ? near : !near;
  }
  const auto x = scalar_of(b, k.prop);
  if (!x) return false;
  if (k.op == "<") return *x < k.number;
  if (k.op == "<=") return *x <= k.number;
  if (k.op == ">") return *x > k.number;
  if (k.op == ">=") return *x >= k.number;
  if (k.op == "==") return k.prop == Prop::Kind || k.prop == Prop::Support ? *x == k.number : std::abs(*x - k.number) < 1e-9 + 1e-6 * std::abs(k.number);
  if (k.op == "!=") return *x != k.number;
  return false;
}

bool is_identifier(std::string_view t) {
  if (t.empty() || !(std::isalpha(static_cast<unsigned char>(t[0])) || t[0] == '_')) return false;
  for (char ch : t)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_')) return false;
  // Group names are WPs, not query names.
  if (t == "e" || t == "R" || t == "R2" || t == "O" || t == "O2" || t == "T") return false;
  if (t.size() >= 2 && t[0] == 'Z' && std::all_of(t.begin() + 1, t.end(), [](char ch) { return std::isdigit(static_cast<unsigned char>(ch)); }))
    return false;
  return true;
}

// "NAME where REST" (a registered query narrowed): NAME and REST; none for
// any other text (a WP pattern, with or without where, or a bare name).
std::optional<std::pair<std::string, std::string>> named_where(const std::string& text) {
  std::size_t end = 0;
  while (end < text.size() && (std::isalnum(static_cast<unsigned char>(text[end])) || text[end] == '_')) ++end;
  if (end == 0 || !is_identifier(std::string_view(text).substr(0, end))) return std::nullopt;
  std::size_t at = end;
  while (at < text.size() && std::isspace(static_cast<unsigned char>(text[at]))) ++at;
  if (at == end || text.compare(at, 5, "where") != 0) return std::nullopt;
  const std::size_t after = at + 5;
  if (after < text.size() && !std::isspace(static_cast<unsigned char>(text[after])) && text[after] != '(') return std::nullopt;
  return std::make_pair(text.substr(0, end), text.substr(after));
}

std::string trim(std::string_view t) {
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.front()))) t.remove_prefix(1);
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.remove_suffix(1);
  while (!t.empty() && t.back() == ';') t.remove_suffix(1);
  return std::string(t);
}

Error syntax(const lang::DiagnosticSink& sink, const std::string& text) {
  std::string msg = sink.render(text);
  while (!msg.empty() && msg.back() == '\n') msg.pop_back();
  return Error{ErrorCode::Parse, msg};
}

// A query text through the WP front end: its pattern, its `where` (or none)
// and the pattern's signature. Independent of the store's contents (names in
// `where` are resolved per query, by Resolver), so it can be kept per text.
struct ParsedQuery {
  std::optional<lang::Program> program;  // with `where`: "query q = TEXT;"
  std::optional<lang::ExprUnit> unit;    // without
  const lang::WpExpr* pattern = nullptr;  // into program or unit
  const lang::Expr* where = nullptr;
  std::string signature;
};

Expected<std::shared_ptr<const ParsedQuery>> parse_query(const std::string& text) {
  auto out = std::make_shared<ParsedQuery>();  // on the heap: pattern and where point into it
  // Through the WP front end, so that diagnostics are the compiler's.
  lang::DiagnosticSink sink;
  lang::SourceFile probe{kQueryFile, text};
  const auto tokens = lang::tokenize(probe, sink);
  if (sink.has_errors()) return syntax(sink, probe.text);
  const bool has_where = std::any_of(tokens.begin(), tokens.end(), [](const lang::Token& t) { return t.kind == "where"; });
  if (has_where) {
    lang::SourceFile file{kQueryFile, "query q = " + text + ";"};
    out->program = lang::parse_program(file, sink);
    if (sink.has_errors() || !out->program) return syntax(sink, file.text);
    for (const auto& d : out->program->decls)
      if (const auto* q = std::get_if<lang::QueryDecl>(&d.body)) {
        out->pattern = &q->wp;
        out->where = &q->where;
      }
    if (!out->pattern || out->program->decls.size() != 1) return Error{ErrorCode::Parse, fmt::format("{}: not one query: '{}'", kQueryFile, text)};
  } else {
    out->unit = lang::parse_expression(probe, sink);
    if (sink.has_errors() || !out->unit) return syntax(sink, probe.text);
    if (!out->unit->wp) return Error{ErrorCode::Unsupported, fmt::format("{}: '{}' is a WPCS string; queries take a WP pattern", kQueryFile, text)};
    out->pattern = &*out->unit->wp;
  }
  out->signature = signature_of(*out->pattern);
  return std::shared_ptr<const ParsedQuery>(std::move(out));
}

// Clients ask the same few texts again and again (a robot's skills poll
// theirs): parsing one was the largest part of the store's time per request.
// One cache per thread (no lock; a store's queries come from one thread),
// successes only, emptied when it reaches kParsedCacheSize texts.
constexpr std::size_t kParsedCacheSize = 256;

Expected<std::shared_ptr<const ParsedQuery>> parse_cached(const std::string& text) {
  thread_local std::unordered_map<std::string, std::shared_ptr<const ParsedQuery>> cache;
  if (auto it = cache.find(text); it != cache.end()) return it->second;
  auto parsed = parse_query(text);
  if (!parsed) return parsed.error();
  if (cache.size() >= kParsedCacheSize) cache.clear();
  cache.emplace(text, *parsed);
  return *parsed;
}

// The one evaluation of a query text over a Source: `*`, a registered
// query's name, a WP pattern, or a pattern with `where`.
Expected<QueryResult> run_query(const Source& s, std::string_view raw, std::size_t max_results) {
  const std::string text = trim(raw);
  QueryResult out;
  auto room = [&] { return max_results == 0 || out.matches.size() < max_results; };
  if (text == "*") {
    out.total_matches = s.scan(nullptr, [&](const Belief& b) {
      out.matches.push_back(b);
      return room();
    });
    return out;
  }

  const lang::WpExpr* pattern = nullptr;
  const lang::Expr* where = nullptr;
  std::string sig;
  std::shared_ptr<const ParsedQuery> parsed;
  lang::Expr narrowed;  // NAME where REST: the named query's where and REST
  if (const auto named = named_where(text)) {
    // A registered query narrowed (issue 23 §4): `walls where distance_from((1, 2) m) < 2 m`.
    const NamedQuery* q = s.named_query(named->first);
    if (!q) {
      const auto names = s.query_names();
      return Error{ErrorCode::NotFound, fmt::format("no query named '{}' (registered: {})", named->first,
                                                    names.empty() ? "none" : fmt::format("{}", fmt::join(names, ", ")))};
    }
    auto p = parse_cached("e where " + named->second);  // the pattern is the named query's: only REST's where is used
    if (!p) return p.error();
    parsed = std::move(*p);
    pattern = &q->wp;
    sig = signature_of(*pattern);
    if (q->has_where) {
      narrowed.kind = lang::Expr::Kind::And;
      narrowed.args = {q->where, *parsed->where};
      narrowed.range = parsed->where->range;
      where = &narrowed;
    } else {
      where = parsed->where;
    }
  } else if (is_identifier(text)) {
    const NamedQuery* q = s.named_query(text);
    if (!q) {
      const auto names = s.query_names();
      return Error{ErrorCode::NotFound, fmt::format("no query named '{}' (registered: {})", text, names.empty() ? "none" : fmt::format("{}", fmt::join(names, ", ")))};
    }
    pattern = &q->wp;
    if (q->has_where) where = &q->where;
    sig = signature_of(*pattern);
  } else {
    auto p = parse_cached(text);
    if (!p) return p.error();
    parsed = std::move(*p);
    pattern = parsed->pattern;
    where = parsed->where;
    sig = parsed->signature;
  }

  if (!where) {  // the index alone answers: no belief is looked at beyond those returned
    out.total_matches = s.scan(&sig, [&](const Belief& b) {
      out.matches.push_back(b);
      return room();
    });
    return out;
  }
  // nearest_to(P) (issue 23 §4): alone, or a conjunct of the top-level `and`.
  std::vector<const lang::Expr*> conjuncts;
  const std::function<void(const lang::Expr&)> flatten = [&](const lang::Expr& e) {
    if (e.kind == lang::Expr::Kind::And)
      for (const auto& a : e.args) flatten(a);
    else
      conjuncts.push_back(&e);
  };
  flatten(*where);
  const lang::Value* nearest = nullptr;
  std::vector<const lang::Expr*> rest;
  for (const lang::Expr* e : conjuncts) {
    if (e->kind == lang::Expr::Kind::Value && e->value().text == lang::kNearestTo) {
      if (nearest)
        return Error{ErrorCode::Unsupported, fmt::format("a query picks one nearest belief: one {}() in its where", lang::kNearestTo),
                     lang::to_location(e->range)};
      nearest = &e->value();
    } else {
      rest.push_back(e);
    }
  }
  const Resolver resolver{s};
  Condition condition;
  condition.kind = lang::Expr::Kind::And;  // of no conjuncts: true
  for (const lang::Expr* e : rest) {
    auto c = resolver.resolve(*e);
    if (!c) return c.error();
    condition.args.push_back(std::move(*c));
  }
  if (!nearest) {
    s.scan(&sig, [&](const Belief& b) {
      if (!holds(condition, b, s.config())) return true;
      ++out.total_matches;
      if (room()) out.matches.push_back(b);
      return true;
    });
    return out;
  }
  auto from = resolver.point_argument(*nearest);
  if (!from) return from.error();
  // Of the matches, the least distance_from(P); the lower id on a tie (the scan is by id).
  const Belief* best = nullptr;
  double best_m = std::numeric_limits<double>::infinity();
  s.scan(&sig, [&](const Belief& b) {
    if (!holds(condition, b, s.config())) return true;
    const auto d = distance_from(b, *from, s.config());
    if (d && *d < best_m) {
      best_m = *d;
      best = &b;  // the sources' beliefs outlive the scan
    }
    return true;
  });
  if (best) {
    out.total_matches = 1;
    if (room()) out.matches.push_back(*best);
  }
  return out;
}

// The store: its signature index, its names, its registered queries.
class StoreSource final : public Source {
 public:
  explicit StoreSource(const BeliefStore::Impl& s) : s_(s) {}
  const Belief* named(const std::string& name) const override {
    auto it = s_.by_name.find(name);
    return it == s_.by_name.end() ? nullptr : &s_.beliefs.at(it->second);
  }
  std::size_t scan(const std::string* signature, const std::function<bool(const Belief&)>& visit) const override {
    if (!signature) {
      for (const auto& [id, b] : s_.beliefs)
        if (!visit(b)) break;
      return s_.beliefs.size();
    }
    auto it = s_.by_signature.find(*signature);
    if (it == s_.by_signature.end()) return 0;
    for (BeliefId id : it->second)
      if (!visit(s_.beliefs.at(id))) break;
    return it->second.size();
  }
  const NamedQuery* named_query(const std::string& name) const override {
    auto it = s_.queries.find(name);
    return it == s_.queries.end() ? nullptr : &it->second;
  }
  std::vector<std::string> query_names() const override {
    std::vector<std::string> names;
    for (const auto& [n, q] : s_.queries) names.push_back(n);
    return names;
  }
  const RevisionConfig& config() const override { return s_.config; }

 private:
  const BeliefStore::Impl& s_;
};

// Beliefs held outside a store: what its indexes would hold, found by
// walking the map (in id order, as the store's index sets are). A name
// held by several beliefs is the one with the highest id's (the store
// indexes in id order when it rebuilds: the last one wins).
class MapSource final : public Source {
 public:
  MapSource(const std::map<BeliefId, Belief>& beliefs, const RevisionConfig& config) : beliefs_(beliefs), config_(config) {}
  const Belief* named(const std::string& name) const override {
    for (auto it = beliefs_.rbegin(); it != beliefs_.rend(); ++it)
      if (it->second.name == name) return &it->second;
    return nullptr;
  }
  std::size_t scan(const std::string* signature, const std::function<bool(const Belief&)>& visit) const override {
    std::size_t n = 0;
    bool visiting = true;
    for (const auto& [id, b] : beliefs_) {
      if (signature) {
        const char* own = type_signature(b.type);
        if (*own == '\0' || *signature != own) continue;  // the innate kinds are in no signature index
      }
      ++n;
      if (visiting) visiting = visit(b);
    }
    return n;
  }
  const NamedQuery* named_query(const std::string&) const override { return nullptr; }
  std::vector<std::string> query_names() const override { return {}; }
  const RevisionConfig& config() const override { return config_; }

 private:
  const std::map<BeliefId, Belief>& beliefs_;
  const RevisionConfig& config_;
};

}  // namespace

Expected<QueryResult> BeliefStore::query(std::string_view text, std::size_t max_results) const {
  return run_query(StoreSource{*impl_}, text, max_results);
}

Expected<QueryResult> query_beliefs(const std::map<BeliefId, Belief>& beliefs, std::string_view text, const RevisionConfig& config,
                                    std::size_t max_results) {
  return run_query(MapSource{beliefs, config}, text, max_results);
}

}  // namespace wpca::beliefs
