// Readers of user files survive any input: each bad field of a recording,
// a TUM folder, a world or a robot file gives an Error naming the file and
// the field, never an exception or a crash (ground issue, part 1 and 2).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "wpca/robot/pose_value.hpp"
#include "wpca/robot/recording.hpp"
#include "wpca/robot/sim/world.hpp"
#include "wpca/wplang/frontend.hpp"

namespace wpca::robot {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A fresh temporary folder per test, removed afterwards. Named by process and
// test so tests running in parallel (ctest -j) never share one.
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() / ("wpca_readers_" + name + "_" + std::to_string(::getpid()) + "_" +
                                           ::testing::UnitTest::GetInstance()->current_test_info()->name())) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Two 8x6 frames with depth, colour and poses, written by write_recording.
std::vector<DepthFrame> small_frames() {
  std::vector<DepthFrame> frames;
  for (int k = 0; k < 2; ++k) {
    DepthFrame f;
    f.camera.width = 8, f.camera.height = 6;
    f.camera.fx = f.camera.fy = 10, f.camera.cx = 4, f.camera.cy = 3;
    f.depth_m.assign(f.pixels(), 1.5f);
    f.depth_m[3] = NAN;
    f.rgb.assign(f.pixels() * 3, static_cast<std::uint8_t>(40 + k));
    f.timestamp_s = k / 30.0;
    f.robot_T_camera = kinect_mount();
    f.has_true_pose = true;
    f.world_T_robot.translation() = Eigen::Vector3d(1.0, 2.0, 0.0);
    frames.push_back(std::move(f));
  }
  return frames;
}

class RecordingReader : public ::testing::Test {
 protected:
  RecordingReader() : dir_("recording") {
    auto written = write_recording(dir_.path().string(), small_frames());
    EXPECT_TRUE(written) << written.error().message;
    doc_ = json::parse(slurp(index()));
  }
  [[nodiscard]] fs::path index() const { return dir_.path() / "frames.json"; }
  [[nodiscard]] std::string file() const { return index().string(); }
  // Rewrites frames.json after `edit` and reads the recording back.
  Expected<std::vector<DepthFrame>> read_edited(const std::function<void(json&)>& edit) {
    json doc = doc_;
    edit(doc);
    std::ofstream(index()) << doc.dump(1);
    return read_recording(dir_.path().string());
  }
  // The error message of reading after `edit`; fails the test if reading succeeds.
  std::string error_after(const std::function<void(json&)>& edit) {
    auto r = read_edited(edit);
    EXPECT_FALSE(r) << "the edited recording was read without error";
    return r ? std::string() : r.error().message;
  }
  TempDir dir_;
  json doc_;
};

TEST_F(RecordingReader, ValidRecordingReadsBack) {
  auto r = read_recording(dir_.path().string());
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->size(), 2u);
  EXPECT_TRUE(std::isnan((*r)[0].depth_m[3]));
  EXPECT_EQ((*r)[1].rgb.front(), 41);
  EXPECT_TRUE((*r)[0].has_true_pose);
}

// The ground issue's case: exit 134 from an uncaught nlohmann type_error before.
TEST_F(RecordingReader, StringTimestampNamesFileAndField) {
  EXPECT_EQ(error_after([](json& d) { d["frames"][1]["timestamp"] = "x"; }),
            file() + ": frames[1].timestamp must be a number, got \"x\"");
}

TEST_F(RecordingReader, NonFiniteNumbersAreRejected) {
  // JSON cannot spell NaN or inf; nlohmann refuses 1e999 rather than make it inf, and the
  // reader says so in one line (finite checks stay behind it for values from elsewhere).
  auto infinite = [&](const std::string& field, const std::string& raw) {
    std::string text = doc_.dump(1);
    const std::string key = "\"" + field + "\": ";
    const auto at = text.find(key);
    EXPECT_NE(at, std::string::npos) << field;
    const auto end = text.find_first_of(",\n", at + key.size());
    text.replace(at + key.size(), end - at - key.size(), raw);
    std::ofstream(index()) << text;
    auto r = read_recording(dir_.path().string());
    EXPECT_FALSE(r) << field;
    return r ? std::string() : r.error().message;
  };
  EXPECT_EQ(infinite("timestamp", "1e999"), file() + ": not a WPCA recording: invalid JSON (number overflow parsing '1e999')");
  EXPECT_EQ(infinite("fx", "-1e999"), file() + ": not a WPCA recording: invalid JSON (number overflow parsing '-1e999')");
  const std::string nan = infinite("cy", "NaN");
  EXPECT_EQ(nan.rfind(file() + ": not a WPCA recording: invalid JSON (parse error at line ", 0), 0u) << nan;
}

