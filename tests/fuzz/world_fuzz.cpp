// libFuzzer target for world files through the simulator: parse, then
// World::from_program on the unchecked program (it is public) and, when the
// checker passes, on the checked one; a world that builds is ray cast by a
// tiny Kinect (16x12) and driven into with the Table 3.1 motion model.
#include <cstdint>
#include <string>

#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"
#include "wpca/wplang/frontend.hpp"
#include "wpca/wplang/sema.hpp"
#include "wpca/wplang/skills.hpp"

namespace {
const wpca::lang::SkillManifest& skills() {
  static const wpca::lang::SkillManifest manifest = [] {
    auto m = wpca::lang::SkillManifest::load_default();
    return m ? *m : wpca::lang::SkillManifest{};
  }();
  return manifest;
}

void exercise(const wpca::robot::sim::World& world) {
  using namespace wpca::robot;
  CameraIntrinsics camera;
  camera.width = 16, camera.height = 12;
  camera.fx = camera.fy = 11.0, camera.cx = 8.0, camera.cy = 6.0;
  const sim::KinectSimulator kinect(world, camera);
  const sim::Pose2 start{1.0, 1.0, 0.3};
  (void)kinect.render(start.isometry(), 7);
  sim::DifferentialDrive drive(&world, start, 7);
  drive.translate(0.5);
  drive.rotate(-135);
  drive.translate(-0.25);
  (void)drive.tum_trajectory();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace wpca;
  const lang::SourceFile file{"fuzz.wp", std::string(reinterpret_cast<const char*>(data), size)};
  lang::DiagnosticSink sink;
  auto program = lang::parse_program(file, sink);
  if (!program || sink.has_errors()) return 0;
  if (auto unchecked = robot::sim::World::from_program(*program)) exercise(*unchecked);
  lang::check_program(*program, skills(), sink);
  if (sink.has_errors()) return 0;
  if (auto world = robot::sim::World::from_program(*program)) exercise(*world);
  return 0;
}
