// Adopting a peer's belief set (thesis §5.5 multirobot knowledge sharing;
// issue 10 §2): validation of foreign beliefs, the transform into this
// robot's world frame (§5.5.2: "once this transform is determined, it can be
// applied to the first dataset ... to align the WP datasets"), and belief
// revision of the carried-over WPs (§3.6.4, Algorithm 4).

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "store_impl.hpp"

namespace wpca::beliefs {

namespace {

Error bad(BeliefId id, const std::string& what) { return Error{ErrorCode::Invalid, fmt::format("belief {}: {}", id, what)}; }

bool innate_kind(BeliefType t) {
  return t == BeliefType::Pose || t == BeliefType::Vector || t == BeliefType::Action || t == BeliefType::Fact || t == BeliefType::Image2;
}
bool combined_kind(BeliefType t) { return t == BeliefType::PlanePair || t == BeliefType::Corner || t == BeliefType::Cube; }

std::optional<Error> unit(BeliefId id, const Eigen::Vector3d& v, std::size_t at, const char* what) {
  if (std::abs(1.0 - v.norm()) > 1e-3)
    return bad(id, fmt::format("value[{}..{}] ({}) is not unit length (|v| = {:g})", at, at + 2, what, v.norm()));
  return std::nullopt;
}

std::optional<Error> corner_kind(BeliefId id, double k) {
  if (k != 0.0 && k != 1.0 && k != 2.0) return bad(id, fmt::format("value[3] = {:g} is not a corner kind (0 unknown, 1 concave, 2 convex)", k));
  return std::nullopt;
}

}  // namespace

Status check_foreign(const Belief& b) {
  const BeliefId id = b.id;
  if (id == 0) return bad(0, "id is 0 (belief ids start at 1)");
  const auto type = static_cast<int>(b.type);
  if (type < 0 || type >= kBeliefTypeCount) return bad(id, fmt::format("type {} is not a belief type (0..{})", type, kBeliefTypeCount - 1));
  const char* tn = type_name(b.type);
  // The peer's numbers as they came (the flat layout): checked here, read
  // typed once they pass. Sequence bounds first: nothing below walks an oversized sequence.
  const std::vector<double>& value = b.flat_value();
  const std::vector<double>& uncertainty = b.flat_sigma();
  if (value.size() > kMaxValues) return bad(id, fmt::format("value has {} numbers, more than {}", value.size(), kMaxValues));
  if (uncertainty.size() > kMaxUncertainties)
    return bad(id, fmt::format("uncertainty has {} numbers, more than {}", uncertainty.size(), kMaxUncertainties));
  if (b.children.size() > kMaxChildren) return bad(id, fmt::format("children has {} ids, more than {}", b.children.size(), kMaxChildren));
  if (b.wp.size() > kMaxWpChars) return bad(id, fmt::format("wp has {} characters, more than {}", b.wp.size(), kMaxWpChars));
  if (b.name.size() > kMaxNameChars) return bad(id, fmt::format("name has {} characters, more than {}", b.name.size(), kMaxNameChars));
  if (b.source_robot.size() > kMaxNameChars)
    return bad(id, fmt::format("source_robot has {} characters, more than {}", b.source_robot.size(), kMaxNameChars));
  if (b.image.size() > kMaxImageBytes) return bad(id, fmt::format("image has {} bytes, more than {} (6 MiB)", b.image.size(), kMaxImageBytes));
  if (static_cast<int>(b.frame) > 1) return bad(id, fmt::format("frame {} is neither robot (0) nor world (1)", static_cast<int>(b.frame)));

  // Belief 11 keeps the camera that took it (sharing/matching.hpp): check_flat allows its 22.
  if (auto e = check_flat(b.type, value)) return bad(id, *e);

  // Uncertainties: >= 0; inf ("unknown", Appendix A) only on the innate
  // kinds; the pose covariance (9, Algorithm 9) may have negative off-diagonal terms.
  const bool covariance = b.type == BeliefType::Pose && uncertainty.size() == 9;
  for (std::size_t i = 0; i < uncertainty.size(); ++i) {
    const double u = uncertainty[i];
    if (std::isnan(u)) return bad(id, fmt::format("uncertainty[{}] is NaN", i));
    if (std::isinf(u) && !innate_kind(b.type)) return bad(id, fmt::format("uncertainty[{}] is not finite ({}); a {} needs a number", i, u, tn));
    const bool diagonal = !covariance || i % 4 == 0;
    if (u < 0 && diagonal) return bad(id, fmt::format("uncertainty[{}] is negative ({:g})", i, u));
  }

  switch (b.type) {
    case BeliefType::Plane: {
      const PlaneValue v = b.as<PlaneValue>();
      if (auto e = unit(id, v.normal, 0, "the plane's normal")) return *e;
      if (v.area_m2 < 0) return bad(id, fmt::format("value[7] (the plane's area) is negative ({:g})", v.area_m2));
      break;
    }
    case BeliefType::Line:
      if (auto e = unit(id, b.as<LineValue>().direction, 3, "the line's direction")) return *e;
      break;
    case BeliefType::Point:
      if (auto e = corner_kind(id, b.as<PointValue>().kind)) return *e;
      break;
    case BeliefType::Corner:
      if (auto e = corner_kind(id, b.as<CornerValue>().kind)) return *e;
      break;
    case BeliefType::Cylinder: {
      const CylinderValue v = b.as<CylinderValue>();
      if (auto e = unit(id, v.axis, 3, "the cylinder's axis")) return *e;
      const double r = v.radius_m, max_r = RevisionConfig{}.max_cylinder_radius_m;
      if (!(r > 0 && r < max_r)) return bad(id, fmt::format("value[6] (the cylinder's radius_m) = {:g} is not a radius (0 < r < {:g} m)", r, max_r));
      if (v.length_m < 0) return bad(id, fmt::format("value[7] (the cylinder's length_m) is negative ({:g})", v.length_m));
      if (v.support < 0) return bad(id, fmt::format("value[8] (the cylinder's support) is negative ({:g})", v.support));
      break;
    }
    case BeliefType::Image2: {
      const Image2Value im = b.as<Image2Value>();
      const double w = im.width, h = im.height;
      if (w < 0 || h < 0 || w != std::floor(w) || h != std::floor(h) || w > 65535 || h > 65535)
        return bad(id, fmt::format("value ({:g} x {:g}) is not an image size (whole numbers 0..65535)", w, h));
      const auto need = static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3;
      if (need > kMaxImageBytes) return bad(id, fmt::format("image: {:g} x {:g} RGB is {} bytes, more than {} (6 MiB)", w, h, need, kMaxImageBytes));
      if (b.image.size() != need) return bad(id, fmt::format("image has {} bytes; {:g} x {:g} RGB needs {}", b.image.size(), w, h, need));
      break;
    }
    default: break;
  }
  if (b.type != BeliefType::Image2 && !b.image.empty()) return bad(id, fmt::format("image: a {} carries no image ({} bytes)", tn, b.image.size()));

  const std::string want_sig = type_signature(b.type);
  if (!b.wp.empty() || !want_sig.empty()) {
    auto sig = wp_signature(b.wp);
    if (!sig) return Error{ErrorCode::Parse, fmt::format("belief {}: wp '{}' does not parse: {}", id, b.wp, sig.error().message)};
    if (*sig != want_sig)
      return bad(id, fmt::format("wp '{}' has the structure '{}'; a {} is '{}'", b.wp, *sig, tn, want_sig.empty() ? "(no WP)" : want_sig));
  }

  const Provenance& p = b.provenance;
  if (!p.transform.empty() && p.transform.size() != 16)
    return bad(id, fmt::format("provenance.transform has {} numbers; it is empty or 16 (4x4 row-major)", p.transform.size()));
  for (std::size_t i = 0; i < p.transform.size(); ++i)
    if (!std::isfinite(p.transform[i])) return bad(id, fmt::format("provenance.transform[{}] is not finite ({})", i, p.transform[i]));
  if (!std::isfinite(p.transform_sigma_m) || p.transform_sigma_m < 0)
    return bad(id, fmt::format("provenance.transform_sigma_m is not a finite number >= 0 ({})", p.transform_sigma_m));
  if (!std::isfinite(p.transform_sigma_rad) || p.transform_sigma_rad < 0)
    return bad(id, fmt::format("provenance.transform_sigma_rad is not a finite number >= 0 ({})", p.transform_sigma_rad));
  return std::monostate{};
}

namespace {

Error invalid(std::string message) { return Error{ErrorCode::Invalid, std::move(message)}; }

Status check_adoption(const Adoption& how, const std::string& own_robot) {
  if (how.source_robot.empty()) return invalid("adopt: the source robot is empty");
  if (how.source_robot.size() > kMaxNameChars)
    return invalid(fmt::format("adopt: the source robot has {} characters, more than {}", how.source_robot.size(), kMaxNameChars));
  if (how.source_robot == own_robot)
    return invalid(fmt::format("adopt: the source robot '{}' is this store's own robot (a store does not adopt its own beliefs)", own_robot));
  const Eigen::Matrix4d& m = how.own_world_T_source_world.matrix();
  if (!m.allFinite()) return invalid("adopt: own_world_T_source_world is not finite");
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || r.determinant() < 0)
    return invalid("adopt: own_world_T_source_world is not a rigid transform (its rotation is not orthonormal and right-handed)");
  if (!m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1), 1e-12))
    return invalid("adopt: own_world_T_source_world is not a rigid transform (last row is not 0, 0, 0, 1)");
  if (!std::isfinite(how.transform_sigma_m) || how.transform_sigma_m < 0)
    return invalid(fmt::format("adopt: transform_sigma_m is not a finite number >= 0 ({})", how.transform_sigma_m));
  if (!std::isfinite(how.transform_sigma_rad) || how.transform_sigma_rad < 0)
    return invalid(fmt::format("adopt: transform_sigma_rad is not a finite number >= 0 ({})", how.transform_sigma_rad));
  return std::monostate{};
}

