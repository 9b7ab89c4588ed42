// Point generation. Each group acts on the strokes generated so far
// (left to right, as in "start at a point, translate, rotate", §2.1):
//   e        the generating point (annotation `at`)
//   Z2       before a continuous group: the characteristic function that cuts
//            it to `range` (Figure 2.3(d)); otherwise a reflection (the cube's
//            parallel faces, §2.2); Z2:Rot a half turn
//   R, R2    sweep along `dir` (or u, v) over the range, sampled by `step`
//   T        `count` translations by `step` (§2.1.1)
//   Zn       n rotated copies (2π/n) about `axis` through `center`
//   O        rotation sampled by `step` (a circle when acting on a point)
#include "wpca/wplang/points.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::lang {

std::size_t GeneratedPoints::size() const {
  std::size_t n = 0;
  for (const auto& s : strokes) n += s.points.size();
  return n;
}

std::vector<Point3> GeneratedPoints::points() const {
  std::vector<Point3> out;
  out.reserve(size());
  for (const auto& s : strokes) out.insert(out.end(), s.points.begin(), s.points.end());
  return out;
}

namespace {

using Eigen::Vector3d;
using Strokes = std::vector<std::vector<Vector3d>>;

struct Range {
  double low = 0.0;
  double high = 1.0;
  bool angle = false;  // written in deg or rad
};

std::optional<Vector3d> vector_of(const Value& v) {
  if (v.kind != Value::Kind::Tuple || v.items.size() < 2 || v.items.size() > 3) return std::nullopt;
  Vector3d out = Vector3d::Zero();
  for (std::size_t i = 0; i < v.items.size(); ++i) {
    const auto x = number_si(v.items[i], collective_unit(v));
    if (!x) return std::nullopt;
    out[static_cast<Eigen::Index>(i)] = *x;
  }
  return out;
}

std::optional<Vector3d> annotation_vector(const WpGroup& g, const char* key) {
  const Annotation* a = g.find(key);
  return a ? vector_of(a->value) : std::nullopt;
}

std::optional<double> annotation_number(const WpGroup& g, const char* key) {
  const Annotation* a = g.find(key);
  return a ? number_si(a->value) : std::nullopt;
}

std::optional<Vector3d> annotation_axis(const WpGroup& g) {
  const Annotation* a = g.find("axis");
  if (!a) return std::nullopt;
  if (a->value.kind == Value::Kind::Name) {
    if (a->value.text == "x") return Vector3d::UnitX();
    if (a->value.text == "y") return Vector3d::UnitY();
    return Vector3d::UnitZ();
  }
  auto v = vector_of(a->value);
  if (v && v->norm() > 0) return v->normalized();
  return std::nullopt;
}

std::optional<Range> annotation_range(const WpGroup& g) {
  const Annotation* a = g.find("range");
  if (!a || a->value.kind != Value::Kind::List || a->value.items.size() != 2) return std::nullopt;
  const auto lo = number_si(a->value.items[0], collective_unit(a->value));
  const auto hi = number_si(a->value.items[1], collective_unit(a->value));
  if (!lo || !hi) return std::nullopt;
  return Range{*lo, *hi, is_angle(collective_unit(a->value))};
}

// A unit vector perpendicular to the unit vector `axis`: the basis vector
// least aligned with it (x for the z axis, y for the x axis), made orthogonal.
Vector3d perpendicular(const Vector3d& axis) {
  Eigen::Index least = 0;
  axis.cwiseAbs().minCoeff(&least);
  const Vector3d reference = Vector3d::Unit(least);
  return (reference - reference.dot(axis) * axis).normalized();
}

// How many independent axes a factor of a direct product translates along.
int translation_axes(const WpGroup& g) {
  int n = g.kind == GroupKind::Translation ? 1 : g.kind == GroupKind::Translation2 ? 2 : 0;
  for (const auto& f : g.factors) n += translation_axes(f);
  return n;
}

bool is_continuous(GroupKind k) {
  return k == GroupKind::Translation || k == GroupKind::Translation2 || k == GroupKind::Rotation ||
         k == GroupKind::FiniteTranslation;
}

// Samples of [low, high] no further apart than `step`, both ends included.
std::vector<double> samples(const Range& r, double step) {
  const double span = r.high - r.low;
  const auto n = static_cast<std::size_t>(std::ceil(std::abs(span) / step - 1e-9));
  std::vector<double> out;
  if (n == 0) return {r.low};
  for (std::size_t i = 0; i <= n; ++i) out.push_back(r.low + span * static_cast<double>(i) / static_cast<double>(n));
  return out;
}

class Generator {
 public:
  Generator(const PointOptions& options, GeneratedPoints& out) : options_(options), out_(out) {}

