// The belief store's bookkeeping: innate beliefs (Appendix A.1), indexes,
// change records, accessors, persistence state and export (§3.6.5).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <limits>
#include <utility>

#include "store_impl.hpp"
#include "wpca/robot/pose_value.hpp"
#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::beliefs {

const char* change_kind_name(Change::Kind kind) {
  switch (kind) {
    case Change::Kind::Added: return "added";
    case Change::Kind::Merged: return "merged";
    case Change::Kind::Updated: return "updated";
    case Change::Kind::Removed: return "removed";
  }
  return "?";
}

// --- indexes ----------------------------------------------------------------

namespace {
CellKey normal_offset_key(const Eigen::Vector3d& n, double d) {
  return pack(cell(n.x(), kNormalCell), cell(n.y(), kNormalCell), cell(n.z(), kNormalCell), cell(d, kOffsetCell_m));
}
CellKey normal_space_key(const Eigen::Vector3d& n, const Eigen::Vector3d& c) {
  return pack_normal_space(cell(n.x(), kNormalCell), cell(n.y(), kNormalCell), cell(n.z(), kNormalCell), cell(c.x(), kSpaceCell_m),
                           cell(c.y(), kSpaceCell_m), cell(c.z(), kSpaceCell_m));
}
CellKey position_key(const Eigen::Vector3d& p, double size) { return pack(cell(p.x(), size), cell(p.y(), size), cell(p.z(), size)); }
Eigen::Vector3d foot(const Eigen::Vector3d& p, const Eigen::Vector3d& d) { return p - p.dot(d) * d; }
bool is_combined(BeliefType t) { return t == BeliefType::PlanePair || t == BeliefType::Corner || t == BeliefType::Cube; }
}  // namespace

void BeliefStore::Impl::index(const Belief& b) {
  by_type[static_cast<std::size_t>(b.type)].insert(b.id);
  if (!b.name.empty()) by_name[b.name] = b.id;
  if (const std::string sig = type_signature(b.type); !sig.empty()) by_signature[sig].insert(b.id);
  switch (b.type) {
    case BeliefType::Plane:
      plane_by_normal_offset.insert(normal_offset_key(plane_normal(b), plane_offset(b)), b.id);
      plane_by_normal.insert(normal_space_key(plane_normal(b), plane_centroid(b)), b.id);
      break;
    case BeliefType::Line: {
      const auto l = b.as<LineValue>();
      line_foot.insert(position_key(foot(l.point, l.direction), kLineCell_m), b.id);
      break;
    }
    case BeliefType::Point: point_position.insert(position_key(b.as<PointValue>().position, kPointCell_m), b.id); break;
    case BeliefType::Cylinder:
      cylinder_foot.insert(position_key(axis_foot(cylinder_point(b), cylinder_axis(b)), kCylinderCell_m), b.id);
      break;
    case BeliefType::PlanePair:
      for (BeliefId c : b.children) {
        auto& v = pairs_of[c];
        v.insert(std::lower_bound(v.begin(), v.end(), b.id), b.id);
      }
      break;
    default: break;
  }
  if (is_combined(b.type)) {
    combo_by_children[{b.type, b.children}] = b.id;
    for (BeliefId c : b.children) combos_of[c].insert(b.id);
  }
}

