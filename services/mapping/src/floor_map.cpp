#include "wpca/mapping/floor_map.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

namespace wpca::mapping {

namespace {

constexpr int kGrowCells = 64;              // the window grows by at least this much, so growth is rare
constexpr std::int64_t kMaxIndex = 1 << 24;  // 840 km at 5 cm: beyond it a pose is garbage
constexpr std::size_t kMaxCells = std::size_t{1} << 28;

Eigen::Isometry2d planar(const Eigen::Isometry3d& t) {
  // The pose's heading about z; tilt is perception's business.
  Eigen::Isometry2d out = Eigen::Isometry2d::Identity();
  out.linear() = Eigen::Rotation2Dd(std::atan2(t.linear()(1, 0), t.linear()(0, 0))).toRotationMatrix();
  out.translation() = t.translation().head<2>();
  return out;
}

std::int64_t pack(std::int64_t ix, std::int64_t iy) { return ((ix + kMaxIndex) << 32) | (iy + kMaxIndex); }
std::int64_t unpack_x(std::int64_t key) { return (key >> 32) - kMaxIndex; }
std::int64_t unpack_y(std::int64_t key) { return (key & 0xffffffff) - kMaxIndex; }

}  // namespace

const char* occupancy_name(Occupancy o) {
  switch (o) {
    case Occupancy::Free: return "free";
    case Occupancy::Occupied: return "occupied";
    case Occupancy::Unknown: break;
  }
  return "unknown";
}

FloorMap::FloorMap(double cell_m) : cell_m_(cell_m) {
  if (!(cell_m > 0 && cell_m <= 10)) throw std::invalid_argument(fmt::format("a floor map's cell must be in (0, 10] m, not {}", cell_m));
}

std::int64_t FloorMap::key(const Eigen::Vector2d& xy) const {
  const double fx = std::floor(xy.x() / cell_m_), fy = std::floor(xy.y() / cell_m_);
  if (!(std::abs(fx) < kMaxIndex && std::abs(fy) < kMaxIndex)) return -1;  // NaN or absurdly far
  return pack(static_cast<std::int64_t>(fx), static_cast<std::int64_t>(fy));
}

Occupancy FloorMap::classify(float l) {
  if (l < kFreeBelow) return Occupancy::Free;
  if (l > kOccupiedAbove) return Occupancy::Occupied;
  return Occupancy::Unknown;
}

float FloorMap::value(int ix, int iy) const {
  const int x = ix - min_ix_, y = iy - min_iy_;
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return 0.0f;
  return log_odds_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)];
}

void FloorMap::ensure(int ix0, int iy0, int ix1, int iy1) {
  if (width_ > 0 && ix0 >= min_ix_ && iy0 >= min_iy_ && ix1 < min_ix_ + width_ && iy1 < min_iy_ + height_) return;
  int nx0 = ix0 - kGrowCells, ny0 = iy0 - kGrowCells, nx1 = ix1 + kGrowCells, ny1 = iy1 + kGrowCells;
  if (width_ > 0) {
    nx0 = std::min(nx0, min_ix_);
    ny0 = std::min(ny0, min_iy_);
    nx1 = std::max(nx1, min_ix_ + width_ - 1);
    ny1 = std::max(ny1, min_iy_ + height_ - 1);
  }
  const int w = nx1 - nx0 + 1, h = ny1 - ny0 + 1;
  std::vector<float> grown(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0.0f);
  for (int y = 0; y < height_; ++y)
    std::copy_n(log_odds_.begin() + static_cast<std::ptrdiff_t>(y) * width_, width_,
                grown.begin() + static_cast<std::ptrdiff_t>(y + min_iy_ - ny0) * w + (min_ix_ - nx0));
  log_odds_ = std::move(grown);
  min_ix_ = nx0;
  min_iy_ = ny0;
  width_ = w;
  height_ = h;
}