TEST_F(RecordingReader, FormatIsChecked) {
  EXPECT_EQ(error_after([](json& d) { d.erase("format"); }), file() + ": format is missing (it must be \"wpca-recording-1\")");
  EXPECT_EQ(error_after([](json& d) { d["format"] = "wpca-recording-2"; }),
            file() + ": format must be \"wpca-recording-1\" (the only recording format this wpca reads), got \"wpca-recording-2\"");
  EXPECT_EQ(error_after([](json& d) { d["format"] = 1; }),
            file() + ": format must be \"wpca-recording-1\" (the only recording format this wpca reads), got 1");
}

TEST_F(RecordingReader, DocumentShapeIsChecked) {
  EXPECT_EQ(error_after([](json& d) { d = json::array(); }),
            file() + ": the document must be an object with \"format\" and \"frames\", got an array of 0");
  EXPECT_EQ(error_after([](json& d) { d.erase("frames"); }), file() + ": frames is missing (it must be an array of frames)");
  EXPECT_EQ(error_after([](json& d) { d["frames"] = "all"; }), file() + ": frames must be an array of frames, got \"all\"");
  EXPECT_EQ(error_after([](json& d) { d["frames"][0] = 3; }), file() + ": frames[0] must be an object, got 3");
}

TEST_F(RecordingReader, CameraFieldsAreChecked) {
  EXPECT_EQ(error_after([](json& d) { d["frames"][0].erase("camera"); }),
            file() + ": frames[0].camera is missing (it must be an object with width, height, fx, fy, cx, cy (and optionally distortion, min_range_m, max_range_m))");
  EXPECT_EQ(error_after([](json& d) { d["frames"][0]["camera"]["width"] = "8"; }),
            file() + ": frames[0].camera.width must be an integer in [1, 8192], got \"8\"");
  EXPECT_EQ(error_after([](json& d) { d["frames"][0]["camera"]["height"] = 0; }),
            file() + ": frames[0].camera.height must be an integer in [1, 8192], got 0");
  EXPECT_EQ(error_after([](json& d) { d["frames"][0]["camera"]["width"] = 7.5; }),
            file() + ": frames[0].camera.width must be an integer in [1, 8192], got 7.5");
  EXPECT_EQ(error_after([](json& d) { d["frames"][0]["camera"]["width"] = 100000; }),
            file() + ": frames[0].camera.width must be an integer in [1, 8192], got 100000");
  EXPECT_EQ(error_after([](json& d) { d["frames"][1]["camera"]["fy"] = 0; }),
            file() + ": frames[1].camera.fy must be a nonzero number (negative is allowed), got 0");
  EXPECT_EQ(error_after([](json& d) { d["frames"][0]["camera"].erase("cx"); }),
            file() + ": frames[0].camera.cx is missing (it must be a number)");
  EXPECT_EQ(error_after([](json& d) { d["frames"][0]["camera"]["cy"] = nullptr; }),
            file() + ": frames[0].camera.cy must be a number, got null");
  EXPECT_EQ(error_after([](json& d) { d["frames"][0]["camera"]["distortion"] = {0, 0, 0, 0}; }),
            file() + ": frames[0].camera.distortion must be an array of 5 numbers (k1, k2, p1, p2, k3) or null, got an array of 4");
  EXPECT_EQ(error_after([](json& d) { d["frames"][0]["camera"]["distortion"][2] = "a"; }),
            file() + ": frames[0].camera.distortion[2] must be a number, got \"a\"");
  EXPECT_EQ(error_after([](json& d) { d["frames"][0]["camera"]["min_range_m"] = 5.0; }),
            file() + ": frames[0].camera.min_range_m and max_range_m must satisfy 0 <= min < max, got 5 and 4.5");
}

