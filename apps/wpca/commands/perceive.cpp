// `wpca perceive PATH`: the WPs found in each frame of a recording or a depth
// file a user already has (issue 9 §1): WPCA, TUM RGB-D, a plain depth folder
// (+ pose.txt), PCD, NYU PGM, SUN PNG, with the camera from a file or flags.
//   wpca perceive tum_fr1_xyz --first 0 --count 3 --stride 2
//   wpca perceive iclnuim --intrinsics 481.2,-480,319.5,239.5 --depth-scale 0.0002
//   wpca perceive cape/depth_0.png --camera cape/calib_params.xml --depth-scale 0.001
// Exit status: 0 ok, 1 bad camera or recording (one line naming file and field), 2 usage.

#include <cstddef>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>
#include <string>

#include <fmt/format.h>

#include "draw.hpp"
#include "options.hpp"
#include "percept_json.hpp"
#include "registry.hpp"
#include "wpca/perception/gravity.hpp"
#include "wpca/perception/labels.hpp"
#include "wpca/perception/perception.hpp"
#include "wpca/robot/camera_file.hpp"
#include "wpca/robot/reader.hpp"

namespace wpca::app {

namespace {

// Every value `wpca perceive` takes on its command line.
struct PerceiveOptions {
  std::string path;                   // folder or file
  std::string segmenter = "organized";  // organized | ransac
  std::string subsample = "grid";       // grid | thesis | full
  std::string png_dir;                // empty: no pictures
  std::string camera_file;            // --camera .yaml/.yml/.xml/.wp
  std::string robot_file;             // --robot .wp: the depth sensor's mount
  std::string intrinsics;             // --intrinsics fx,fy,cx,cy
  std::string size;                   // --size WxH
  std::string distortion;             // --distortion k1,k2,p1,p2,k3
  std::optional<double> depth_scale_m_per_unit;  // --depth-scale
  std::string range;                  // --range MIN,MAX (metres)
  std::string mount;                  // --mount "WP pose text"
  std::string depth_format = "auto";  // auto | png | sun | nyu
  bool no_register = false;           // --no-register: keep a raw IR frame in the IR camera
  std::size_t first = 0;
  std::size_t count = std::numeric_limits<std::size_t>::max();
  std::size_t stride = 1;
  bool json = false;                  // --json: one JSON object per frame (JSON Lines) instead of text
  std::string gravity = "auto";       // auto | poses | accelerometer | mount | largest-plane
};

// A bad value: one line naming the flag or file and the field; exit 1.
int fail(const std::string& message) {
  std::cerr << "wpca perceive: " << message << "\n";
  return 1;
}

// ReadOptions from the flags; an Error is the one line to print.
Expected<robot::ReadOptions> read_options(const PerceiveOptions& o) {
  robot::ReadOptions options;
  options.range = {o.first, o.count, o.stride};
  options.register_to_rgb = !o.no_register;
  options.depth_scale_m_per_unit = o.depth_scale_m_per_unit;
  auto encoding = robot::parse_depth_encoding(o.depth_format);
  if (!encoding) return Error{ErrorCode::Invalid, fmt::format("--depth-format must be auto, png, sun or nyu, got \"{}\"", o.depth_format)};
  options.encoding = *encoding;
  std::optional<robot::CameraSetup> setup;
  if (!o.camera_file.empty()) {
    auto s = robot::load_camera_file(o.camera_file);
    if (!s) return s.error();
    setup = std::move(*s);
  }
  if (!o.robot_file.empty()) {
    // The mount only (the camera is --camera's, which may be the same .wp file).
    auto s = robot::load_camera_file(o.robot_file);
    if (!s) return s.error();
    if (!s->robot_T_camera) return Error{ErrorCode::Invalid, fmt::format("{}: the depth sensor has no mount (it must be a pose, e.g. mount: rot_x(-117.864 deg) then translate(0, 0.2032 m, 0.82 m);)", o.robot_file)};
    options.mount = s->robot_T_camera;
  }
  if (!o.intrinsics.empty()) {
    auto c = robot::parse_intrinsics(o.intrinsics);
    if (!c) return Error{c.error().code, "--intrinsics: " + c.error().message};
    // Plausible before any image is read (|fx| at most 100 x the largest image side); again with the images' size.
    if (auto k = robot::check_intrinsics(*c, "--intrinsics", "", true); !k) return k.error();
    if (!setup) {
      setup.emplace();
      setup->depth = *c;
      setup->source = "--intrinsics";
    } else {
      setup->depth.fx = c->fx, setup->depth.fy = c->fy, setup->depth.cx = c->cx, setup->depth.cy = c->cy;
      setup->source += " with --intrinsics";
    }
  }
  if ((!o.size.empty() || !o.distortion.empty()) && !setup)
    return Error{ErrorCode::Invalid, "--size and --distortion change a camera: give --intrinsics or --camera too"};
  if (!o.size.empty()) {
    auto s = robot::parse_size(o.size);
    if (!s) return Error{s.error().code, "--size: " + s.error().message};
    setup->depth.width = s->first, setup->depth.height = s->second;
  }
  if (!o.distortion.empty()) {
    auto d = robot::parse_distortion(o.distortion);
    if (!d) return Error{d.error().code, "--distortion: " + d.error().message};
    setup->depth.k1 = (*d)[0], setup->depth.k2 = (*d)[1], setup->depth.p1 = (*d)[2], setup->depth.p2 = (*d)[3], setup->depth.k3 = (*d)[4];
  }
  if (!o.range.empty()) {
    auto r = robot::parse_range(o.range);
    if (!r) return Error{r.error().code, "--range: " + r.error().message};
    options.range_m = *r;
  }
  if (!o.mount.empty() && !o.robot_file.empty()) return Error{ErrorCode::Invalid, "--mount and --robot both give the mount: pass one"};
  if (!o.mount.empty()) {
    auto m = robot::parse_mount(o.mount);
    if (!m) return Error{m.error().code, "--mount: " + m.error().message};
    options.mount = *m;
  }
  options.camera = std::move(setup);
  return options;
}

void configure_perceive(CLI::App* perceive, PerceiveOptions& o) {
  perceive->add_option("path", o.path, "recording folder (frames.json, TUM depth.txt, or depth images + pose.txt) or one file (.pcd, .pgm, .png, .tiff)")
      ->required()
      ->check(CLI::ExistingPath);
  perceive->add_option("--segmenter", o.segmenter, app::segmenter_help())
      ->check(app::segmenter_validator())
      ->capture_default_str();
  perceive->add_option("--subsample", o.subsample,
                       "points RANSAC sees: grid (every 3rd pixel in u and v, 1/9), thesis (every 3rd point, 1/3, as §3.7.1), full")
      ->check(CLI::IsMember({"grid", "thesis", "full"}))
      ->capture_default_str();
  perceive->add_option("--png", o.png_dir, "write one PNG per frame here: planes coloured, lines red, world frame axes");
  perceive->add_option("--camera", o.camera_file, "camera file: .yaml/.yml (ROS camera_info), .xml (OpenCV FileStorage, e.g. CAPE), .wp (a robot's depth sensor)");
  perceive->add_option("--robot", o.robot_file, "robot file (.wp): its depth sensor's mount (camera -> robot); --camera FILE.wp takes its camera too");
  perceive->add_option("--intrinsics", o.intrinsics, "fx,fy,cx,cy in pixels (negative fx or fy: a flipped axis, as ICL-NUIM's fy)");
  perceive->add_option("--size", o.size, "WIDTHxHEIGHT of the depth images (default: from the images)");
  perceive->add_option("--distortion", o.distortion, "k1,k2,p1,p2,k3 (OpenCV's model; default none)");
  perceive->add_option("--depth-scale", o.depth_scale_m_per_unit, "metres per depth unit: 0.001 for mm, 0.0002 for value/5000 (TUM, ICL-NUIM)")
      ->check(finite_range(0, 1000, true));
  perceive->add_option("--range", o.range, "MIN,MAX metres the camera is rated for (default: the camera's, else 0.4,8)");
  perceive->add_option("--mount", o.mount, "camera->robot pose as robot files write it, e.g. \"rot_x(-117.864 deg) then translate(0, 0.2032 m, 0.82 m)\"");
  perceive->add_option("--depth-format", o.depth_format, "auto, png (16-bit units x --depth-scale), sun (SUN RGB-D bit rotation, mm), nyu (NYU raw disparity PGM)")
      ->check(CLI::IsMember({"auto", "png", "sun", "nyu"}))
      ->capture_default_str();
  perceive->add_flag("--no-register", o.no_register, "keep a raw IR depth frame in the IR camera (do not register it into the RGB camera)");
  perceive->add_option("--first", o.first, "first frame (0-based)")->check(count_range(0, 100000000))->capture_default_str();
  perceive->add_option("--count", o.count, "at most this many frames (default: all)")->check(count_range(1, 100000000));
  perceive->add_option("--stride", o.stride, "every Nth frame")->check(count_range(1, 100000000))->capture_default_str();
  perceive->add_flag("--json", o.json,
                     "one JSON object per frame on stdout (JSON Lines): every primitive in the camera, robot and (with poses) world frame, "
                     "with labels (docs/perception-output.md)");
  perceive->add_option("--gravity", o.gravity,
                       "where down comes from: auto (ground-truth poses, else the accelerometer, else the mount), poses, accelerometer, mount, "
                       "or largest-plane (the largest plane is the floor)")
      ->check(CLI::IsMember({"auto", "poses", "accelerometer", "mount", "largest-plane"}))
      ->capture_default_str();
}

int run_perceive(const PerceiveOptions& o) {
  auto options = read_options(o);
  if (!options) return fail(options.error().message);
  auto reader = robot::RecordingReader::open(o.path, *options);
  if (!reader) return fail(reader.error().message);
  // Every default assumed, once, before the frames.
  for (const auto& note : reader->notes()) std::cerr << "wpca perceive: " << note << "\n";
  std::cerr << "wpca perceive: " << reader->describe() << "\n";

  perception::PerceptionConfig config;
  config.segmenter = o.segmenter;
  if (o.subsample == "thesis") config.ransac = perception::thesis_ransac();  // §3.7.1: every 3rd point, 1/3
  if (o.subsample == "full") config.ransac.subsample = 1;
  if (!o.png_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.png_dir, ec);
    if (ec) return fail(fmt::format("--png {}: cannot create the folder: {}", o.png_dir, ec.message()));
  }
  // Which source gives down (docs/perception-output.md): --gravity picks one; auto takes the best there is.
  perception::GravityChoice choice;
  choice.use_poses = o.gravity == "auto" || o.gravity == "poses";
  choice.use_accelerometer = o.gravity == "auto" || o.gravity == "accelerometer";
  choice.largest_plane_is_floor = o.gravity == "largest-plane";
  std::string last_gravity;
  while (true) {
    const std::size_t i = reader->next_index();
    auto frame = reader->next();
    if (!frame) return fail(frame.error().message);
    if (!*frame) break;
    const robot::DepthFrame& f = **frame;
    perception::Gravity gravity = perception::resolve_gravity(f, choice);
    if (o.gravity == "poses" && gravity.source != perception::GravitySource::Poses)
      return fail(fmt::format("--gravity poses: frame {} has no ground-truth pose", i));
    if (o.gravity == "accelerometer" && gravity.source != perception::GravitySource::Accelerometer)
      return fail(fmt::format("--gravity accelerometer: frame {} has no accelerometer reading", i));
    const auto set = perception::perceive(f, config, gravity);
    // Say where down came from whenever that changes (once for most recordings).
    if (gravity.describe() != last_gravity) std::cerr << "wpca perceive: frame " << i << ": " << (last_gravity = gravity.describe()) << "\n";
    const auto labels = perception::label_planes(set, gravity.down_robot, f.robot_T_camera.translation());
    if (o.json) {
      std::cout << percept_json(i, f, set, labels, gravity).dump() << "\n";
    } else {
      std::cout << fmt::format("frame {} (t = {:.3f} s, {} valid pixels): {} planes, {} cylinders, {} lines, {} points{}\n", i, f.timestamp_s,
                               f.valid_pixels(), set.planes.size(), set.cylinders.size(), set.lines.size(), set.points.size(),
                               set.world_frame ? ", world frame found" : "");
      std::cout << perception::describe(set);
      for (std::size_t p = 0; p < labels.size(); ++p)
        std::cout << fmt::format("  plane {}: {}, {}\n", p, perception::surface_label_name(labels[p].label), perception::orientation_name(labels[p].orientation));
    }
    if (!o.png_dir.empty()) {
      const std::string path = fmt::format("{}/frame_{:06d}.png", o.png_dir, i);
      if (!draw_wp_set(f, set, path)) std::cerr << "wpca perceive: cannot write " << path << "\n";
    }
  }
  return 0;
}

class PerceiveCommand final : public Command {
 public:
  std::string name() const override { return "perceive"; }
  std::string summary() const override {
    return "print the WPs found in each frame of a recording or depth file (WPCA, TUM RGB-D, a depth folder, PCD, NYU, SUN)";
  }
  void configure(CLI::App& cmd) override { configure_perceive(&cmd, o_); }
  int run(const AppOptions&) override { return run_perceive(o_); }

 private:
  PerceiveOptions o_;
};

}  // namespace

std::unique_ptr<Command> make_perceive_command() { return std::make_unique<PerceiveCommand>(); }

}  // namespace wpca::app
