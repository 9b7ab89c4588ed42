#pragma once
// The localization benchmark's arithmetic (issue 23 §3; thesis §5.1-5.2):
// the statistics of Tables 5.1-5.4 and of evo's evo_ape / evo_rpe, the
// absolute trajectory error with no alignment and the relative pose error
// over a travelled distance, as evo (github.com/MichaelGrupp/evo) computes
// them. No I/O here: bench/map_bench.cpp runs and prints, tests/ checks this.

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

namespace wpca::bench {

// evo's statistics of an error vector: max, mean, median, min, rmse, sse
// (sum of squares), std (population, numpy's np.std). All 0 with count 0.
struct Stats {
  std::size_t count = 0;
  double max = 0, mean = 0, median = 0, min = 0, rmse = 0, sse = 0, std = 0;
};
[[nodiscard]] Stats statistics(std::vector<double> values);

// Errors at matching indices of two equally long trajectories (est[i] and
// ref[i] are the same instant): both in one frame, nothing aligned.
using Trajectory = std::vector<Eigen::Isometry3d>;

// APE, translation part (evo_ape -r trans_part, no --align): |t_est - t_ref| (m).
[[nodiscard]] std::vector<double> ape_translation(const Trajectory& est, const Trajectory& ref);
// Tables 5.1/5.3's location error: the distance on the floor, |xy_est - xy_ref| (m).
[[nodiscard]] std::vector<double> location_errors(const Trajectory& est, const Trajectory& ref);
// Tables 5.2/5.4's angular error: the angle of R_ref^T R_est (degrees); for
// a robot on the floor, |yaw_est - yaw_ref| wrapped to [0, 180].
[[nodiscard]] std::vector<double> angular_errors_deg(const Trajectory& est, const Trajectory& ref);

// evo's pose pairs delta metres of travel apart (filters.filter_pairs_by_path,
// all_pairs = false, the default of evo_rpe --delta_unit m): walk `ref`
// summing the distance between consecutive positions; each index where the
// sum reaches `delta_m` is kept and the sum restarts; the pairs are
// consecutive kept indices.
[[nodiscard]] std::vector<std::pair<std::size_t, std::size_t>> pairs_by_path(const Trajectory& ref, double delta_m);

// RPE over the pairs (evo_rpe): E_ij = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j), Q the
// reference, P the estimate; its translation's norm (m) and rotation angle (deg).
struct RelativeErrors {
  std::vector<double> translation_m, rotation_deg;
};
[[nodiscard]] RelativeErrors rpe(const Trajectory& est, const Trajectory& ref, double delta_m);

// A stats block as evo prints it: a title line, a note line, a blank line,
// then "       max\t0.012345" and so on (max mean median min rmse sse std).
[[nodiscard]] std::string evo_block(const std::string& title, const std::string& note, const Stats& s);

}  // namespace wpca::bench
