#include "map_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include <fmt/format.h>

namespace wpca::bench {

namespace {

void check_same_length(const Trajectory& est, const Trajectory& ref) {
  if (est.size() != ref.size()) throw std::invalid_argument(fmt::format("trajectories of {} and {} poses: want equal lengths", est.size(), ref.size()));
}

double rotation_angle_deg(const Eigen::Matrix3d& r) {
  // The angle of a rotation from its trace, clamped against rounding.
  const double c = std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

}  // namespace

Stats statistics(std::vector<double> values) {
  Stats s;
  s.count = values.size();
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  const double n = static_cast<double>(values.size());
  s.min = values.front();
  s.max = values.back();
  const std::size_t mid = values.size() / 2;
  s.median = values.size() % 2 == 1 ? values[mid] : (values[mid - 1] + values[mid]) / 2;
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / n;
  for (double v : values) {
    s.sse += v * v;
    s.std += (v - s.mean) * (v - s.mean);
  }
  s.rmse = std::sqrt(s.sse / n);
  s.std = std::sqrt(s.std / n);
  return s;
}

std::vector<double> ape_translation(const Trajectory& est, const Trajectory& ref) {
  check_same_length(est, ref);
  std::vector<double> e;
  for (std::size_t i = 0; i < est.size(); ++i) e.push_back((est[i].translation() - ref[i].translation()).norm());
  return e;
}

std::vector<double> location_errors(const Trajectory& est, const Trajectory& ref) {
  check_same_length(est, ref);
  std::vector<double> e;
  for (std::size_t i = 0; i < est.size(); ++i) e.push_back((est[i].translation() - ref[i].translation()).head<2>().norm());
  return e;
}

std::vector<double> angular_errors_deg(const Trajectory& est, const Trajectory& ref) {
  check_same_length(est, ref);
  std::vector<double> e;
  for (std::size_t i = 0; i < est.size(); ++i) e.push_back(rotation_angle_deg(ref[i].linear().transpose() * est[i].linear()));
  return e;
}

std::vector<std::pair<std::size_t, std::size_t>> pairs_by_path(const Trajectory& ref, double delta_m) {
  std::vector<std::size_t> ids;
  double path = 0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    if (i > 0) path += (ref[i].translation() - ref[i - 1].translation()).norm();
    if (path >= delta_m) {
      ids.push_back(i);
      path = 0;
    }
  }
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t k = 0; k + 1 < ids.size(); ++k) pairs.emplace_back(ids[k], ids[k + 1]);
  return pairs;
}

RelativeErrors rpe(const Trajectory& est, const Trajectory& ref, double delta_m) {
  check_same_length(est, ref);
  RelativeErrors out;
  for (const auto& [i, j] : pairs_by_path(ref, delta_m)) {
    const Eigen::Isometry3d q = ref[i].inverse() * ref[j], p = est[i].inverse() * est[j];
    const Eigen::Isometry3d e = q.inverse() * p;
    out.translation_m.push_back(e.translation().norm());
    out.rotation_deg.push_back(rotation_angle_deg(e.linear()));
  }
  return out;
}

std::string evo_block(const std::string& title, const std::string& note, const Stats& s) {
  std::string out = title + "\n" + (note.empty() ? "" : note + "\n") + "\n";
  const std::pair<const char*, double> rows[] = {{"max", s.max},   {"mean", s.mean}, {"median", s.median}, {"min", s.min},
                                                 {"rmse", s.rmse}, {"sse", s.sse},   {"std", s.std}};
  for (const auto& [name, value] : rows) out += fmt::format("{:>10}\t{:.6f}\n", name, value);
  return out;
}

}  // namespace wpca::bench