bool FloorMap::integrate(const Eigen::Isometry3d& world_T_robot, const wp::FloorScan& scan) {
  const Eigen::Isometry2d map_T_robot = planar(world_T_robot);
  if (!map_T_robot.matrix().allFinite() || !(scan.cell_m > 0)) return false;
  // Beyond the map's reach (half the index range, so the scan's cells stay in it too).
  if (!((map_T_robot.translation().cwiseAbs() / cell_m_).maxCoeff() < static_cast<double>(kMaxIndex / 2))) return false;
  const Eigen::Isometry2d robot_T_map = map_T_robot.inverse();
  const double half = 0.5 * scan.cell_m;

  // Each scan cell is a square turned by the heading; the map cells whose
  // centres it holds are its floor. The turned squares tile the floor as the
  // scan's cells do, so a turned scan leaves no holes between its cells.
  std::vector<std::int64_t> free_keys, occupied_keys;
  for (const Eigen::Vector2f& c : scan.floor_xy) {
    const Eigen::Vector2d centre = c.cast<double>();
    if (!centre.allFinite()) continue;
    Eigen::AlignedBox2d box;
    for (double sx : {-half, half})
      for (double sy : {-half, half}) box.extend(map_T_robot * (centre + Eigen::Vector2d(sx, sy)));
    const double x0 = std::floor(box.min().x() / cell_m_), x1 = std::floor(box.max().x() / cell_m_);
    const double y0 = std::floor(box.min().y() / cell_m_), y1 = std::floor(box.max().y() / cell_m_);
    if (!(std::abs(x0) < kMaxIndex && std::abs(x1) < kMaxIndex && std::abs(y0) < kMaxIndex && std::abs(y1) < kMaxIndex)) continue;
    for (auto ix = static_cast<std::int64_t>(x0); ix <= static_cast<std::int64_t>(x1); ++ix)
      for (auto iy = static_cast<std::int64_t>(y0); iy <= static_cast<std::int64_t>(y1); ++iy) {
        const Eigen::Vector2d m((static_cast<double>(ix) + 0.5) * cell_m_, (static_cast<double>(iy) + 0.5) * cell_m_);
        const Eigen::Vector2d local = robot_T_map * m - centre;
        // Half-open, as the scan's cells are: a centre on a shared side belongs to one square.
        if (local.x() >= -half && local.x() < half && local.y() >= -half && local.y() < half) free_keys.push_back(pack(ix, iy));
      }
  }
  for (const auto& e : scan.boundary)
    if (e.obstacle)
      if (const std::int64_t k = key(map_T_robot * e.xy.cast<double>()); k >= 0) occupied_keys.push_back(k);
  // One sighting per cell per scan.
  for (auto* keys : {&free_keys, &occupied_keys}) {
    std::sort(keys->begin(), keys->end());
    keys->erase(std::unique(keys->begin(), keys->end()), keys->end());
  }
  if (free_keys.empty() && occupied_keys.empty()) return true;

  std::int64_t ix0 = std::numeric_limits<std::int64_t>::max(), iy0 = ix0, ix1 = std::numeric_limits<std::int64_t>::min(), iy1 = ix1;
  for (const auto* keys : {&free_keys, &occupied_keys})
    for (std::int64_t k : *keys) {
      ix0 = std::min(ix0, unpack_x(k));
      ix1 = std::max(ix1, unpack_x(k));
      iy0 = std::min(iy0, unpack_y(k));
      iy1 = std::max(iy1, unpack_y(k));
    }
  if (width_ > 0) {
    ix0 = std::min<std::int64_t>(ix0, min_ix_);
    iy0 = std::min<std::int64_t>(iy0, min_iy_);
    ix1 = std::max<std::int64_t>(ix1, min_ix_ + width_ - 1);
    iy1 = std::max<std::int64_t>(iy1, min_iy_ + height_ - 1);
  }
  // A pose far from the rest of the map (garbage) would make the grid huge.
  if (static_cast<std::uint64_t>(ix1 - ix0 + 1 + 2 * kGrowCells) * static_cast<std::uint64_t>(iy1 - iy0 + 1 + 2 * kGrowCells) > kMaxCells)
    return false;
  ensure(static_cast<int>(ix0), static_cast<int>(iy0), static_cast<int>(ix1), static_cast<int>(iy1));
  const auto add = [&](std::int64_t k, float hit) {
    float& l = log_odds_[static_cast<std::size_t>(unpack_y(k) - min_iy_) * static_cast<std::size_t>(width_) +
                         static_cast<std::size_t>(unpack_x(k) - min_ix_)];
    l = std::clamp(l + hit, -kClamp, kClamp);
  };
  for (std::int64_t k : free_keys)
    if (!std::binary_search(occupied_keys.begin(), occupied_keys.end(), k)) add(k, kFreeHit);
  for (std::int64_t k : occupied_keys) add(k, kOccupiedHit);
  return true;
}

Occupancy FloorMap::at(const Eigen::Vector2d& xy) const { return classify(log_odds(xy)); }

