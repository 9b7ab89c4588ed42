#include "wpca/robot/pose_value.hpp"

#include <cmath>

#include <fmt/format.h>

#include "wpca/wplang/compiler.hpp"
#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::robot {

namespace {

// References followed and chains nested at most this deep: far beyond any
// real robot file, well inside the stack (a fuzzed file cannot recurse without end).
constexpr std::size_t kMaxPoseDepth = 64;

struct PoseEvaluator {
  const lang::Program& program;
  std::vector<std::string> references;  // the robot.component.property names being evaluated, outermost first
  std::size_t depth = 0;

  std::string chain(const std::string& last) const {
    std::string out;
    for (const auto& r : references) out += r + " -> ";
    return out + last;
  }

  Expected<Eigen::Isometry3d> evaluate(const lang::Value& v) {
    if (depth >= kMaxPoseDepth)
      return Error{ErrorCode::Invalid, fmt::format("pose nested or referenced more than {} deep: {}", kMaxPoseDepth, chain("...")), lang::to_location(v.range)};
    ++depth;
    auto result = evaluate_here(v);
    --depth;
    return result;
  }

  Expected<Eigen::Isometry3d> evaluate_here(const lang::Value& v) {
    using K = lang::Value::Kind;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    switch (v.kind) {
      case K::Chain:
        for (const auto& step : v.items) {
          auto next = evaluate(step);
          if (!next) return next;
          pose = *next * pose;  // "a then b": b after a
        }
        return pose;
      case K::Name: return reference(v);
      case K::Call: return call(v);
      default: return Error{ErrorCode::Invalid, fmt::format("'{}' is not a pose", lang::print(v)), lang::to_location(v.range)};
    }
  }

  Expected<Eigen::Isometry3d> reference(const lang::Value& v) {
    if (v.text == "identity") return Eigen::Isometry3d::Identity();
    const auto dot = v.text.find('.'), last = v.text.rfind('.');
    if (dot == std::string::npos || dot == last)
      return Error{ErrorCode::Invalid, fmt::format("'{}' is not a pose (identity, a transform, or robot.component.property)", v.text), lang::to_location(v.range)};
    for (const auto& r : references)
      if (r == v.text) return Error{ErrorCode::Invalid, fmt::format("pose reference cycle: {}", chain(v.text)), lang::to_location(v.range)};
    const std::string robot = v.text.substr(0, dot), component = v.text.substr(dot + 1, last - dot - 1), property = v.text.substr(last + 1);
    for (const auto& d : program.decls)
      if (const auto* r = std::get_if<lang::RobotDecl>(&d.body); r && d.name == robot)
        for (const auto& c : r->components)
          if (c.name == component)
            if (const lang::Property* p = c.find(property)) {
              references.push_back(v.text);
              auto result = evaluate(p->value);
              references.pop_back();
              return result;
            }
    return Error{ErrorCode::Invalid, fmt::format("'{}' names no property of a robot in this file", v.text), lang::to_location(v.range)};
  }

  Expected<Eigen::Isometry3d> call(const lang::Value& v) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    const lang::Unit unit = lang::collective_unit(v);
    std::vector<double> args;
    for (const auto& a : v.items) {
      auto x = lang::number_si(a, unit);
      if (!x) return Error{ErrorCode::Invalid, fmt::format("'{}': arguments must be numbers", lang::print(v)), lang::to_location(v.range)};
      if (!std::isfinite(*x)) return Error{ErrorCode::Invalid, fmt::format("'{}': arguments must be finite numbers, got {}", lang::print(v), lang::print(a)), lang::to_location(a.range)};
      args.push_back(*x);
    }
    const std::string& f = v.text;
    if ((f == "rot_x" || f == "rot_y" || f == "rot_z") && args.size() == 1) {
      const Eigen::Vector3d axis = f == "rot_x" ? Eigen::Vector3d::UnitX() : f == "rot_y" ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
      pose.linear() = Eigen::AngleAxisd(args[0], axis).toRotationMatrix();
      return pose;
    }
    if (f == "translate" && args.size() == 3) {
      pose.translation() = Eigen::Vector3d(args[0], args[1], args[2]);
      return pose;
    }
    if (f == "matrix" && args.size() == 16) {
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) pose.matrix()(r, c) = args[static_cast<std::size_t>(r * 4 + c)];
      // A pose is rigid: orthonormal rotation with determinant +1 and last row (0, 0, 0, 1). The
      // tolerance admits matrices typed to 4 decimals, as §3.4 prints the camera→robot rotation.
      const Eigen::Matrix3d rotation = pose.linear();
      const bool rigid = pose.matrix().row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1), 1e-9) &&
                         (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-3 &&
                         rotation.determinant() > 0;
      if (!rigid) return Error{ErrorCode::Invalid, fmt::format("'{}' is not a rigid transform (rotation must be orthonormal, last row 0, 0, 0, 1)", lang::print(v)), lang::to_location(v.range)};
      return pose;
    }
    return Error{ErrorCode::Invalid, fmt::format("'{}' is not a pose: use rot_x/rot_y/rot_z(angle), translate(x, y, z) or matrix(16 numbers)", lang::print(v)), lang::to_location(v.range)};
  }
};

}  // namespace

Expected<Eigen::Isometry3d> evaluate_pose(const lang::Value& v, const lang::Program& program) {
  PoseEvaluator evaluator{program, {}, 0};
  return evaluator.evaluate(v);
}

Expected<Eigen::Isometry3d> load_camera_pose(const std::string& path, const std::string& belief) {
  auto program = lang::load_program(path);
  if (!program) return program.error();
  for (const auto& d : program->decls)
    if (const auto* b = std::get_if<lang::BeliefDecl>(&d.body); b && d.name == belief) {
      if (b->type != "POSE") return Error{ErrorCode::Invalid, fmt::format("{}: belief '{}' is a {}, not a POSE", path, belief, b->type)};
      auto pose = evaluate_pose(b->value, *program);
      if (!pose) {
        // The program's text is gone (load_program): name the file and the line, not a caret.
        const auto& at = pose.error().where;
        if (!at || at->line <= 0) return Error{pose.error().code, fmt::format("{}: belief '{}': {}", path, belief, pose.error().message)};
        return Error{pose.error().code, fmt::format("{}:{}:{}: belief '{}': {}", path, at->line, at->column, belief, pose.error().message)};
      }
      return pose;
    }
  return Error{ErrorCode::NotFound, fmt::format("{}: no belief named '{}'", path, belief)};
}

}  // namespace wpca::robot