void BeliefStore::Impl::unindex(const Belief& b) {
  by_type[static_cast<std::size_t>(b.type)].erase(b.id);
  if (!b.name.empty()) {
    auto it = by_name.find(b.name);
    if (it != by_name.end() && it->second == b.id) by_name.erase(it);
  }
  if (const std::string sig = type_signature(b.type); !sig.empty()) {
    auto it = by_signature.find(sig);
    if (it != by_signature.end()) {
      it->second.erase(b.id);
      if (it->second.empty()) by_signature.erase(it);
    }
  }
  switch (b.type) {
    case BeliefType::Plane:
      plane_by_normal_offset.erase(normal_offset_key(plane_normal(b), plane_offset(b)), b.id);
      plane_by_normal.erase(normal_space_key(plane_normal(b), plane_centroid(b)), b.id);
      break;
    case BeliefType::Line: {
      const auto l = b.as<LineValue>();
      line_foot.erase(position_key(foot(l.point, l.direction), kLineCell_m), b.id);
      break;
    }
    case BeliefType::Point: point_position.erase(position_key(b.as<PointValue>().position, kPointCell_m), b.id); break;
    case BeliefType::Cylinder:
      cylinder_foot.erase(position_key(axis_foot(cylinder_point(b), cylinder_axis(b)), kCylinderCell_m), b.id);
      break;
    case BeliefType::PlanePair:
      for (BeliefId c : b.children) {
        auto it = pairs_of.find(c);
        if (it == pairs_of.end()) continue;
        std::erase(it->second, b.id);
        if (it->second.empty()) pairs_of.erase(it);
      }
      break;
    default: break;
  }
  if (is_combined(b.type)) {
    combo_by_children.erase({b.type, b.children});
    for (BeliefId c : b.children) {
      auto it = combos_of.find(c);
      if (it == combos_of.end()) continue;
      it->second.erase(b.id);
      if (it->second.empty()) combos_of.erase(it);
    }
  }
}

void BeliefStore::Impl::rebuild_indexes() {
  by_name.clear();
  for (auto& s : by_type) s.clear();
  by_signature.clear();
  plane_by_normal_offset.clear();
  plane_by_normal.clear();
  line_foot.clear();
  point_position.clear();
  cylinder_foot.clear();
  pairs_of.clear();
  combo_by_children.clear();
  combos_of.clear();
  for (const auto& [id, b] : beliefs) index(b);
}

// --- changes ----------------------------------------------------------------

void BeliefStore::Impl::note(BeliefId id, Change::Kind kind) {
  using K = Change::Kind;
  auto it = changes.find(id);
  if (it == changes.end()) {
    changes.emplace(id, kind);
    return;
  }
  K& was = it->second;
  if (was == K::Removed) return;  // ids are never reused
  if (kind == K::Removed) {
    if (was == K::Added) changes.erase(it);  // appeared and vanished within one operation
    else was = K::Removed;
    return;
  }
  if (was == K::Added) return;
  if (kind == K::Merged) was = K::Merged;  // Merged wins over Updated
}

BeliefId BeliefStore::Impl::add(Belief b) {
  b.id = state.next_id++;
  if (b.revision == 0) b.revision = 1;
  const BeliefId id = b.id;
  index(b);
  beliefs.emplace(id, std::move(b));
  note(id, Change::Kind::Added);
  return id;
}

void BeliefStore::Impl::remove(BeliefId id) {
  auto it = beliefs.find(id);
  if (it == beliefs.end()) return;
  // What is made of it goes with it.
  if (auto c = combos_of.find(id); c != combos_of.end()) {
    const std::set<BeliefId> dependents = c->second;
    for (BeliefId d : dependents) remove(d);
  }
  it = beliefs.find(id);
  if (it == beliefs.end()) return;
  unindex(it->second);
  beliefs.erase(it);
  note(id, Change::Kind::Removed);
}

Belief& BeliefStore::Impl::modify_begin(BeliefId id) {
  Belief& b = beliefs.at(id);
  unindex(b);
  return b;
}

void BeliefStore::Impl::modify_end(BeliefId id, Change::Kind kind) {
  Belief& b = beliefs.at(id);
  ++b.revision;
  index(b);
  note(id, kind);
}