  std::optional<Error> run(const WpExpr& wp) {
    // A NaN step would make every sample count NaN and slip past the size check.
    if (!std::isfinite(options_.step_m) || options_.step_m <= 0)
      return Error{ErrorCode::Invalid, fmt::format("the sampling step must be a positive, finite length (got {} m)", options_.step_m), to_location(wp.range)};
    if (!std::isfinite(options_.angle_step_rad) || options_.angle_step_rad <= 0)
      return Error{ErrorCode::Invalid, fmt::format("the angle step must be a positive, finite angle (got {} rad)", options_.angle_step_rad), to_location(wp.range)};
    for (std::size_t i = 0; i < wp.groups.size(); ++i) {
      const WpGroup& g = wp.groups[i];
      const WpGroup* next = i + 1 < wp.groups.size() ? &wp.groups[i + 1] : nullptr;
      if (i == 0) start(g);
      // Refuse before generating: a tiny step or a large Zn would exhaust memory.
      const double predicted = static_cast<double>(count()) * growth(g, next);
      if (!(predicted <= static_cast<double>(options_.max_points)))  // also NaN
        return Error{ErrorCode::Unsupported, fmt::format("the point set of this WP would exceed {} points ({:.3g}); use a larger step",
                                 options_.max_points, predicted), to_location(g.range)};
      if (auto e = check_range_kind(g)) return e;
      if (auto e = apply(g, next)) return e;
      if (count() == 0) return Error{ErrorCode::Invalid, "this WP generates no points", to_location(g.range)};
      if (count() > options_.max_points)
        return Error{ErrorCode::Unsupported, fmt::format("the point set of this WP exceeds {} points; use a larger step", options_.max_points), to_location(g.range)};
    }
    return std::nullopt;
  }

  Strokes strokes;

 private:
  std::size_t count() const {
    std::size_t n = 0;
    for (const auto& s : strokes) n += s.size();
    return n;
  }

  std::vector<Vector3d> all_points() const {
    std::vector<Vector3d> p;
    for (const auto& s : strokes) p.insert(p.end(), s.begin(), s.end());
    return p;
  }

  void start(const WpGroup& g) {
    Vector3d at = Vector3d::Zero();
    if (g.kind == GroupKind::Identity) {
      if (auto a = annotation_vector(g, "at")) at = *a;
    } else if (g.kind == GroupKind::Rotation) {
      // A bare O is the circle of Table 2.1: rotate the point center + r·u,
      // u a unit vector perpendicular to the axis ((r, 0, 0) for the z axis).
      const Vector3d center = annotation_vector(g, "center").value_or(Vector3d::Zero());
      const double radius = annotation_number(g, "radius").value_or(1.0);
      if (!annotation_number(g, "radius")) out_.notes.push_back("O without a radius: radius 1 m assumed");
      at = center + radius * perpendicular(annotation_axis(g).value_or(Vector3d::UnitZ()));
    } else {
      out_.notes.push_back(fmt::format("no generating point e: the origin is assumed for {}", group_symbol(g)));
    }
    strokes = {{at}};
  }

  Range take_range(const WpGroup& g, Range fallback, const char* what) {
    if (auto r = annotation_range(g)) return *r;
    if (pending_range_) {
      Range r = *pending_range_;
      pending_range_.reset();
      return r;
    }
    std::string note = fmt::format("{} is unbounded: sampled over [{}, {}]", what, format_number(fallback.low), format_number(fallback.high));
    if (std::find(out_.notes.begin(), out_.notes.end(), note) == out_.notes.end()) out_.notes.push_back(std::move(note));
    return fallback;
  }

  // A range cuts translations in lengths and rotations in angles.
  std::optional<Error> check_range_kind(const WpGroup& g) const {
    std::optional<Range> r = annotation_range(g);
    if (!r && g.kind != GroupKind::Cyclic) r = pending_range_;
    if (!r) return std::nullopt;
    const bool translation = g.kind == GroupKind::Translation || g.kind == GroupKind::Translation2;
    if (translation && r->angle)
      return Error{ErrorCode::Invalid, fmt::format("{} translates, but its range is an angle: give the Z2 range in lengths (m, cm, mm)", group_symbol(g)), to_location(g.range)};
    if (g.kind == GroupKind::Rotation && !r->angle)
      return Error{ErrorCode::Invalid, "O rotates, but its range is a length: give the Z2 range in angles (deg, rad)", to_location(g.range)};
    return std::nullopt;
  }

