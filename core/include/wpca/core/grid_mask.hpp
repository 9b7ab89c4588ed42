#pragma once
// A set of floor cells on a regular grid: the reference floor a map is scored
// against (robot/sim's reachable_floor makes one, mapping's coverage reads
// one). A plain value in core so neither needs the other.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

namespace wpca {

struct GridMask {
  Eigen::Vector2d origin_xy = Eigen::Vector2d::Zero();  // the outer corner (min x, min y) of cell (0, 0)
  double cell_m = 0.05;
  int width = 0, height = 0;        // cells along x and y
  std::vector<std::uint8_t> cells;  // row-major by y (index iy * width + ix); non-zero: in the set

  [[nodiscard]] static GridMask zeros(const Eigen::Vector2d& origin_xy, double cell_m, int width, int height) {
    GridMask m;
    m.origin_xy = origin_xy;
    m.cell_m = cell_m;
    m.width = width;
    m.height = height;
    m.cells.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0);
    return m;
  }
  [[nodiscard]] bool in_grid(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < width && iy < height; }
  [[nodiscard]] std::size_t index(int ix, int iy) const {
    return static_cast<std::size_t>(iy) * static_cast<std::size_t>(width) + static_cast<std::size_t>(ix);
  }
  [[nodiscard]] bool at(int ix, int iy) const { return in_grid(ix, iy) && cells[index(ix, iy)] != 0; }
  void set(int ix, int iy, bool value = true) {
    if (in_grid(ix, iy)) cells[index(ix, iy)] = value ? 1 : 0;
  }
  [[nodiscard]] Eigen::Vector2d center(int ix, int iy) const {
    return origin_xy + cell_m * Eigen::Vector2d(static_cast<double>(ix) + 0.5, static_cast<double>(iy) + 0.5);
  }
  // The cell holding xy, when it is in the grid.
  [[nodiscard]] std::optional<Eigen::Vector2i> cell_of(const Eigen::Vector2d& xy) const {
    const Eigen::Vector2d f = (xy - origin_xy) / cell_m;
    if (!(f.x() >= 0 && f.y() >= 0 && f.x() < width && f.y() < height)) return std::nullopt;  // NaN too
    return Eigen::Vector2i(static_cast<int>(std::floor(f.x())), static_cast<int>(std::floor(f.y())));
  }
  [[nodiscard]] bool contains(const Eigen::Vector2d& xy) const {
    const auto c = cell_of(xy);
    return c && at(c->x(), c->y());
  }
  [[nodiscard]] std::size_t count() const {
    std::size_t n = 0;
    for (auto v : cells) n += v != 0 ? 1 : 0;
    return n;
  }
  [[nodiscard]] double area_m2() const { return static_cast<double>(count()) * cell_m * cell_m; }
};

}  // namespace wpca