TEST_F(RecordingReader, NegativeFocalLengthAndNoDistortionAreAccepted) {
  // ICL-NUIM's camera has fy < 0 (y up); distortion is optional (default none).
  auto r = read_edited([](json& d) {
    d["frames"][0]["camera"]["fy"] = -10.0;
    d["frames"][0]["camera"].erase("distortion");
    d["frames"][1]["camera"]["distortion"] = nullptr;
  });
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_DOUBLE_EQ((*r)[0].camera.fy, -10.0);
  EXPECT_FALSE((*r)[0].camera.distorted());
  EXPECT_FALSE((*r)[1].camera.distorted());
}

TEST_F(RecordingReader, ImagePathsAreChecked) {
  EXPECT_EQ(error_after([](json& d) { d["frames"][0].erase("depth"); }),
            file() + ": frames[0].depth is missing (it must be a relative path to a PNG)");
  EXPECT_EQ(error_after([](json& d) { d["frames"][0]["depth"] = 5; }), file() + ": frames[0].depth must be a relative path to a PNG, got 5");
  EXPECT_EQ(error_after([](json& d) { d["frames"][1]["rgb"] = true; }), file() + ": frames[1].rgb must be a relative path to a PNG, got true");
  const std::string missing = error_after([](json& d) { d["frames"][1]["depth"] = "depth/nothing.png"; });
  EXPECT_EQ(missing, file() + ": frames[1].depth: " + (dir_.path() / "depth/nothing.png").string() + ": no such file");
  // No rgb (or null) is a frame without colour, not an error.
  auto r = read_edited([](json& d) { d["frames"][0].erase("rgb"), d["frames"][1]["rgb"] = nullptr; });
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE((*r)[0].rgb.empty());
}

TEST_F(RecordingReader, PosesAreChecked) {
  EXPECT_EQ(error_after([](json& d) { d["frames"][0]["robot_T_camera"].erase(15); }),
            file() + ": frames[0].robot_T_camera must be an array of 16 numbers (a 4x4 row-major rigid transform) or null, got an array of 15");
  EXPECT_EQ(error_after([](json& d) { d["frames"][1]["world_T_robot"][7] = "two"; }),
            file() + ": frames[1].world_T_robot[7] must be a number, got \"two\"");
  EXPECT_EQ(error_after([](json& d) { d["frames"][0]["world_T_robot"][0] = 2.0; }),
            file() + ": frames[0].world_T_robot must be a rigid transform (orthonormal rotation, last row 0, 0, 0, 1)");
  EXPECT_EQ(error_after([](json& d) { d["frames"][0]["world_T_robot"][15] = 0.5; }),
            file() + ": frames[0].world_T_robot must be a rigid transform (orthonormal rotation, last row 0, 0, 0, 1)");
  // null: no ground truth for that frame.
  auto r = read_edited([](json& d) { d["frames"][1]["world_T_robot"] = nullptr; });
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE((*r)[0].has_true_pose);
  EXPECT_FALSE((*r)[1].has_true_pose);
}

TEST_F(RecordingReader, InvalidJsonIsOneLine) {
  std::ofstream(index()) << "{ \"format\": \"wpca-recording-1\", \"frames\": [ ";
  auto r = read_recording(dir_.path().string());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message.rfind(file() + ": not a WPCA recording: invalid JSON (", 0), 0u) << r.error().message;
  EXPECT_EQ(r.error().message.find('\n'), std::string::npos);
}

TEST_F(RecordingReader, BadImagesAreChecked) {
  const fs::path depth0 = dir_.path() / "depth/000000.png";
  cv::imwrite(depth0.string(), cv::Mat(6, 9, CV_16UC1, cv::Scalar(1000)));
  auto r = read_recording(dir_.path().string());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, depth0.string() + ": depth is 9x6, the camera is 8x6");

  cv::imwrite(depth0.string(), cv::Mat(6, 8, CV_8UC1, cv::Scalar(10)));
  r = read_recording(dir_.path().string());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, depth0.string() + ": depth must be a 16-bit single-channel PNG, got bit depth 8 and colour type 0");

  std::ofstream(depth0, std::ios::binary) << "not a png at all, but long enough to hold a header";
  r = read_recording(dir_.path().string());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, depth0.string() + ": not a PNG file (no PNG signature and IHDR header)");

  const fs::path rgb1 = dir_.path() / "rgb/000001.png";
  cv::imwrite(depth0.string(), cv::Mat(6, 8, CV_16UC1, cv::Scalar(1000)));
  cv::imwrite(rgb1.string(), cv::Mat(5, 8, CV_8UC3, cv::Scalar(1, 2, 3)));
  r = read_recording(dir_.path().string());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, rgb1.string() + ": colour image is 8x5, the camera is 8x6");
}