  // How many times more points `g` makes (an estimate that is never too small).
  double growth(const WpGroup& g, const WpGroup* next) const {
    auto range_samples = [&](double fallback_span, double step_size) {
      double span = fallback_span;
      if (auto r = annotation_range(g)) span = r->high - r->low;
      else if (pending_range_) span = pending_range_->high - pending_range_->low;
      if (g.kind == GroupKind::Translation)
        if (auto to = annotation_vector(g, "to")) span = (*to - strokes.front().front()).norm();
      return std::ceil(std::abs(span) / step_size) + 1.0;
    };
    switch (g.kind) {
      case GroupKind::Identity: return 1.0;
      case GroupKind::Translation: return range_samples(1.0, step(g));
      case GroupKind::Translation2: {
        const double n = range_samples(1.0, step(g));
        return n * n;
      }
      case GroupKind::FiniteTranslation: return std::max(1.0, annotation_number(g, "count").value_or(2.0));
      case GroupKind::Rotation:
        return range_samples(2.0 * M_PI, std::max(annotation_number(g, "step").value_or(options_.angle_step_rad), 1e-6));
      case GroupKind::Cyclic: return static_cast<double>(cyclic_order(g.digits).value_or(1));
      case GroupKind::Product: {
        double f = 1.0;
        for (const auto& factor : g.factors) f *= growth(factor, next);
        return f;
      }
    }
    return 1.0;
  }

  double step(const WpGroup& g) const { return std::max(annotation_number(g, "step").value_or(options_.step_m), 1e-6); }

  std::optional<Error> apply(const WpGroup& g, const WpGroup* next) {
    switch (g.kind) {
      case GroupKind::Identity: return std::nullopt;
      case GroupKind::Translation: sweep(g); return std::nullopt;
      case GroupKind::Translation2: sweep2(g); return std::nullopt;
      case GroupKind::FiniteTranslation: finite_translation(g); return std::nullopt;
      case GroupKind::Rotation: rotation(g); return std::nullopt;
      case GroupKind::Product: {
        // The translations of a direct product span independent axes, so that
        // [R x R x R] = [R x R2] = R³ (x, y, z), as [R x R] is R2 (x, y).
        // A Z2 range before the product cuts each of its translations, as it cuts both axes of R2.
        const std::optional<int> outer = product_axis_;  // a nested product continues the axes
        const std::optional<Range> cut = pending_range_;
        int axis = outer.value_or(0);
        for (const auto& f : g.factors) {
          product_axis_ = axis;
          axis += translation_axes(f);
          if (translation_axes(f) > 0) pending_range_ = cut;
          auto e = apply(f, nullptr);
          if (e) {
            product_axis_ = outer;
            return e;
          }
        }
        product_axis_ = outer;
        return std::nullopt;
      }
      case GroupKind::Cyclic: {
        const auto n = cyclic_order(g.digits);
        if (!n) return Error{ErrorCode::Invalid, fmt::format("'Z{}' is not a valid cyclic group", g.digits), to_location(g.range)};
        const bool characteristic =
            *n == 2 && g.tag.empty() && (g.find("range") || (next && is_continuous(next->kind)));
        if (characteristic) {
          pending_range_ = annotation_range(g);  // without one, the next group notes its default
          return std::nullopt;
        }
        if (*n == 2 && g.tag != "Rot") {
          reflect(g);
          return std::nullopt;
        }
        rotate_copies(g, *n);
        return std::nullopt;
      }
    }
    return std::nullopt;
  }

  Vector3d translation_dir(const WpGroup& g, Range& range, bool& range_set) {
    range_set = false;
    if (auto to = annotation_vector(g, "to")) {
      const Vector3d from = strokes.front().front();
      const Vector3d d = *to - from;
      if (d.norm() > 0) {
        range = Range{0.0, d.norm()};
        range_set = true;
        return d.normalized();
      }
    }
    auto d = annotation_vector(g, "dir");
    return d && d->norm() > 0 ? d->normalized() : default_axis(0);
  }

  void sweep(const WpGroup& g) {
    Range range;
    bool from_to = false;
    const Vector3d dir = translation_dir(g, range, from_to);
    if (from_to)
      pending_range_.reset();  // `to` fixes the segment
    else
      range = take_range(g, Range{0.0, 1.0}, "R");
    const auto ts = samples(range, step(g));
    Strokes next;
    for (const auto& s : strokes) {
      if (s.size() == 1) {
        std::vector<Vector3d> line;
        for (double t : ts) line.push_back(s.front() + t * dir);
        next.push_back(std::move(line));
      } else {
        for (double t : ts) {
          std::vector<Vector3d> copy;
          for (const auto& p : s) copy.push_back(p + t * dir);
          next.push_back(std::move(copy));
        }
      }
    }
    strokes = std::move(next);
    closed_.clear();
  }

