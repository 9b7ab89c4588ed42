// Combining WPs (thesis §3.2.5, §3.6.5 belief 5): parallel plane pairs
// [R×R] ≀ Z2, corners e ≀ [R×R] ≀ Z3 (the world frame's WP, §3.2.3) and
// cubes e ≀ Z2 ≀ R² ≀ Z2 ≀ Z3 (three pairs, §2.2). Every rule is local:
// partners come from the (normal, space) index around the changed belief,
// nearest first (antiparallel cells for pairs, the great circle of
// perpendicular cells for corners); a cube's pairs are found through the
// corners its faces share. No step looks at all pairs or triples.

#include <optional>
#include <tuple>

#include "store_impl.hpp"

namespace wpca::beliefs {

namespace {

struct Combo {
  BeliefType type;
  std::vector<BeliefId> children;  // sorted
  BeliefValue value;
  PositionSigma sigma;  // the planes' largest offset sigma
  std::string wp;
  std::uint32_t observations = 0;
  Frame frame = Frame::World;
};

// A set of normal cells, sorted and without duplicates (key order: what
// the index is read in). A sorted vector, not a std::set.
using NormalCell = std::array<long, 3>;
using NormalCells = std::vector<NormalCell>;

NormalCell normal_cell(const Eigen::Vector3d& n) { return {cell(n.x(), kNormalCell), cell(n.y(), kNormalCell), cell(n.z(), kNormalCell)}; }

// The cells within `angle` of a direction in cell c (the neighbourhood
// depends on the direction's cell only), appended unsorted.
void append_near(const NormalCell& c, double angle, NormalCells& out) {
  const int r = normal_radius(angle);
  for (long a = c[0] - r; a <= c[0] + r; ++a)
    for (long b = c[1] - r; b <= c[1] + r; ++b)
      for (long z = c[2] - r; z <= c[2] + r; ++z) out.push_back({a, b, z});
}
void sort_cells(NormalCells& cells) {
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
}

// The normal cells within `angle` of direction n.
NormalCells cells_near(const Eigen::Vector3d& n, double angle) {
  NormalCells out;
  append_near(normal_cell(n), angle, out);
  sort_cells(out);
  return out;
}

// The cells within `angle` of the great circle perpendicular to n: samples
// of the circle closer than one cell, each with its neighbourhood. Marked in
// a dense grid (a unit vector's cells are -4..4 per component) and read out
// in key order: no sort.
NormalCells cells_perpendicular(const Eigen::Vector3d& n, double angle) {
  Eigen::Index least = 0;
  n.cwiseAbs().minCoeff(&least);
  const Eigen::Vector3d u = Eigen::Vector3d::Unit(least).cross(n).normalized(), v = n.cross(u);
  const int samples = static_cast<int>(std::ceil(2.0 * M_PI / kNormalCell));
  const long r = normal_radius(angle), lo = -4 - r, dim = 2 * (4 + r) + 1;
  std::vector<char> mark(static_cast<std::size_t>(dim * dim * dim), 0);
  for (int i = 0; i < samples; ++i) {
    const double t = 2.0 * M_PI * i / samples;
    const NormalCell c = normal_cell(std::cos(t) * u + std::sin(t) * v);
    for (long a = c[0] - r; a <= c[0] + r; ++a)
      for (long b = c[1] - r; b <= c[1] + r; ++b)
        for (long z = c[2] - r; z <= c[2] + r; ++z) mark[static_cast<std::size_t>(((a - lo) * dim + (b - lo)) * dim + (z - lo))] = 1;
  }
  NormalCells out;
  for (long a = 0; a < dim; ++a)
    for (long b = 0; b < dim; ++b)
      for (long z = 0; z < dim; ++z)
        if (mark[static_cast<std::size_t>((a * dim + b) * dim + z)]) out.push_back({a + lo, b + lo, z + lo});
  return out;
}

// Plane ids with a normal in `cells` and a centroid in the 3x3x3 spatial
// cells around `at` (the (normal, space) index).
std::vector<BeliefId> gather_near(const CellIndex& index, const NormalCells& cells, const Eigen::Vector3d& at) {
  std::vector<BeliefId> out;
  const long sx = cell(at.x(), kSpaceCell_m), sy = cell(at.y(), kSpaceCell_m), sz = cell(at.z(), kSpaceCell_m);
  for (const auto& c : cells)
    for (long a = sx - 1; a <= sx + 1; ++a)
      for (long b = sy - 1; b <= sy + 1; ++b)
        for (long z = sz - 1; z <= sz + 1; ++z)
          if (const auto* v = index.at(pack_normal_space(c[0], c[1], c[2], a, b, z))) out.insert(out.end(), v->begin(), v->end());
  return out;
}

// The nearest `cap` of `ids` to `at` (ties by id): deterministic and bounded.
void keep_nearest(std::vector<BeliefId>& ids, const BeliefStore::Impl& s, const Eigen::Vector3d& at, std::size_t cap) {
  std::vector<std::pair<double, BeliefId>> d;
  d.reserve(ids.size());
  for (BeliefId id : ids) d.emplace_back((plane_centroid(s.beliefs.at(id)) - at).norm(), id);
  std::sort(d.begin(), d.end());
  d.erase(std::unique(d.begin(), d.end()), d.end());
  if (d.size() > cap) d.resize(cap);
  ids.clear();
  for (const auto& [dist, id] : d) ids.push_back(id);
}

std::vector<BeliefId> sorted(std::vector<BeliefId> v) {
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace

namespace {

struct Geometry {
  const BeliefStore::Impl& s;
  double cos_par, sin_perp;
  // The world frame's planes (sorted): perception saw them meet (the corner
  // locale test of Algorithm 6), so their corner needs no extent test.
  std::vector<BeliefId> world_corner;
  bool trusted(BeliefId a, BeliefId b) const {
    return std::binary_search(world_corner.begin(), world_corner.end(), a) && std::binary_search(world_corner.begin(), world_corner.end(), b);
  }

  const Belief& at(BeliefId id) const { return s.beliefs.at(id); }

  double max_sigma(const std::vector<BeliefId>& ids) const {
    double u = 0;
    for (BeliefId id : ids) u = std::max(u, at(id).sigma<PlaneSigma>().offset_m);
    return u;
  }
  std::uint32_t min_observations(const std::vector<BeliefId>& ids) const {
    std::uint32_t o = std::numeric_limits<std::uint32_t>::max();
    for (BeliefId id : ids) o = std::min(o, at(id).observations);
    return o;
  }

  // Two planes facing opposite ways, apart by more than a slab (opposite
  // walls, a box's opposite faces); the floor and a table top face the same way.
  std::optional<Combo> pair(BeliefId a, BeliefId b) const {
    const Belief &p = at(a), &q = at(b);
    if (p.type != BeliefType::Plane || q.type != BeliefType::Plane || p.frame != q.frame) return std::nullopt;
    if (plane_normal(p).dot(plane_normal(q)) > -cos_par) return std::nullopt;
    const double separation = std::abs(plane_offset(p) + plane_offset(q));  // n·x = d1 and -n·x = d2
    if (separation <= s.config.min_pair_separation_m) return std::nullopt;
    // Facing each other (a room: each centroid in front of the other plane)
    // or back to back (an object's faces: each behind the other), never one
    // of each (a plane seen from both sides is not a pair).
    const Eigen::Vector3d cp = plane_centroid(p), cq = plane_centroid(q), np = plane_normal(p);
    const double q_ahead = np.dot(cq) - plane_offset(p), p_ahead = plane_normal(q).dot(cp) - plane_offset(q);
    const bool facing = q_ahead > 0 && p_ahead > 0, back_to_back = q_ahead < 0 && p_ahead < 0;
    if (!facing && !back_to_back) return std::nullopt;
    if (separation > (facing ? s.config.max_pair_separation_m : s.config.max_object_pair_separation_m)) return std::nullopt;
    // The extents overlap seen along the normal: the centroids' distance in
    // the plane at most the sum of the extents (sqrt(area)).
    const Eigen::Vector3d apart = cq - cp;
    if ((apart - np.dot(apart) * np).norm() > plane_extent(p) + plane_extent(q)) return std::nullopt;
    Combo c{BeliefType::PlanePair, sorted({a, b}), {}, {}, "", 0, p.frame};
    const Belief& first = at(c.children[0]);
    const Eigen::Vector3d n = plane_normal(first);
    c.value = PlanePairValue{n, separation};
    c.sigma = PositionSigma{max_sigma(c.children)};
    c.wp = pair_wp(n);
    c.observations = min_observations(c.children);
    return c;
  }

  double reach(const Belief& plane) const {
    return std::min(kMaxReach_m, std::max(s.config.corner_reach_m, s.config.corner_extent_factor * plane_extent(plane)));
  }

  bool perpendicular(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const { return std::abs(a.dot(b)) < sin_perp; }

  // Three mutually perpendicular planes meeting near all three (within the
  // reach or the plane's extent from its centroid).
  std::optional<Combo> corner(BeliefId a, BeliefId b, BeliefId c) const {
    const std::array<const Belief*, 3> p{&at(a), &at(b), &at(c)};
    for (const Belief* x : p)
      if (x->type != BeliefType::Plane || x->frame != p[0]->frame) return std::nullopt;
    Eigen::Matrix3d A;
    Eigen::Vector3d d;
    for (int i = 0; i < 3; ++i) {
      A.row(i) = plane_normal(*p[static_cast<std::size_t>(i)]).transpose();
      d(i) = plane_offset(*p[static_cast<std::size_t>(i)]);
    }
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j)
        if (!perpendicular(A.row(i).transpose(), A.row(j).transpose())) return std::nullopt;
    const Eigen::Vector3d x = A.partialPivLu().solve(d);
    if (!x.allFinite()) return std::nullopt;
    if (sorted({a, b, c}) != world_corner)
      for (const Belief* q : p)
        if ((x - plane_centroid(*q)).norm() > reach(*q)) return std::nullopt;
    // Normals face the sensor: inside a room's corner every plane has the
    // others in front of it (concave); a box's corner has them behind (convex).
    CornerKind kind = CornerKind::Concave;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (i != j) {
          const Belief& pi = *p[static_cast<std::size_t>(i)];
          const double ahead = plane_normal(pi).dot(plane_centroid(*p[static_cast<std::size_t>(j)])) - plane_offset(pi);
          if (ahead <= 0) kind = CornerKind::Convex;
        }
    Combo r{BeliefType::Corner, sorted({a, b, c}), {}, {}, "", 0, p[0]->frame};
    r.value = CornerValue{x, static_cast<double>(kind)};
    r.sigma = PositionSigma{max_sigma(r.children)};
    r.wp = corner_wp(x, r.frame);
    r.observations = min_observations(r.children);
    return r;
  }

  // Six planes forming three mutually perpendicular pairs.
  std::optional<Combo> cube(std::vector<BeliefId> planes) const {
    planes = sorted(std::move(planes));
    if (planes.size() != 6 || std::adjacent_find(planes.begin(), planes.end()) != planes.end()) return std::nullopt;
    std::vector<BeliefId> rest = planes;
    std::vector<Combo> pairs;
    while (!rest.empty()) {
      const BeliefId a = rest.front();
      rest.erase(rest.begin());
      std::optional<Combo> found;
      for (auto it = rest.begin(); it != rest.end(); ++it)
        if ((found = pair(a, *it))) {
          rest.erase(it);
          break;
        }
      if (!found) return std::nullopt;
      pairs.push_back(*found);
    }
    Eigen::Matrix3d A;
    Eigen::Vector3d mid, size;
    for (int i = 0; i < 3; ++i) {
      const Combo& c = pairs[static_cast<std::size_t>(i)];
      const Belief &p = at(c.children[0]), &q = at(c.children[1]);
      A.row(i) = plane_normal(p).transpose();
      mid(i) = 0.5 * (plane_offset(p) - plane_offset(q));  // halfway between n·x = d1 and n·x = -d2
      size(i) = std::get<PlanePairValue>(c.value).separation_m;
    }
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j)
        if (!perpendicular(A.row(i).transpose(), A.row(j).transpose())) return std::nullopt;
    const Eigen::Vector3d centre = A.partialPivLu().solve(mid);
    if (!centre.allFinite()) return std::nullopt;
    for (BeliefId id : planes)
      if ((centre - plane_centroid(at(id))).norm() > reach(at(id)) + 0.5 * size.maxCoeff())
        return std::nullopt;
    Combo r{BeliefType::Cube, planes, {}, {}, "", 0, at(planes[0]).frame};
    r.value = CubeValue{centre, size};
    r.sigma = PositionSigma{max_sigma(planes)};
    r.wp = cube_wp(centre, r.frame);
    r.observations = min_observations(planes);
    return r;
  }

  std::optional<Combo> derive(BeliefType type, const std::vector<BeliefId>& children) const {
    for (BeliefId c : children)
      if (!s.beliefs.count(c)) return std::nullopt;
    if (type == BeliefType::PlanePair && children.size() == 2) return pair(children[0], children[1]);
    if (type == BeliefType::Corner && children.size() == 3) return corner(children[0], children[1], children[2]);
    if (type == BeliefType::Cube) return cube(children);
    return std::nullopt;
  }
};

}  // namespace

void BeliefStore::Impl::combine(const std::set<BeliefId>& changed_planes, std::uint64_t seq) {
  const double tau = deg(config.combine_angle_deg);
  Geometry g{*this, std::cos(tau), std::sin(tau), {}};
  if (const auto& frames = by_type[static_cast<std::size_t>(BeliefType::WorldFrame)]; !frames.empty()) {
    const Belief& wf = beliefs.at(*frames.begin());
    if (wf.children.size() == 3) g.world_corner = wf.children;
  }

  // 1. Combined beliefs of the changed planes: update, or remove when their
  //    planes no longer fit together.
  std::set<BeliefId> touched;
  for (BeliefId p : changed_planes)
    if (auto it = combos_of.find(p); it != combos_of.end()) touched.insert(it->second.begin(), it->second.end());
  std::set<BeliefId> changed_pairs;
  for (BeliefId id : touched) {
    auto it = beliefs.find(id);
    if (it == beliefs.end()) continue;
    const auto combo = g.derive(it->second.type, it->second.children);
    if (!combo) {
      remove(id);
      continue;
    }
    const Belief& b = it->second;
    if (b.type == BeliefType::PlanePair) changed_pairs.insert(id);
    Belief derived = b;
    derived.set(combo->value);
    derived.set_sigma(combo->sigma);
    if (derived.same_numbers(b) && b.wp == combo->wp && b.observations == combo->observations) continue;
    Belief& m = modify_begin(id);
    m.set(combo->value);
    m.set_sigma(combo->sigma);
    m.wp = combo->wp;
    m.observations = combo->observations;
    m.last_seq = std::max(m.last_seq, seq);
    modify_end(id, Change::Kind::Updated);
  }

  // 2. New pairs and corners with a changed plane in them. Collected first
  //    and added in (type, children) order: ids do not depend on the order
  //    the index visits candidates in.
  std::map<std::pair<BeliefType, std::vector<BeliefId>>, Combo> found;
  auto offer = [&](std::optional<Combo> c) {
    if (!c || combo_by_children.count({c->type, c->children})) return;
    const auto key = std::make_pair(c->type, c->children);
    found.emplace(key, std::move(*c));
  };
  for (BeliefId pid : changed_planes) {
    auto it = beliefs.find(pid);
    if (it == beliefs.end() || it->second.type != BeliefType::Plane) continue;
    const Belief& p = it->second;
    const Eigen::Vector3d n = plane_normal(p), at = plane_centroid(p);
    NormalCells cells = cells_near(-n, tau);
    std::vector<BeliefId> partners = gather_near(plane_by_normal, cells, at);
    keep_nearest(partners, *this, at, config.max_candidates);
    for (BeliefId q : partners)
      if (q != pid) offer(g.pair(pid, q));
    // Corners: the perpendicular partners near it, then pairs of those
    // perpendicular to each other (the third plane is perpendicular to p too).
    cells = cells_perpendicular(n, tau);
    std::vector<BeliefId> perp;
    for (BeliefId q : gather_near(plane_by_normal, cells, at)) {
      if (q == pid) continue;
      const Belief& bq = beliefs.at(q);
      if (bq.frame != p.frame || !g.perpendicular(n, plane_normal(bq))) continue;
      // The corner lies near both: their centroids cannot be far apart.
      if (!g.trusted(pid, q) && (at - plane_centroid(bq)).norm() > g.reach(p) + g.reach(bq)) continue;
      perp.push_back(q);
    }
    keep_nearest(perp, *this, at, config.max_candidates);
    // The third plane meets the second near both (the corner is within
    // reach of each): pairs of candidates far apart are no corner.
    std::vector<std::tuple<Eigen::Vector3d, Eigen::Vector3d, double>> seen;  // normal, centroid, reach
    seen.reserve(perp.size());
    for (BeliefId q : perp) seen.emplace_back(plane_normal(beliefs.at(q)), plane_centroid(beliefs.at(q)), g.reach(beliefs.at(q)));
    const bool any_trusted = !g.world_corner.empty() && std::binary_search(g.world_corner.begin(), g.world_corner.end(), pid);
    for (std::size_t i = 0; i < perp.size(); ++i)
      for (std::size_t j = i + 1; j < perp.size(); ++j) {
        const auto &[ni, ci, ri] = seen[i];
        const auto &[nj, cj, rj] = seen[j];
        if (!g.perpendicular(ni, nj)) continue;
        if (!any_trusted && (ci - cj).norm() > ri + rj) continue;
        offer(g.corner(pid, perp[i], perp[j]));
      }
  }
  for (auto& [key, c] : found) {
    Belief b;
    b.set(c.value);
    b.set_sigma(c.sigma);
    b.children = c.children;
    b.wp = std::move(c.wp);
    b.source_robot = robot_id;
    b.observations = c.observations;
    b.frame = c.frame;
    b.first_seq = b.last_seq = seq;
    const BeliefId id = add(std::move(b));
    if (c.type == BeliefType::PlanePair) changed_pairs.insert(id);
  }

  // 3. Cubes: three mutually perpendicular pairs, one of them new or changed,
  //    close to each other (a box's pairs share its centre; a room's, seen in
  //    part, are apart by a fraction of its size). A cube's adjacent faces
  //    meet in its corners, so the other two pairs are those of the planes
  //    that share a corner with the changed pair's planes: local, whatever
  //    the store's size; nearest first by the pairs' centres.
  auto pair_centre = [&](const Belief& pair) {
    return Eigen::Vector3d(0.5 * (plane_centroid(beliefs.at(pair.children[0])) + plane_centroid(beliefs.at(pair.children[1]))));
  };
  auto close = [&](double sep_x, const Eigen::Vector3d& cx, double sep_y, const Eigen::Vector3d& cy) {
    return (cx - cy).norm() <= 0.5 * std::min(sep_x, sep_y) + config.corner_reach_m;
  };
  auto combos_of_type = [&](BeliefId child, BeliefType type, std::vector<BeliefId>& out) {
    if (auto c = combos_of.find(child); c != combos_of.end())
      for (BeliefId id : c->second)
        if (beliefs.at(id).type == type) out.push_back(id);
  };
  struct Partner {
    double distance;
    BeliefId id;
    Eigen::Vector3d normal, centre;
    double separation;
  };
  std::map<std::vector<BeliefId>, Combo> cubes;
  for (BeliefId aid : changed_pairs) {
    auto it = beliefs.find(aid);
    if (it == beliefs.end()) continue;
    const Belief& a = it->second;
    const PlanePairValue av = a.as<PlanePairValue>();
    const Eigen::Vector3d na = av.normal, ca = pair_centre(a);
    std::vector<BeliefId> corners, planes, pairs;
    for (BeliefId x : a.children) combos_of_type(x, BeliefType::Corner, corners);
    for (BeliefId k : corners)
      for (BeliefId y : beliefs.at(k).children)
        if (y != a.children[0] && y != a.children[1]) planes.push_back(y);
    std::sort(planes.begin(), planes.end());
    planes.erase(std::unique(planes.begin(), planes.end()), planes.end());
    for (BeliefId y : planes)
      if (auto q = pairs_of.find(y); q != pairs_of.end()) pairs.insert(pairs.end(), q->second.begin(), q->second.end());
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    std::vector<Partner> near;
    for (BeliefId bid : pairs) {
      const Belief& b = beliefs.at(bid);
      const PlanePairValue bv = b.as<PlanePairValue>();
      if (bid == aid || !g.perpendicular(na, bv.normal)) continue;
      const Eigen::Vector3d cb = pair_centre(b);
      if (close(av.separation_m, ca, bv.separation_m, cb)) near.push_back({(cb - ca).norm(), bid, bv.normal, cb, bv.separation_m});
    }
    std::sort(near.begin(), near.end(), [](const Partner& x, const Partner& y) { return std::tie(x.distance, x.id) < std::tie(y.distance, y.id); });
    if (near.size() > config.max_candidates) near.resize(config.max_candidates);
    for (std::size_t i = 0; i < near.size(); ++i)
      for (std::size_t j = i + 1; j < near.size(); ++j) {
        const Partner &b = near[i], &c = near[j];
        if (!g.perpendicular(b.normal, c.normal) || !close(b.separation, b.centre, c.separation, c.centre)) continue;
        const Belief &pb = beliefs.at(b.id), &pc = beliefs.at(c.id);
        std::vector<BeliefId> six{a.children[0], a.children[1], pb.children[0], pb.children[1], pc.children[0], pc.children[1]};
        std::sort(six.begin(), six.end());
        if (cubes.count(six) || combo_by_children.count({BeliefType::Cube, six})) continue;
        if (auto cube = g.cube(six)) cubes.emplace(six, std::move(*cube));
      }
  }
  for (auto& [six, c] : cubes) {
    Belief b;
    b.set(c.value);
    b.set_sigma(c.sigma);
    b.children = six;
    b.wp = std::move(c.wp);
    b.source_robot = robot_id;
    b.observations = c.observations;
    b.frame = c.frame;
    b.first_seq = b.last_seq = seq;
    add(std::move(b));
  }
  // Belief 10 (§3.6.5): WPs have been combined into higher level WPs.
  if (!combo_by_children.empty()) set_innate("wps_combined", 10, FactValue{1.0});
}

}  // namespace wpca::beliefs
