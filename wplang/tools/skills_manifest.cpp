// wpca_skills_manifest — prints the skill manifest (JSON) generated from the
// skill registry (standard_skills.hpp), the format of wplang/skills.json.
//   wpca_skills_manifest            to standard output
//   wpca_skills_manifest -o FILE    to FILE
// Exit status: 0 ok, 2 usage or a file that cannot be written.
#include <fstream>
#include <iostream>
#include <string>

#include "wpca/wplang/skill_registry.hpp"

int main(int argc, char** argv) {
  using namespace wpca::lang;
  std::string out_path;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if ((arg == "-o" || arg == "--output") && i + 1 < argc) {
      out_path = argv[++i];
    } else {
      std::cerr << "usage: wpca_skills_manifest [-o FILE]\n"
                   "prints the skill manifest generated from the skill registry (wplang/skills.json)\n";
      return arg == "-h" || arg == "--help" ? 0 : 2;
    }
  }
  const std::string json = SkillRegistry().declarations().to_json();
  if (out_path.empty()) {
    std::cout << json;
    return std::cout.good() ? 0 : 2;
  }
  std::ofstream out(out_path, std::ios::binary);
  out << json;
  if (!out.flush()) {
    std::cerr << "wpca_skills_manifest: cannot write '" << out_path << "'\n";
    return 2;
  }
  return 0;
}