FrameReport BeliefStore::Impl::finish(std::uint64_t seq, std::size_t wps_in) {
  FrameReport r;
  r.seq = seq;
  r.wps_in = wps_in;
  r.note = std::exchange(report_note, {});
  for (const auto& [id, kind] : changes) {
    r.changes.push_back({id, kind});
    switch (kind) {
      case Change::Kind::Added: ++r.added; break;
      case Change::Kind::Merged: ++r.merged; break;
      case Change::Kind::Updated: ++r.updated; break;
      case Change::Kind::Removed: ++r.removed; break;
    }
  }
  changes.clear();
  r.world_frame_known = state.world_frame_known;
  r.floor_free_m2 = state.floor_map.free_area_m2();
  r.floor_boundary_m = state.floor_map.boundary_length_m();
  r.belief_count = beliefs.size();
  return r;
}

const Belief* BeliefStore::Impl::named(const std::string& name, BeliefId fallback_id) const {
  if (auto it = by_name.find(name); it != by_name.end()) return &beliefs.at(it->second);
  // The thesis's numbering (Appendix A.1) when the file spells the name differently.
  if (auto it = beliefs.find(fallback_id); it != beliefs.end() && it->second.observations == 0 && it->second.wp.empty())
    return &it->second;
  return nullptr;
}

void BeliefStore::Impl::set_innate(const std::string& name, BeliefId fallback_id, const BeliefValue& value) {
  const Belief* b = named(name, fallback_id);
  if (!b) return;
  Belief changed = *b;
  changed.set(value);
  if (changed.same_numbers(*b)) return;
  Belief& m = modify_begin(b->id);
  m.set(value);
  modify_end(m.id, Change::Kind::Updated);
}

void BeliefStore::Impl::set_image(const std::string& name, BeliefId fallback_id, const Image2Value& value, const std::vector<std::uint8_t>& rgb) {
  const Belief* b = named(name, fallback_id);
  if (!b || b->type != BeliefType::Image2) return;
  Belief& m = modify_begin(b->id);
  m.set(value);
  m.image = rgb;
  modify_end(m.id, Change::Kind::Updated);
}

// --- construction -----------------------------------------------------------

BeliefStore::BeliefStore(std::string robot_id, RevisionConfig config) : impl_(std::make_unique<Impl>()) {
  impl_->robot_id = std::move(robot_id);
  impl_->config = config;
}
BeliefStore::~BeliefStore() = default;
BeliefStore::BeliefStore(BeliefStore&&) noexcept = default;
BeliefStore& BeliefStore::operator=(BeliefStore&&) noexcept = default;
BeliefStore::BeliefStore(const BeliefStore& o) : impl_(std::make_unique<Impl>(*o.impl_)) {}
BeliefStore& BeliefStore::operator=(const BeliefStore& o) {
  if (this != &o) impl_ = std::make_unique<Impl>(*o.impl_);
  return *this;
}

Expected<BeliefStore> BeliefStore::from_program(std::string robot_id, const lang::Program& program, RevisionConfig config) {
  BeliefStore store(std::move(robot_id), config);
  if (auto r = store.load_innate(program); !r) return r.error();
  return store;
}