// A position's sigma after the transform: variances add; a rotation error
// δθ moves a point at distance r from the peer's origin by r·δθ (§5.5.2:
// the transform is found from a shift angle and one plane pair's translation).
double carried_sigma(double sigma, const Eigen::Vector3d& in_source, const Adoption& how) {
  const double lever = in_source.norm() * how.transform_sigma_rad;
  return std::sqrt(sigma * sigma + how.transform_sigma_m * how.transform_sigma_m + lever * lever);
}

}  // namespace

Expected<AdoptReport> BeliefStore::adopt(const std::vector<Belief>& foreign, const Adoption& how) {
  const Impl& s = *impl_;
  // 1. Validate everything before anything changes.
  if (auto ok = check_adoption(how, s.robot_id); !ok) return ok.error();
  if (foreign.size() > how.max_beliefs)
    return invalid(fmt::format("adopt from '{}': {} beliefs, more than max_beliefs ({})", how.source_robot, foreign.size(), how.max_beliefs));
  std::set<BeliefId> ids;
  for (std::size_t i = 0; i < foreign.size(); ++i) {
    const Belief& b = foreign[i];
    if (auto ok = check_foreign(b); !ok) {
      Error e = ok.error();
      e.message = fmt::format("adopt from '{}': set[{}]: {}", how.source_robot, i, e.message);
      return e;
    }
    if (!ids.insert(b.id).second)
      return invalid(fmt::format("adopt from '{}': set[{}]: belief {}: the id appears twice in the set", how.source_robot, i, b.id));
  }
  if (!s.state.world_frame_known)
    return invalid(fmt::format("adopt from '{}': this store has no world frame yet (§3.2.3): the peer's world-frame beliefs have nowhere to go",
                               how.source_robot));

  // 2. Revise into a copy; it replaces the store only when all is done
  // (all or nothing, whatever happens below).
  Impl work = s;
  work.changes.clear();
  AdoptReport report;
  report.source_robot = how.source_robot;
  report.received = foreign.size();
  const Eigen::Isometry3d& T = how.own_world_T_source_world;
  const std::vector<double> transform = pose_value(T);
  const std::uint64_t seq = work.state.last_seq;  // adoption is no frame: it is dated by the last one
  std::set<BeliefId> changed_planes;
  auto skip = [&](const Belief& b, std::string why) { report.skipped.push_back({b.id, std::move(why)}); };
  auto ledger = [&](const Belief& b, BeliefId into) {
    AdoptedRecord r{how.source_robot, b.id, b.revision, into};
    work.adopted[{how.source_robot, b.id}] = r;
    report.adopted.push_back(std::move(r));
  };

  for (const Belief& b : foreign) {
    const auto known = work.adopted.find({how.source_robot, b.id});
    const bool seen = known != work.adopted.end() && known->second.source_revision >= b.revision;
    if (b.id == kWorldFrameImageId && b.type == BeliefType::Image2 && how.take_world_frame_image) {
      // §5.5.1: B acquires the world frame image of A.
      const Belief* own = work.named("world_frame_image", kWorldFrameImageId);
      if (seen) skip(b, fmt::format("already adopted at revision {} (into belief {})", known->second.source_revision, known->second.into));
      else if (b.image.empty()) skip(b, "the peer has no world frame image yet");
      else if (!own || own->type != BeliefType::Image2) skip(b, "this store has no IMAGE2 belief 11 (world_frame_image) to take it");
      else {
        Belief& m = work.modify_begin(own->id);
        m.set(b.as<Image2Value>());
        m.image = b.image;
        m.provenance = Provenance{b.id, b.revision, {}, 0.0, 0.0};
        work.modify_end(m.id, Change::Kind::Updated);
        ++report.updated;
        ledger(b, m.id);
      }
      continue;
    }
    if (b.id <= kInnateCount || innate_kind(b.type)) {
      skip(b, fmt::format("innate {} of the peer: this robot keeps its own (§3.6.5)", type_name(b.type)));
      continue;
    }
    if (combined_kind(b.type)) {
      skip(b, fmt::format("{} is a combined WP: re-derived here from the adopted planes (§3.2.5)", type_name(b.type)));
      continue;
    }
    if (b.type == BeliefType::WorldFrame) {
      skip(b, "the peer's world frame: the transform between the two world frames stands for it (§5.5)");
      continue;
    }
    if (b.frame != Frame::World) {
      skip(b, "robot-frame belief: only world-frame beliefs can be carried into another robot's world (§3.2.3)");
      continue;
    }
    if (b.source_robot == s.robot_id) {
      // The peer adopted it from this robot: taking it back would count one surface twice (issue 11 §3).
      skip(b, "this robot's own belief, relayed back by the peer");
      continue;
    }
    if (seen) {
      skip(b, fmt::format("already adopted at revision {} (into belief {})", known->second.source_revision, known->second.into));
      continue;
    }

    const BeliefId next_before = work.state.next_id;
    // The peer's estimate may hold this store's own evidence (issue 22 §2):
    // merged by covariance intersection, its count as the larger (store_impl.hpp).
    const std::vector<std::string> tokens = evidence_tokens(b);
    work.peer_evidence = BeliefStore::Impl::PeerEvidence{std::max<std::uint32_t>(1, b.observations), tokens};
    work.merged_changed = true;
    const double min_m = work.config.min_sigma_m, min_rad = work.config.min_sigma_rad;
    // The first sigma of each kind: offset_m, position_m, radial_m (belief_values.hpp).
    auto sigma0 = [&](double floor) { return std::max(b.sigma<PositionSigma>().position_m, floor); };
    BeliefId into = 0;
    switch (b.type) {
      case BeliefType::Plane: {
        // n' = R n, c' = T c, and n'·x = d' with d' = d + n'·t.
        const PlaneValue v = b.as<PlaneValue>();
        const Eigen::Vector3d n_src = v.normal, c_src = v.centroid;
        wp::Plane p;
        p.normal = (T.linear() * n_src).normalized();
        p.centroid = T * c_src;
        p.offset_m = v.offset_m + p.normal.dot(T.translation());
        p.area_m2 = v.area_m2;
        const double sigma_d = carried_sigma(std::max(b.sigma<PlaneSigma>().offset_m, min_m), c_src, how);
        const double sigma_n0 = std::max(b.sigma<PlaneSigma>().normal_rad, min_rad);
        const double sigma_n = std::sqrt(sigma_n0 * sigma_n0 + how.transform_sigma_rad * how.transform_sigma_rad);
        into = work.revise_plane(p, sigma_d, sigma_n, Frame::World, seq, how.source_robot);
        if (into >= next_before || work.merged_changed) changed_planes.insert(into);
        break;
      }
      case BeliefType::Line: {
        const LineValue v = b.as<LineValue>();
        const Eigen::Vector3d p_src = v.point;
        into = work.revise_line(T * p_src, (T.linear() * v.direction).normalized(), carried_sigma(sigma0(min_m), p_src, how), Frame::World, seq,
                                how.source_robot);
        break;
      }
      case BeliefType::Point: {
        const PointValue v = b.as<PointValue>();
        const Eigen::Vector3d p_src = v.position;
        into = work.revise_point(T * p_src, carried_sigma(sigma0(min_m), p_src, how), v.corner_kind(),
                                 Frame::World, seq, how.source_robot);
        break;
      }
      case BeliefType::Cylinder: {
        // The axis point moves with T, the axis turns with R; radius and length are kept.
        wp::Cylinder c = cylinder_of(b);
        const Eigen::Vector3d p_src = c.axis_point;
        c.axis_point = T * p_src;
        c.axis = (T.linear() * c.axis).normalized();
        const double sigma_rad0 = std::max(b.sigma<CylinderSigma>().axis_rad, min_rad);
        into = work.revise_cylinder(c, carried_sigma(std::max(b.sigma<CylinderSigma>().radial_m, min_m), p_src, how),
                                    std::sqrt(sigma_rad0 * sigma_rad0 + how.transform_sigma_rad * how.transform_sigma_rad), Frame::World, seq,
                                    how.source_robot);
        break;
      }
      default:
        work.peer_evidence.reset();
        skip(b, fmt::format("a {} is not carried over", type_name(b.type)));
        continue;
    }
    work.peer_evidence.reset();
    Belief& m = work.beliefs.at(into);  // provenance and counts are not indexed
    if (into >= next_before) {
      m.provenance = Provenance{b.id, b.revision, transform, how.transform_sigma_m, how.transform_sigma_rad};
      m.observations = std::max<std::uint32_t>(1, b.observations);
      m.contributors.clear();  // the evidence of the peer's belief, its origin included (issue 22 §2)
      const std::string own = origin_token(m);
      for (const auto& token : tokens)
        if (token != own) m.contributors.push_back(token);
      ++report.added;
    } else if (work.merged_changed) {
      ++report.merged;
    } else {
      // Recorded in the ledger all the same: this revision is adopted (into `into`).
      skip(b, fmt::format("agrees with belief {} already: no new evidence", into));
    }
    ledger(b, into);
  }

  work.combine(changed_planes, seq);
  report.changes = work.finish(seq, foreign.size());
  *impl_ = std::move(work);
  return report;
}

}  // namespace wpca::beliefs