TEST(DecodePng, TruncatedAndLyingHeadersAreErrors) {
  std::vector<std::uint8_t> png;
  cv::imencode(".png", cv::Mat(6, 8, CV_16UC1, cv::Scalar(1234)), png);
  CameraIntrinsics camera;
  camera.width = 8, camera.height = 6;
  const std::string whole(png.begin(), png.end());
  auto ok = decode_depth_png(whole, camera, 0.001, "d.png");
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_FLOAT_EQ(ok->front(), 1.234f);
  // Cut inside the image data: the header is right, the pixels are missing.
  auto cut = decode_depth_png(whole.substr(0, whole.size() - 20), camera, 0.001, "d.png");
  ASSERT_FALSE(cut);
  EXPECT_EQ(cut.error().message, "d.png: cannot decode the depth PNG (corrupt or truncated)");
  // A header claiming 65535 x 65535 is refused before any decoding (no 8 GB allocation).
  std::string lying = whole;
  const unsigned char size[8] = {0, 0, 0xFF, 0xFF, 0, 0, 0xFF, 0xFF};  // IHDR width and height, big-endian
  for (std::size_t i = 0; i < 8; ++i) lying[16 + i] = static_cast<char>(size[i]);
  auto big = decode_depth_png(lying, camera, 0.001, "d.png");
  ASSERT_FALSE(big);
  EXPECT_EQ(big.error().message, "d.png: depth is 65535x65535, the camera is 8x6");
  EXPECT_FALSE(decode_rgb_png("", 8, 6, "c.png"));
}

// --------------------------------------------------------------- TUM ----

class TumReader : public ::testing::Test {
 protected:
  TumReader() : dir_("tum") {
    fs::create_directories(dir_.path() / "depth");
    cv::imwrite((dir_.path() / "depth/1.png").string(), cv::Mat(480, 640, CV_16UC1, cv::Scalar(5000)));
    std::ofstream(dir_.path() / "depth.txt") << "# depth maps\n# timestamp filename\n1.0 depth/1.png\n";
    std::ofstream(dir_.path() / "groundtruth.txt") << "# ground truth\n1.001 1 2 3 0 0 0 1\n";
  }
  [[nodiscard]] std::string path(const char* name) const { return (dir_.path() / name).string(); }
  TempDir dir_;
};

TEST_F(TumReader, ValidFolderReads) {
  auto r = read_recording(dir_.path().string());
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->size(), 1u);
  EXPECT_FLOAT_EQ(r->front().depth_m.front(), 1.0f);  // 5000 / 5000 m
  EXPECT_TRUE(r->front().has_true_pose);
  EXPECT_DOUBLE_EQ(r->front().world_T_robot.translation().z(), 3.0);
}

TEST_F(TumReader, BadLinesNameFileAndLine) {
  std::ofstream(dir_.path() / "depth.txt") << "# depth maps\n1.0 depth/1.png\nnow depth/2.png\n";
  auto r = read_recording(dir_.path().string());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message,
            path("depth.txt") + ":3: expected \"timestamp path\" (a finite number of seconds, then a PNG path), got \"now depth/2.png\"");

  std::ofstream(dir_.path() / "depth.txt") << "1.0 depth/1.png\n";
  std::ofstream(dir_.path() / "groundtruth.txt") << "1.0 1 2 3 0 0 0\n";
  r = read_recording(dir_.path().string());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, path("groundtruth.txt") + ":1: expected 8 finite numbers \"t tx ty tz qx qy qz qw\", got \"1.0 1 2 3 0 0 0\"");

  std::ofstream(dir_.path() / "groundtruth.txt") << "1.0 1 2 3 0 0 0 0\n";
  r = read_recording(dir_.path().string());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, path("groundtruth.txt") + ":1: the quaternion (qx qy qz qw) must not be zero");

  std::ofstream(dir_.path() / "groundtruth.txt") << "1.0 1 2 3 0 0 0 1\n";
  std::ofstream(dir_.path() / "depth.txt") << "1.0 depth/missing.png\n";
  r = read_recording(dir_.path().string());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, path("depth.txt") + ": " + path("depth/missing.png") + ": no such file");

  std::ofstream(dir_.path() / "depth.txt") << "# nothing\n";
  r = read_recording(dir_.path().string());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, dir_.path().string() + ": depth.txt lists no frames");
}