namespace {

Error at_value(const lang::Value& v, std::string message) { return Error{ErrorCode::Invalid, std::move(message), lang::to_location(v.range)}; }

Expected<double> scalar(const lang::Value& v, const std::string& what) {
  using K = lang::Value::Kind;
  if (v.kind == K::Inf) return std::numeric_limits<double>::infinity();
  if (v.kind == K::Bool) return v.flag ? 1.0 : 0.0;
  if (auto x = lang::number_si(v)) return *x;
  return at_value(v, fmt::format("{}: '{}' is not a number", what, lang::print(v)));
}

// One innate belief's value from its declaration (Appendix A.1 layouts).
Status innate_value(Belief& b, const lang::BeliefDecl& decl, const lang::Program& program) {
  using K = lang::Value::Kind;
  const lang::Value& v = decl.value;
  const std::string what = fmt::format("belief '{}'", b.name);
  switch (b.type) {
    case BeliefType::Pose: {
      auto p = robot::evaluate_pose(v, program);  // identity, rot_x(..) then translate(..), symmbot.kinect.mount
      if (!p) return Error{p.error().code, fmt::format("{}: {}", what, p.error().message), p.error().where};
      b.set(PoseValue{*p});
      return std::monostate{};
    }
    case BeliefType::Vector: {
      if (v.kind != K::Tuple || v.items.size() != 3) return at_value(v, fmt::format("{}: a VECTOR is a 3-tuple, got '{}'", what, lang::print(v)));
      const lang::Unit unit = lang::collective_unit(v);
      VectorValue out;
      for (int k = 0; k < 3; ++k) {
        const auto& item = v.items[static_cast<std::size_t>(k)];
        auto x = lang::number_si(item, unit);
        if (!x) return at_value(item, fmt::format("{}: '{}' is not a number", what, lang::print(item)));
        out.v[k] = *x;
      }
      b.set(out);
      return std::monostate{};
    }
    case BeliefType::Action:
    case BeliefType::Fact: {
      auto x = scalar(v, what);
      if (!x) return x.error();
      if (b.type == BeliefType::Action) b.set(ActionValue{*x});
      else b.set(FactValue{*x});
      return std::monostate{};
    }
    case BeliefType::Image2:
      // Empty until the world frame is found (belief 11): width, height = 0.
      if (v.kind == K::String && v.text.empty()) {
        b.set(Image2Value{});
        return std::monostate{};
      }
      if (v.kind == K::Size && v.items.size() == 2) {
        auto w = scalar(v.items[0], what), h = scalar(v.items[1], what);
        if (!w) return w.error();
        if (!h) return h.error();
        b.set(Image2Value{*w, *h, std::nullopt});
        b.image.assign(static_cast<std::size_t>(std::max(0.0, *w * *h * 3)), 0);
        return std::monostate{};
      }
      return at_value(v, fmt::format("{}: an IMAGE2 is \"\" (empty) or W x H, got '{}'", what, lang::print(v)));
    default:
      return at_value(v, fmt::format("{}: a {} cannot be declared innate", what, type_name(b.type)));
  }
}

}  // namespace

Status BeliefStore::load_innate(const lang::Program& program) {
  Impl& s = *impl_;
  if (!s.beliefs.empty()) return Error{ErrorCode::Invalid, "load_innate: the store already holds beliefs"};
  std::vector<Belief> innate;
  std::map<std::string, NamedQuery> queries;
  for (const auto& d : program.decls) {
    if (const auto* q = std::get_if<lang::QueryDecl>(&d.body)) {
      queries[d.name] = NamedQuery{q->wp, q->where, true};
      continue;
    }
    const auto* decl = std::get_if<lang::BeliefDecl>(&d.body);
    if (!decl) continue;
    const auto type = parse_type(decl->type);
    if (!type)
      return Error{ErrorCode::Invalid,
                   fmt::format("belief '{}': unknown type '{}' (known: POSE, VECTOR, ACTION, FACT, IMAGE2)", d.name, decl->type),
                   lang::to_location(decl->type_range)};
    Belief b;
    b.id = static_cast<BeliefId>(innate.size() + 1);  // Appendix A.1: ids 1..N in declaration order
    b.type = *type;
    b.name = d.name;
    b.source_robot = s.robot_id;
    b.frame = Frame::World;
    if (auto r = innate_value(b, *decl, program); !r) return r.error();
    if (decl->uncertainty) {
      const lang::Value& u = *decl->uncertainty;
      DeclaredSigma declared;
      if (u.kind == lang::Value::Kind::Tuple) {
        const lang::Unit unit = lang::collective_unit(u);
        for (const auto& item : u.items) {
          if (item.kind == lang::Value::Kind::Inf) {
            declared.numbers.push_back(std::numeric_limits<double>::infinity());
            continue;
          }
          auto x = lang::number_si(item, unit);
          if (!x) return at_value(item, fmt::format("belief '{}': uncertainty '{}' is not a number", d.name, lang::print(item)));
          declared.numbers.push_back(*x);
        }
      } else {
        auto x = scalar(u, fmt::format("belief '{}': uncertainty", d.name));
        if (!x) return x.error();
        declared.numbers = {*x};
      }
      b.set_sigma(declared);
    }
    innate.push_back(std::move(b));
  }
  for (auto& b : innate) {
    const BeliefId id = b.id;
    s.index(b);
    s.beliefs.emplace(id, std::move(b));
  }
  s.state.next_id = static_cast<BeliefId>(innate.size() + 1);
  s.queries = std::move(queries);
  return std::monostate{};
}

