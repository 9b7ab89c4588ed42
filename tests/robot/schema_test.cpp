// The world schema (wpca/wplang/schema.hpp) is the one the simulator reads:
// every property it asks for is declared there, and the defaults it uses are
// the schema's documented ones.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "wpca/robot/sim/world.hpp"
#include "wpca/wplang/frontend.hpp"
#include "wpca/wplang/schema.hpp"

namespace wpca::robot::sim {
namespace {

namespace fs = std::filesystem;

lang::Program parse(const std::string& text) {
  lang::DiagnosticSink sink;
  auto program = lang::parse_program({"w.wp", text}, sink);
  EXPECT_TRUE(program.has_value() && !sink.has_errors()) << text;
  return program ? *program : lang::Program{};
}

const lang::PropertyDefault& default_of(const char* kind, const char* key) {
  const lang::ComponentSpec* spec = lang::find_component(lang::world_schema(), kind);
  EXPECT_NE(spec, nullptr) << kind;
  const lang::PropertySpec* p = spec ? spec->find(key) : nullptr;
  EXPECT_TRUE(p && p->fallback) << kind << "." << key << " has no documented default";
  static const lang::PropertyDefault none;
  return p && p->fallback ? *p->fallback : none;
}

// The simulator reads every property through PropertyReader, which fails
// with ErrorCode::Internal on a key the schema does not declare: every world
// file building is every asked-for property being declared.
TEST(Schema, EveryWorldFileBuildsThroughTheSchema) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(fs::path(WPCA_SOURCE_DIR) / "examples/worlds")) files.push_back(e.path());
  for (const auto& e : fs::directory_iterator(fs::path(WPCA_SOURCE_DIR) / "tests/wplang/golden/decls"))
    if (e.path().extension() == ".wp" && e.path().filename().string().rfind("world_", 0) == 0) files.push_back(e.path());
  ASSERT_GE(files.size(), 4u);
  for (const auto& f : files) {
    auto world = World::load(f.string());
    EXPECT_TRUE(world) << f << ": " << (world ? "" : world.error().message);
  }
}

TEST(Schema, ReaderRejectsUndeclaredKeysAndMissingRequiredOnes) {
  const lang::Program program = parse("world w { wall a { from: (0, 0) m; to: (1, 0) m; } }");
  const auto& wall = std::get<lang::WorldDecl>(program.decls.at(0).body).items.at(0);
  auto reader = lang::PropertyReader::world_item(wall);
  ASSERT_TRUE(reader);
  auto undeclared = reader->length("elevation");
  ASSERT_FALSE(undeclared);
  EXPECT_EQ(undeclared.error().code, ErrorCode::Internal);
  EXPECT_NE(undeclared.error().message.find("'elevation' is not a property of wall"), std::string::npos) << undeclared.error().message;
  auto height = reader->length("height");  // required, absent, no default
  ASSERT_FALSE(height);
  EXPECT_EQ(height.error().code, ErrorCode::Invalid);
  EXPECT_EQ(height.error().message, "wall 'a' needs the property 'height' (a length (m, cm, mm))");
  ASSERT_TRUE(height.error().where.has_value());
  EXPECT_EQ(height.error().where->line, 1);
  EXPECT_EQ(height.error().where->column, 11);
  auto thickness = reader->length("thickness");  // optional without a documented default
  EXPECT_FALSE(thickness);
  auto texture = reader->text("texture");  // optional with one
  ASSERT_TRUE(texture);
  EXPECT_EQ(*texture, "plain");
  auto to = reader->required("to");
  ASSERT_TRUE(to);
  EXPECT_EQ((*to)->items.size(), 2u);
  EXPECT_FALSE(lang::PropertyReader::world_item(lang::Component{"lamp", "l", "", {}, {}}));
}

TEST(Schema, DocumentedDefaultsAreTheOnesInTheLanguageNotes) {
  // Copied from the schema's documentation, not iterated from it.
  const auto& colour = default_of("wall", "colour");
  EXPECT_EQ(colour.colour, (std::array<double, 3>{0.8, 0.8, 0.8}));
  EXPECT_STREQ(default_of("box", "texture").text, "plain");
  EXPECT_EQ(default_of("room", "floor_colour").colour, (std::array<double, 3>{0.55, 0.55, 0.5}));
  EXPECT_FALSE(default_of("room", "ceiling").flag);
  EXPECT_EQ(default_of("box", "yaw").number, 0.0);
  // Required properties never have defaults.
  for (const auto* schema : {&lang::world_schema(), &lang::robot_schema()})
    for (const auto& c : *schema)
      for (const auto& p : c.properties) EXPECT_FALSE(p.required && p.fallback) << c.kind << "." << p.key;
}

TEST(Schema, DefaultsTheSimulatorUsesAreTheSchemas) {
  // No colour, texture, floor colour, ceiling or yaw: the simulator must use the schema's defaults.
  auto world = World::from_program(parse(
      "world w { room r { corners: [(0,0), (4,0), (4,4), (0,4)] m; height: 2 m; }"
      " box b { size: (1, 0.5, 0.5) m; at: (2, 2) m; } }"));
  ASSERT_TRUE(world) << world.error().message;
  auto as_float = [](const std::array<double, 3>& c) { return Eigen::Vector3f(static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2])); };
  const Eigen::Vector3f surface = as_float(default_of("room", "colour").colour);
  const Eigen::Vector3f floor = as_float(default_of("room", "floor_colour").colour);
  bool saw_floor = false, saw_wall = false, saw_box = false;
  for (const auto& p : world->polygons()) {
    EXPECT_EQ(p.name.find(".ceiling"), std::string::npos) << "ceiling defaults to false";
    if (p.name == "r.floor") {
      saw_floor = true;
      EXPECT_EQ(p.material.colour, floor);
    } else {
      EXPECT_EQ(p.material.colour, surface) << p.name;
      EXPECT_EQ(p.material.texture, Texture::Plain) << p.name;  // texture "plain"
      saw_wall = saw_wall || p.name.rfind("r.wall", 0) == 0;
    }
    if (p.name == "b.side1") {
      saw_box = true;
      // yaw 0: the first side faces -y exactly.
      EXPECT_NEAR(p.normal.y(), -1.0, 1e-12);
      EXPECT_NEAR(p.normal.x(), 0.0, 1e-12);
    }
  }
  EXPECT_TRUE(saw_floor && saw_wall && saw_box);
}

}  // namespace
}  // namespace wpca::robot::sim