// -------------------------------------------------- poses (part 2) ----

lang::Program parse(const std::string& text) {
  lang::DiagnosticSink sink;
  const lang::SourceFile file{"r.wp", text};
  auto program = lang::parse_program(file, sink);
  EXPECT_TRUE(program && !sink.has_errors()) << sink.render(text);
  return program ? *program : lang::Program{};
}

const lang::Value& mount_of(const lang::Program& p, const std::string& component) {
  for (const auto& d : p.decls)
    if (const auto* r = std::get_if<lang::RobotDecl>(&d.body))
      for (const auto& c : r->components)
        if (c.name == component) return c.find("mount")->value;
  throw std::runtime_error("no component " + component);
}

TEST(PoseCycles, SelfReferenceIsAnErrorNamingTheChain) {
  const auto program = parse("robot r { sensor k : depth { mount: r.k.mount; } }");
  auto pose = evaluate_pose(mount_of(program, "k"), program);
  ASSERT_FALSE(pose);
  EXPECT_EQ(pose.error().message, "pose reference cycle: r.k.mount -> r.k.mount");
}

TEST(PoseCycles, LongerCycleThroughAChainIsAnError) {
  const auto program = parse(
      "robot r { sensor a : depth { mount: rot_x(10 deg) then r.b.mount; } camera b : pan_tilt { height: 1 m; mount: r.c.mount; }"
      " sensor c : depth { mount: translate(0, 0, 1 m) then r.a.mount; } }");
  auto pose = evaluate_pose(mount_of(program, "a"), program);
  ASSERT_FALSE(pose);
  EXPECT_EQ(pose.error().message, "pose reference cycle: r.b.mount -> r.c.mount -> r.a.mount -> r.b.mount");
}

TEST(PoseCycles, SharedReferencesWithoutACycleStillEvaluate) {
  // b and c both use a: a diamond, not a cycle.
  const auto program = parse(
      "robot r { sensor a : depth { mount: translate(0, 0, 1 m); } sensor b : depth { mount: r.a.mount then r.a.mount; } }");
  auto pose = evaluate_pose(mount_of(program, "b"), program);
  ASSERT_TRUE(pose) << pose.error().message;
  EXPECT_DOUBLE_EQ(pose->translation().z(), 2.0);
}

TEST(PoseCycles, DepthIsBounded) {
  // 100 components, each mounted on the next: no cycle, but deeper than any robot.
  std::string text = "robot r {";
  for (int i = 0; i < 100; ++i) text += fmt::format(" sensor s{} : depth {{ mount: r.s{}.mount; }}", i, i + 1);
  text += " sensor s100 : depth { mount: identity; } }";
  const auto program = parse(text);
  auto pose = evaluate_pose(mount_of(program, "s0"), program);
  ASSERT_FALSE(pose);
  EXPECT_EQ(pose.error().message.rfind("pose nested or referenced more than 64 deep: r.s1.mount -> r.s2.mount -> ", 0), 0u)
      << pose.error().message;
  // 30 deep is fine.
  auto shallow = evaluate_pose(mount_of(program, "s70"), program);
  ASSERT_TRUE(shallow) << shallow.error().message;
}

TEST(PoseValues, NonRigidAndNonFiniteArePoseErrors) {
  const auto program = parse(
      "robot r { sensor mat : depth { mount: matrix(2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1); }"
      " sensor tr : depth { mount: translate(0, inf, 0); } sensor rz : depth { mount: rot_z(inf); } }");
  auto m = evaluate_pose(mount_of(program, "mat"), program);
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("is not a rigid transform"), std::string::npos) << m.error().message;
  auto t = evaluate_pose(mount_of(program, "tr"), program);
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().message, "'translate(0, inf, 0)': arguments must be finite numbers, got inf");
  auto z = evaluate_pose(mount_of(program, "rz"), program);
  ASSERT_FALSE(z);
  EXPECT_NE(z.error().message.find("arguments must be finite numbers"), std::string::npos) << z.error().message;
}