// --- accessors --------------------------------------------------------------

const Belief* BeliefStore::find(BeliefId id) const {
  auto it = impl_->beliefs.find(id);
  return it == impl_->beliefs.end() ? nullptr : &it->second;
}
const Belief* BeliefStore::find(std::string_view name) const {
  auto it = impl_->by_name.find(std::string(name));
  return it == impl_->by_name.end() ? nullptr : find(it->second);
}
std::vector<Belief> BeliefStore::all() const {
  std::vector<Belief> out;
  out.reserve(impl_->beliefs.size());
  for (const auto& [id, b] : impl_->beliefs) out.push_back(b);
  return out;
}
std::vector<BeliefId> BeliefStore::ids_of(BeliefType type) const {
  const auto& s = impl_->by_type.at(static_cast<std::size_t>(type));
  return {s.begin(), s.end()};
}
std::size_t BeliefStore::size() const { return impl_->beliefs.size(); }
const std::string& BeliefStore::robot_id() const { return impl_->robot_id; }
bool BeliefStore::world_frame_known() const { return impl_->state.world_frame_known; }
const RevisionConfig& BeliefStore::config() const { return impl_->config; }
StoreState BeliefStore::state() const { return impl_->state; }
std::vector<std::string> BeliefStore::query_names() const {
  std::vector<std::string> out;
  for (const auto& [name, q] : impl_->queries) out.push_back(name);
  return out;
}

std::vector<AdoptedRecord> BeliefStore::adopted() const {
  std::vector<AdoptedRecord> out;
  out.reserve(impl_->adopted.size());
  for (const auto& [key, record] : impl_->adopted) out.push_back(record);
  return out;
}

Status BeliefStore::restore(std::vector<Belief> beliefs, const StoreState& state, std::vector<AdoptedRecord> adopted) {
  std::map<BeliefId, Belief> by_id;
  BeliefId max_id = 0;
  for (auto& b : beliefs) {
    if (b.id == 0) return Error{ErrorCode::Invalid, "restore: a belief has id 0"};
    if (static_cast<int>(b.type) >= kBeliefTypeCount)
      return Error{ErrorCode::Invalid, fmt::format("restore: belief {} has type {}, not a belief type", b.id, static_cast<int>(b.type))};
    if (b.type != BeliefType::Image2 && b.type != BeliefType::Fact && b.type != BeliefType::Action &&
        b.flat_value().size() != value_size(b.type))  // the numbers as the file had them
      return Error{ErrorCode::Invalid, fmt::format("restore: belief {} ({}) has {} values, expected {}", b.id, type_name(b.type),
                                                   b.flat_value().size(), value_size(b.type))};
    max_id = std::max(max_id, b.id);
    const BeliefId id = b.id;
    if (!by_id.emplace(id, std::move(b)).second) return Error{ErrorCode::Invalid, fmt::format("restore: belief id {} appears twice", id)};
  }
  if (state.next_id <= max_id)
    return Error{ErrorCode::Invalid, fmt::format("restore: next_id {} is not above the largest id {}", state.next_id, max_id)};
  std::map<std::pair<std::string, BeliefId>, AdoptedRecord> ledger;
  for (auto& a : adopted) {
    if (a.source_robot.empty() || a.source_id == 0)
      return Error{ErrorCode::Invalid, fmt::format("restore: an adoption record has no source (robot '{}', id {})", a.source_robot, a.source_id)};
    auto key = std::make_pair(a.source_robot, a.source_id);
    if (!ledger.emplace(std::move(key), std::move(a)).second)
      return Error{ErrorCode::Invalid, "restore: an adoption record appears twice"};
  }
  impl_->beliefs = std::move(by_id);
  impl_->adopted = std::move(ledger);
  impl_->state = state;
  impl_->changes.clear();
  impl_->rebuild_indexes();
  return std::monostate{};
}

