#pragma once
// The generative back end: the point set an annotated WP generates
// (Leyton's generative theory, thesis §2.1; Table 2.1 shapes). Points come as
// ordered strokes (polylines) so motion back ends can follow them.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "wpca/wplang/ast.hpp"
#include "wpca/core/expected.hpp"

namespace wpca::lang {

using Point3 = std::array<double, 3>;

struct Stroke {
  std::vector<Point3> points;
  bool closed = false;  // a full turn of O: the last point joins the first
};

struct PointOptions {
  double step_m = 0.1;                       // sampling step for R, R2 (annotation `step` overrides)
  double angle_step_rad = 10.0 * 3.14159265358979323846 / 180.0;  // for O
  std::size_t max_points = 2'000'000;        // refuse larger sets
};

struct GeneratedPoints {
  std::vector<Stroke> strokes;
  std::vector<std::string> notes;  // defaults that were assumed (unbounded groups, ...)
  [[nodiscard]] std::size_t size() const;
  [[nodiscard]] std::vector<Point3> points() const;
};

[[nodiscard]] Expected<GeneratedPoints> generate_points(const WpExpr& wp, const PointOptions& options = {});

// "x y z" per line, fixed 4 decimals, strokes separated by a blank line.
[[nodiscard]] std::string format_points(const GeneratedPoints& points);

}  // namespace wpca::lang