TEST(PoseValues, CameraPoseFileWithACycleIsAnErrorNotACrash) {
  TempDir dir("pose");
  const fs::path file = dir.path() / "cyclic.wp";
  std::ofstream(file) << "robot r {\n  sensor k : depth { mount: r.k.mount; }\n}\nbelief camera_pose : POSE = r.k.mount;\n";
  auto pose = load_camera_pose(file.string());
  ASSERT_FALSE(pose);
  // Whether the checker (wplang/src/sema.cpp) or the evaluator finds it, the file is named.
  EXPECT_NE(pose.error().message.find(file.string()), std::string::npos) << pose.error().message;
  EXPECT_NE(pose.error().message.find("cycle"), std::string::npos) << pose.error().message;
}

// ------------------------------------------------------------ worlds ----

Expected<sim::World> world_from(const std::string& text) {
  lang::DiagnosticSink sink;
  const lang::SourceFile file{"w.wp", text};
  auto program = lang::parse_program(file, sink);
  EXPECT_TRUE(program.has_value()) << sink.render(text);
  if (!program) return Error{ErrorCode::Parse, "unparsed"};
  return sim::World::from_program(*program);
}

TEST(WorldValues, BadNumbersNameItemAndField) {
  const std::string room = "room r { corners: [(0,0), (4,0), (4,4), (0,4)] m; height: 2.5 m; } ";
  auto negative = world_from("world w { room r { corners: [(0,0), (4,0), (4,4), (0,4)] m; height: -1 m; } }");
  ASSERT_FALSE(negative);
  EXPECT_EQ(negative.error().message, "world 'w': room 'r': height must be a positive finite number (within 10 km), got -1 m");
  auto infinite = world_from("world w { " + room + "box b { size: (1, 1, 1) m; at: (inf, 1, 0) m; } }");
  ASSERT_FALSE(infinite);
  EXPECT_EQ(infinite.error().message, "world 'w': box 'b': at must be a finite coordinate within 10 km, got inf");
  auto flat = world_from("world w { " + room + "box b { size: (1, 0, 1) m; at: (1, 1, 0) m; } }");
  ASSERT_FALSE(flat);
  EXPECT_EQ(flat.error().message, "world 'w': box 'b': size must be a positive finite length (within 10 km), got 0");
  auto pillar = world_from("world w { " + room + "cylinder c { at: (1, 1) m; radius: 0 m; height: 2 m; } }");
  ASSERT_FALSE(pillar);
  EXPECT_EQ(pillar.error().message, "world 'w': cylinder 'c': radius must be a positive finite number (within 10 km), got 0 m");
  auto bright = world_from("world w { " + room + "wall x { from: (1, 1) m; to: (2, 2) m; height: 1 m; colour: (0.5, 2, 0.5); } }");
  ASSERT_FALSE(bright);
  EXPECT_EQ(bright.error().message, "world 'w': wall 'x': colour must be a colour component in [0, 1], got 2");
}

TEST(WorldValues, ShortFloorColourOfAnUncheckedProgramIsAnError) {
  // floor_colour with two components used to be read as three (out of bounds),
  // then mixed with the default; the schema reader rejects it, naming the field.
  auto w = world_from("world w { room r { corners: [(0,0), (4,0), (4,4), (0,4)] m; height: 2 m; floor_colour: (0.2, 0.3); } }");
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().message, "world 'w': room 'r': floor_colour must be a colour (r, g, b), got (0.2, 0.3)");
}

TEST(WorldValues, LoadNamesFileLineAndColumn) {
  TempDir dir("world");
  const fs::path file = dir.path() / "w.wp";
  std::ofstream(file) << "world w {\n  room r {\n    corners: [(0,0), (4,0), (4,4), (0,4)] m;\n    height: -2 m;\n  }\n}\n";
  auto w = sim::World::load(file.string());
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().message, file.string() + ":4:13: world 'w': room 'r': height must be a positive finite number (within 10 km), got -2 m");
}

}  // namespace
}  // namespace wpca::robot