// --- export -----------------------------------------------------------------

namespace {
nlohmann::json number(double x) {
  if (std::isfinite(x)) return x;
  return std::isnan(x) ? "nan" : x > 0 ? "inf" : "-inf";  // JSON has no inf
}
nlohmann::json numbers(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(number(x));
  return a;
}
}  // namespace

nlohmann::json to_json(const Belief& b) {
  nlohmann::json j;
  j["id"] = b.id;
  j["type"] = idl_type_name(b.type);  // the IDL's spelling (idl/README.md, "Beliefs as JSON")
  j["name"] = b.name;
  j["value"] = numbers(b.flat_value());         // the IDL's flat `value`
  j["fields"] = value_json(b.typed());          // the same, named (belief_values.hpp)
  j["uncertainty"] = numbers(b.flat_sigma());
  j["parent"] = b.parent;
  j["children"] = b.children;
  j["wp"] = b.wp;
  j["source_robot"] = b.source_robot;
  j["revision"] = b.revision;
  j["observations"] = b.observations;
  j["frame"] = idl_frame_name(b.frame);
  j["first_seq"] = b.first_seq;
  j["last_seq"] = b.last_seq;
  if (b.type == BeliefType::Image2) j["image_bytes"] = b.image.size();
  if (!b.contributors.empty()) j["contributors"] = b.contributors;  // the origins of other beliefs fused in (issue 22 §2)
  if (b.provenance != Provenance{}) {
    // Adopted from a peer (§5.5; belief.hpp Provenance).
    const Provenance& p = b.provenance;
    j["provenance"] = {{"source_id", p.source_id},
                       {"source_revision", p.source_revision},
                       {"transform", numbers(p.transform)},
                       {"transform_sigma_m", number(p.transform_sigma_m)},
                       {"transform_sigma_rad", number(p.transform_sigma_rad)}};
  }
  return j;
}

nlohmann::json BeliefStore::to_json() const {
  const Impl& s = *impl_;
  nlohmann::json out;
  out["robot"] = s.robot_id;
  out["world_frame_known"] = s.state.world_frame_known;
  out["last_seq"] = s.state.last_seq;
  out["next_id"] = s.state.next_id;
  out["world_T_odom"] = numbers(pose_value(s.state.world_T_odom));
  nlohmann::json list = nlohmann::json::array();
  for (const auto& [id, b] : s.beliefs) list.push_back(beliefs::to_json(b));
  out["beliefs"] = std::move(list);
  return out;
}

std::string BeliefStore::describe() const {
  std::string out;
  for (const auto& [id, b] : impl_->beliefs) {
    std::string what = b.wp;
    if (what.empty()) {
      std::vector<std::string> v;
      for (double x : b.flat_value()) {  // the flat (wire) numbers, as they are
        if (v.size() == 16) break;
        v.push_back(num(x));
      }
      what = "[" + fmt::format("{}", fmt::join(v, ", ")) + "]";
    }
    out += fmt::format("{:>6} {:<11} {:<18} {:<5} obs {:>3} rev {:>3}  {}\n", id, type_name(b.type), b.name,
                       b.frame == Frame::World ? "world" : "robot", b.observations, b.revision, what);
  }
  return out;
}

}  // namespace wpca::beliefs