  void sweep2(const WpGroup& g) {
    const Vector3d u = annotation_vector(g, "u").value_or(default_axis(0)).normalized();
    const Vector3d v = annotation_vector(g, "v").value_or(default_axis(1)).normalized();
    const Range range = take_range(g, Range{0.0, 1.0}, "R2");
    const auto ts = samples(range, step(g));
    Strokes next;
    for (const auto& s : strokes)
      for (const auto& p : s)
        for (double b : ts) {  // one row (stroke) per v sample
          std::vector<Vector3d> row;
          for (double a : ts) row.push_back(p + a * u + b * v);
          next.push_back(std::move(row));
        }
    strokes = std::move(next);
    closed_.clear();
  }

  void finite_translation(const WpGroup& g) {
    const Vector3d dir = annotation_vector(g, "dir").value_or(Vector3d::UnitX()).normalized();
    const double s = step(g);
    auto count = annotation_number(g, "count");
    if (!count) out_.notes.push_back("T without a count: 2 translations assumed");
    const auto n = static_cast<std::size_t>(count.value_or(2.0));
    Strokes next;
    for (std::size_t k = 0; k < n; ++k)
      for (const auto& st : strokes) {
        std::vector<Vector3d> copy;
        for (const auto& p : st) copy.push_back(p + static_cast<double>(k) * s * dir);
        next.push_back(std::move(copy));
      }
    strokes = std::move(next);
    closed_.clear();
  }

  // The plane the fiber lies in, when it is a surface (not a point or a line).
  struct Shape {
    Vector3d centroid;
    Vector3d normal;      // smallest principal direction
    Vector3d main_dir;    // largest principal direction
    int dimension = 0;    // 0 point, 1 line, 2 surface, 3 volume
    double extent = 0;    // largest bounding-box side
  };