float FloorMap::log_odds(const Eigen::Vector2d& xy) const {
  const std::int64_t k = key(xy);
  if (k < 0) return 0.0f;
  const std::int64_t ix = unpack_x(k), iy = unpack_y(k);
  if (ix < min_ix_ || iy < min_iy_ || ix >= min_ix_ + width_ || iy >= min_iy_ + height_) return 0.0f;
  return value(static_cast<int>(ix), static_cast<int>(iy));
}

Eigen::AlignedBox2d FloorMap::bounds() const {
  Eigen::AlignedBox2d box;  // empty
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x) {
      if (log_odds_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)] == 0.0f) continue;
      const Eigen::Vector2d lo(static_cast<double>(min_ix_ + x) * cell_m_, static_cast<double>(min_iy_ + y) * cell_m_);
      box.extend(lo);
      box.extend(lo + Eigen::Vector2d::Constant(cell_m_));
    }
  return box;
}

std::size_t FloorMap::count(Occupancy o) const {
  return static_cast<std::size_t>(std::count_if(log_odds_.begin(), log_odds_.end(), [&](float l) { return classify(l) == o; }));
}

double FloorMap::free_area_m2() const { return static_cast<double>(count(Occupancy::Free)) * cell_m_ * cell_m_; }
double FloorMap::boundary_length_m() const { return static_cast<double>(count(Occupancy::Occupied)) * cell_m_; }

GridMask FloorMap::mask(Occupancy o) const {
  GridMask m = GridMask::zeros(Eigen::Vector2d(min_ix_, min_iy_) * cell_m_, cell_m_, width_, height_);
  for (std::size_t i = 0; i < log_odds_.size(); ++i) m.cells[i] = classify(log_odds_[i]) == o ? 1 : 0;
  return m;
}

