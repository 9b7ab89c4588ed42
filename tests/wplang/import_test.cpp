// Programs of several files: `import "path";` relative to the importing file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "wpca/wplang/compiler.hpp"
#include "wpca/wplang/loader.hpp"

namespace wpca::lang {
namespace {

namespace fs = std::filesystem;

class Imports : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("wpca_import_test_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_ / "robots");
    fs::create_directories(root_ / "plans");
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string write(const std::string& relative, const std::string& text) {
    const fs::path p = root_ / relative;
    std::ofstream(p) << text;
    return p.string();
  }
  fs::path root_;
};

TEST_F(Imports, PathsAreRelativeToTheImportingFile) {
  write("robots/base.wp", "shape square = e{at:(0,0) m} wr Z2{range:[0, 1 m]} wr R{dir:(0,1)} wr Z4;\n");
  write("robots/symmbot.wp", "import \"base.wp\";\nrobot symmbot { base b : differential { axle: 0.258 m; } }\n");
  const std::string plan = write("plans/drive.wp", "import \"../robots/symmbot.wp\";\nplan drive { start: trace square with base -> done; }\n");
  // The working directory is not the files' folder: resolution must not depend on it.
  auto program = load_program(plan);
  ASSERT_TRUE(program) << program.error().message;
  int imported = 0, own = 0;
  for (const auto& d : program->decls) (d.imported ? imported : own) += std::holds_alternative<ImportDecl>(d.body) ? 0 : 1;
  EXPECT_EQ(imported, 2);  // square, symmbot
  EXPECT_EQ(own, 1);       // drive
  // Dependencies come first.
  EXPECT_EQ(program->decls.front().name, "square");
}

TEST_F(Imports, AFileImportedTwiceIsReadOnce) {
  write("robots/common.wp", "shape line = e wr Z2 wr R;\n");
  write("robots/a.wp", "import \"common.wp\";\nshape a = e;\n");
  write("robots/b.wp", "import \"./common.wp\";\nshape b = e;\n");
  const std::string top = write("top.wp", "import \"robots/a.wp\";\nimport \"robots/b.wp\";\n");
  auto program = load_program(top);
  ASSERT_TRUE(program) << program.error().message;  // no duplicate 'line'
}

TEST_F(Imports, CyclesNameEveryFileOfTheCycle) {
  write("a.wp", "import \"b.wp\";\n");
  write("b.wp", "import \"a.wp\";\n");
  auto program = load_program((root_ / "a.wp").string());
  ASSERT_FALSE(program);
  const std::string& message = program.error().message;
  EXPECT_NE(message.find("error: import cycle:"), std::string::npos) << message;
  EXPECT_NE(message.find("a.wp imports"), std::string::npos) << message;
  EXPECT_NE(message.find("b.wp, which imports"), std::string::npos) << message;
}

TEST_F(Imports, DuplicateNamesAcrossFilesNameBothPlaces) {
  write("robots/symmbot.wp", "plan find_world_frame { start: -> done; }\n");
  const std::string plan = write("plans/fwf.wp", "import \"../robots/symmbot.wp\";\nplan find_world_frame { start: -> done; }\n");
  auto program = load_program(plan);
  ASSERT_FALSE(program);
  const std::string& message = program.error().message;
  EXPECT_NE(message.find("fwf.wp:2:6: error: duplicate name 'find_world_frame'"), std::string::npos) << message;
  EXPECT_NE(message.find("symmbot.wp:1:6: note:"), std::string::npos) << message;
}

TEST_F(Imports, AMissingImportNamesTheFile) {
  const std::string plan = write("p.wp", "import \"nowhere/robot.wp\";\n");
  auto program = load_program(plan);
  ASSERT_FALSE(program);
  EXPECT_NE(program.error().message.find("p.wp:1:8: error: cannot import \"nowhere/robot.wp\""), std::string::npos)
      << program.error().message;
}

TEST_F(Imports, ImportingADirectoryIsAnError) {
  const std::string plan = write("p.wp", "import \"robots\";\n");
  auto program = load_program(plan);
  ASSERT_FALSE(program);
  EXPECT_NE(program.error().message.find("is a directory"), std::string::npos) << program.error().message;
}

TEST_F(Imports, CanonicalPrintKeepsTheImportNotTheImportedDeclarations) {
  write("robots/base.wp", "shape square = e wr Z2 wr R wr Z4;\n");
  const std::string plan = write("p.wp", "import \"robots/base.wp\";\nshape tri = e wr Z2 wr R wr Z3;\n");
  std::ifstream in(plan);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CompileOptions o;
  o.emit = Emit::Canonical;
  SkillManifest none;
  o.skills = &none;
  const auto r = compile(SourceFile{plan, text}, o);
  ASSERT_EQ(r.exit_code, 0) << r.diagnostics;
  EXPECT_EQ(r.output, "import \"robots/base.wp\";\n\nshape tri = e wr Z2 wr R wr Z3;\n");
}

TEST_F(Imports, TurnedOffEveryImportIsAnErrorAndNoFileIsRead) {
  write("robots/base.wp", "shape square = e wr Z2 wr R wr Z4;\n");
  // /dev/zero would never end if it were read; a missing file would be "cannot import".
  const std::string plan = write("p.wp", "import \"robots/base.wp\";\nimport \"/dev/zero\";\nimport \"missing.wp\";\nshape tri = e wr Z2 wr R wr Z3;\n");
  std::ifstream in(plan);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CompileOptions o;
  o.emit = Emit::Summary;
  SkillManifest none;
  o.skills = &none;
  o.allow_imports = false;
  const auto r = compile(SourceFile{plan, text}, o);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, "");
  std::size_t count = 0;
  for (std::size_t at = r.diagnostics.find("imports are not allowed here"); at != std::string::npos;
       at = r.diagnostics.find("imports are not allowed here", at + 1))
    ++count;
  EXPECT_EQ(count, 3u) << r.diagnostics;
  EXPECT_EQ(r.diagnostics.find("cannot import"), std::string::npos) << r.diagnostics;
  // Line 2, at the path: the diagnostic points at the import it refuses.
  EXPECT_NE(r.diagnostics.find(":2:8"), std::string::npos) << r.diagnostics;
  // The same file with imports on compiles (the default).
  o.allow_imports = true;
  const std::string ok = write("q.wp", "import \"robots/base.wp\";\nshape tri = e wr Z2 wr R wr Z3;\n");
  std::ifstream in_ok(ok);
  const std::string ok_text((std::istreambuf_iterator<char>(in_ok)), std::istreambuf_iterator<char>());
  const auto r_ok = compile(SourceFile{ok, ok_text}, o);
  EXPECT_EQ(r_ok.exit_code, 0) << r_ok.diagnostics;
  o.allow_imports = false;
  EXPECT_EQ(compile(SourceFile{ok, ok_text}, o).exit_code, 1);
}

}  // namespace
}  // namespace wpca::lang
