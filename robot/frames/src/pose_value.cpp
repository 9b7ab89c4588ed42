#include "wpca/robot/pose_value.hpp"

#include <fmt/format.h>

#include "wpca/wplang/compiler.hpp"
#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::robot {

Expected<Eigen::Isometry3d> evaluate_pose(const lang::Value& v, const lang::Program& program) {
  using K = lang::Value::Kind;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  switch (v.kind) {
    case K::Chain:
      for (const auto& step : v.items) {
        auto next = evaluate_pose(step, program);
        if (!next) return next;
        pose = *next * pose;  // "a then b": b after a
      }
      return pose;
    case K::Name: {
      if (v.text == "identity") return pose;
      const auto dot = v.text.find('.'), last = v.text.rfind('.');
      if (dot == std::string::npos || dot == last) return Error{fmt::format("'{}' is not a pose (identity, a transform, or robot.component.property)", v.text), v.range};
      const std::string robot = v.text.substr(0, dot), component = v.text.substr(dot + 1, last - dot - 1), property = v.text.substr(last + 1);
      for (const auto& d : program.decls)
        if (const auto* r = std::get_if<lang::RobotDecl>(&d.body); r && d.name == robot)
          for (const auto& c : r->components)
            if (c.name == component)
              if (const lang::Property* p = c.find(property)) return evaluate_pose(p->value, program);
      return Error{fmt::format("'{}' names no property of a robot in this file", v.text), v.range};
    }
    case K::Call: {
      const lang::Unit unit = lang::collective_unit(v);
      std::vector<double> args;
      for (const auto& a : v.items) {
        auto x = lang::number_si(a, unit);
        if (!x) return Error{fmt::format("'{}': arguments must be numbers", lang::print(v)), v.range};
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
        return pose;
      }
      return Error{fmt::format("'{}' is not a pose: use rot_x/rot_y/rot_z(angle), translate(x, y, z) or matrix(16 numbers)", lang::print(v)), v.range};
    }
    default: return Error{fmt::format("'{}' is not a pose", lang::print(v)), v.range};
  }
}

Expected<Eigen::Isometry3d> load_camera_pose(const std::string& path, const std::string& belief) {
  auto program = lang::load_program(path);
  if (!program) return program.error();
  for (const auto& d : program->decls)
    if (const auto* b = std::get_if<lang::BeliefDecl>(&d.body); b && d.name == belief) {
      if (b->type != "POSE") return Error{fmt::format("{}: belief '{}' is a {}, not a POSE", path, belief, b->type)};
      return evaluate_pose(b->value, *program);
    }
  return Error{fmt::format("{}: no belief named '{}'", path, belief)};
}

}  // namespace wpca::robot