Expected<std::monostate> FloorMap::write_ros_map(const std::string& path_stem) const {
  const Eigen::AlignedBox2d box = bounds();
  if (box.isEmpty()) return Error(ErrorCode::Invalid, "the floor map is empty: there is no map to write to " + path_stem + ".pgm");
  const int x0 = static_cast<int>(std::lround(box.min().x() / cell_m_)), y0 = static_cast<int>(std::lround(box.min().y() / cell_m_));
  const int w = static_cast<int>(std::lround(box.sizes().x() / cell_m_)), h = static_cast<int>(std::lround(box.sizes().y() / cell_m_));
  std::string pgm = fmt::format("P5\n{} {}\n255\n", w, h);
  pgm.reserve(pgm.size() + static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  for (int row = 0; row < h; ++row)  // the image's top row is the map's largest y
    for (int col = 0; col < w; ++col) {
      const Occupancy o = classify(value(x0 + col, y0 + h - 1 - row));
      pgm.push_back(static_cast<char>(o == Occupancy::Occupied ? 0 : o == Occupancy::Free ? 254 : 205));
    }
  const std::string pgm_path = path_stem + ".pgm", yaml_path = path_stem + ".yaml";
  {
    std::ofstream out(pgm_path, std::ios::binary);
    if (!(out << pgm) || !out.flush()) return Error(ErrorCode::Io, "cannot write the floor map image " + pgm_path);
  }
  // map_server reads the image relative to the yaml.
  const std::size_t slash = pgm_path.find_last_of('/');
  const std::string image = slash == std::string::npos ? pgm_path : pgm_path.substr(slash + 1);
  const std::string yaml = fmt::format(
      "image: {}\nmode: trinary\nresolution: {}\norigin: [{}, {}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n", image,
      cell_m_, static_cast<double>(x0) * cell_m_, static_cast<double>(y0) * cell_m_);
  std::ofstream out(yaml_path, std::ios::binary);
  if (!(out << yaml) || !out.flush()) return Error(ErrorCode::Io, "cannot write the floor map description " + yaml_path);
  return std::monostate{};
}

// ---- bytes -----------------------------------------------------------------

namespace {

constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kHeaderBytes = 4 + 4 + 8 + 4 * 4;  // magic, version, cell_m, min_ix, min_iy, width, height
constexpr std::size_t kChecksumBytes = 8;

std::uint64_t fnv1a(std::span<const std::uint8_t> bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::uint8_t b : bytes) h = (h ^ b) * 0x100000001b3ull;
  return h;
}

void put(std::vector<std::uint8_t>& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
std::uint64_t get(std::span<const std::uint8_t> in, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= std::uint64_t{in[at + static_cast<std::size_t>(i)]} << (8 * i);
  return v;
}

}  // namespace

std::vector<std::uint8_t> FloorMap::serialise() const {
  std::vector<std::uint8_t> out{'W', 'P', 'F', 'M'};
  out.reserve(kHeaderBytes + 4 * log_odds_.size() + kChecksumBytes);
  put(out, kVersion, 4);
  put(out, std::bit_cast<std::uint64_t>(cell_m_), 8);
  put(out, static_cast<std::uint32_t>(min_ix_), 4);
  put(out, static_cast<std::uint32_t>(min_iy_), 4);
  put(out, static_cast<std::uint32_t>(width_), 4);
  put(out, static_cast<std::uint32_t>(height_), 4);
  for (float l : log_odds_) put(out, std::bit_cast<std::uint32_t>(l), 4);
  put(out, fnv1a(out), 8);
  return out;
}

Expected<FloorMap> FloorMap::deserialise(std::span<const std::uint8_t> bytes) {
  const auto bad = [](const std::string& why) { return Error(ErrorCode::Parse, "not a floor map: " + why); };
  if (bytes.size() < kHeaderBytes + kChecksumBytes)
    return bad(fmt::format("{} bytes, fewer than the {} of an empty map", bytes.size(), kHeaderBytes + kChecksumBytes));
  if (!std::equal(bytes.begin(), bytes.begin() + 4, "WPFM")) return bad("it does not start with \"WPFM\"");
  if (const auto version = get(bytes, 4, 4); version != kVersion)
    return Error(ErrorCode::Unsupported, fmt::format("floor map version {}, this build reads version {}", version, kVersion));
  const double cell = std::bit_cast<double>(get(bytes, 8, 8));
  const auto min_ix = static_cast<std::int32_t>(get(bytes, 16, 4)), min_iy = static_cast<std::int32_t>(get(bytes, 20, 4));
  const auto w = static_cast<std::int32_t>(get(bytes, 24, 4)), h = static_cast<std::int32_t>(get(bytes, 28, 4));
  if (!(cell > 0 && cell <= 10)) return bad(fmt::format("a cell of {} m", cell));
  if (w < 0 || h < 0 || (w == 0) != (h == 0) || static_cast<std::size_t>(w) * static_cast<std::size_t>(h) > kMaxCells)
    return bad(fmt::format("a grid of {} x {} cells", w, h));
  if (std::abs(std::int64_t{min_ix}) > kMaxIndex || std::abs(std::int64_t{min_iy}) > kMaxIndex ||
      std::int64_t{min_ix} + w > kMaxIndex || std::int64_t{min_iy} + h > kMaxIndex)
    return bad(fmt::format("a grid at cell ({}, {}), beyond the map's reach", min_ix, min_iy));
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  const std::size_t expected = kHeaderBytes + 4 * n + kChecksumBytes;
  if (bytes.size() != expected)
    return bad(fmt::format("{} bytes where a {} x {} grid has {} (truncated or padded)", bytes.size(), w, h, expected));
  if (get(bytes, expected - kChecksumBytes, 8) != fnv1a(bytes.first(expected - kChecksumBytes)))
    return bad("the checksum does not match (the bytes were changed or damaged)");
  FloorMap map(cell);
  map.min_ix_ = min_ix;
  map.min_iy_ = min_iy;
  map.width_ = w;
  map.height_ = h;
  map.log_odds_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float l = std::bit_cast<float>(static_cast<std::uint32_t>(get(bytes, kHeaderBytes + 4 * i, 4)));
    if (!(std::abs(l) <= kClamp)) return bad(fmt::format("cell {} holds {}, outside [-{}, {}]", i, l, kClamp, kClamp));
    map.log_odds_[i] = l;
  }
  return map;
}

double coverage(const FloorMap& map, const GridMask& reference, const Eigen::Isometry2d& reference_T_map) {
  if (reference.cells.size() != static_cast<std::size_t>(std::max(0, reference.width)) * static_cast<std::size_t>(std::max(0, reference.height)))
    return 0.0;  // not a grid
  const Eigen::Isometry2d map_T_reference = reference_T_map.inverse();
  std::size_t total = 0, free = 0;
  for (int iy = 0; iy < reference.height; ++iy)
    for (int ix = 0; ix < reference.width; ++ix) {
      if (!reference.at(ix, iy)) continue;
      ++total;
      free += map.at(map_T_reference * reference.center(ix, iy)) == Occupancy::Free ? 1 : 0;
    }
  return total == 0 ? 0.0 : static_cast<double>(free) / static_cast<double>(total);
}

}  // namespace wpca::mapping