  Shape analyse() const {
    const auto pts = all_points();
    Shape s;
    s.centroid = Vector3d::Zero();
    for (const auto& p : pts) s.centroid += p;
    s.centroid /= static_cast<double>(pts.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    Vector3d lo = pts.front(), hi = pts.front();
    for (const auto& p : pts) {
      const Vector3d d = p - s.centroid;
      cov += d * d.transpose();
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    s.extent = (hi - lo).maxCoeff();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    const Vector3d values = eig.eigenvalues();  // ascending
    const double scale = std::max(values[2], 1e-300);
    s.dimension = 0;
    for (int i = 0; i < 3; ++i)
      if (values[i] > 1e-9 * scale && values[2] > 1e-18) ++s.dimension;
    s.normal = eig.eigenvectors().col(0);
    if (s.normal.z() < 0 || (s.normal.z() == 0 && s.normal.sum() < 0)) s.normal = -s.normal;
    s.main_dir = eig.eigenvectors().col(2);
    return s;
  }

  void reflect(const WpGroup& g) {
    const Shape shape = analyse();
    Vector3d normal;
    if (auto n = annotation_vector(g, "normal"))
      normal = n->normalized();
    else if (shape.dimension == 2)
      normal = shape.normal;  // parallel faces (§2.2)
    else if (shape.dimension == 1)
      normal = Vector3d::UnitZ().cross(shape.main_dir).normalized();
    else
      normal = Vector3d::UnitX();
    if (!normal.allFinite() || normal.norm() == 0) normal = Vector3d::UnitX();
    const Vector3d through = annotation_vector(g, "center").value_or(shape.centroid + normal * (shape.extent / 2.0));
    Strokes next = strokes;
    for (const auto& s : strokes) {
      std::vector<Vector3d> copy;
      for (const auto& p : s) copy.push_back(p - 2.0 * (p - through).dot(normal) * normal);
      next.push_back(std::move(copy));
    }
    strokes = std::move(next);
    closed_.clear();
  }

  void rotate_copies(const WpGroup& g, std::uint64_t n) {
    const Shape shape = analyse();
    // Defaults: a 2D or 3D fiber under Z3 turns about the diagonal (the cube's
    // and the corner's three faces); everything else turns about z.
    const bool diagonal = n == 3 && shape.dimension >= 2;
    const Vector3d axis = annotation_axis(g).value_or(diagonal ? Vector3d(1, 1, 1).normalized() : Vector3d::UnitZ());
    const double angle = 2.0 * M_PI / static_cast<double>(n);
    Vector3d center;
    if (auto c = annotation_vector(g, "center")) {
      center = *c;
    } else if (strokes.size() == 1 && strokes.front().size() > 1 && axis == Vector3d::UnitZ()) {
      // A single open stroke: the center that joins the copies end to start
      // (the square's sides, Figure 2.4): (I - R) c = end - R start.
      const Vector3d a = strokes.front().front(), b = strokes.front().back();
      const Eigen::Matrix2d rot = Eigen::Rotation2Dd(angle).toRotationMatrix();
      const Eigen::Vector2d c2 = (Eigen::Matrix2d::Identity() - rot).lu().solve(b.head<2>() - rot * a.head<2>());
      center = Vector3d(c2.x(), c2.y(), a.z());
    } else if (shape.dimension == 2 && diagonal) {
      center = strokes.front().front();  // the corner point e of e ≀ [R×R] ≀ Z3
    } else {
      center = shape.centroid;
    }
    Strokes next;
    for (std::uint64_t k = 0; k < n; ++k) {
      const Eigen::Matrix3d r = Eigen::AngleAxisd(angle * static_cast<double>(k), axis).toRotationMatrix();
      for (const auto& s : strokes) {
        std::vector<Vector3d> copy;
        for (const auto& p : s) copy.push_back(center + r * (p - center));
        next.push_back(std::move(copy));
      }
    }
    strokes = std::move(next);
    closed_.clear();
  }

  void rotation(const WpGroup& g) {
    const Vector3d center = annotation_vector(g, "center").value_or(Vector3d::Zero());
    const Vector3d axis = annotation_axis(g).value_or(Vector3d::UnitZ());
    const double step_rad = std::max(annotation_number(g, "step").value_or(options_.angle_step_rad), 1e-6);
    Range range{0.0, 2.0 * M_PI};
    if (auto r = annotation_range(g)) range = *r;
    else if (pending_range_) {
      range = *pending_range_;
      pending_range_.reset();
    }
    auto angles = samples(range, step_rad);
    const bool full_turn = std::abs(range.high - range.low - 2.0 * M_PI) < 1e-12 && angles.size() > 1;
    if (full_turn) angles.pop_back();  // no duplicate point; the stroke is closed instead
    Strokes next;
    std::set<std::size_t> closed;
    for (const auto& s : strokes) {
      if (s.size() == 1) {
        std::vector<Vector3d> arc;
        for (double a : angles) arc.push_back(center + Eigen::AngleAxisd(a, axis) * (s.front() - center));
        if (full_turn) closed.insert(next.size());
        next.push_back(std::move(arc));
      } else {
        for (double a : angles) {
          std::vector<Vector3d> copy;
          for (const auto& p : s) copy.push_back(center + Eigen::AngleAxisd(a, axis) * (p - center));
          next.push_back(std::move(copy));
        }
      }
    }
    strokes = std::move(next);
    closed_ = std::move(closed);
  }

  // The default direction of a translation: x (then y for R2's v), or the
  // next free axes inside a direct product.
  Vector3d default_axis(int offset) const { return Vector3d::Unit((product_axis_.value_or(0) + offset) % 3); }

  const PointOptions& options_;
  GeneratedPoints& out_;
  std::optional<int> product_axis_;  // inside a product: the first axis of this factor
  std::optional<Range> pending_range_;

 public:
  std::set<std::size_t> closed_;  // indices of closed strokes (full circles)
};

}  // namespace

Expected<GeneratedPoints> generate_points(const WpExpr& wp, const PointOptions& options) {
  GeneratedPoints out;
  if (wp.groups.empty()) return Error{ErrorCode::Invalid, "an empty WP generates no points", to_location(wp.range)};
  Generator generator(options, out);
  if (auto error = generator.run(wp)) return *error;
  for (const auto& s : generator.strokes) {
    Stroke stroke;
    for (const auto& p : s) stroke.points.push_back({p.x(), p.y(), p.z()});
    stroke.closed = generator.closed_.count(out.strokes.size()) > 0;
    out.strokes.push_back(std::move(stroke));
  }
  return out;
}

std::string format_points(const GeneratedPoints& points) {
  std::string out;
  for (std::size_t i = 0; i < points.strokes.size(); ++i) {
    if (i) out += "\n";
    for (const auto& p : points.strokes[i].points) {
      auto clean = [](double v) { return std::abs(v) < 5e-5 ? 0.0 : v; };  // no "-0.0000"
      out += fmt::format("{:.4f} {:.4f} {:.4f}\n", clean(p[0]), clean(p[1]), clean(p[2]));
    }
  }
  return out;
}

}  // namespace wpca::lang
