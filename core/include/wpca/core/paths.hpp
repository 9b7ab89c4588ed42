#pragma once
// Data files shipped beside the binaries: <prefix>/bin/wpca reads
// <prefix>/share/wpca/NAME, installed or in the build tree (where test
// binaries sit a few folders deeper: build/tests/<component>/x).

#include <string>

namespace wpca {

// The nearest `relative` (e.g. "share/wpca/skills.json") in the running
// executable's ancestors, up to four levels; if none exists, where the
// installed layout would put it (so an error can name that path).
[[nodiscard]] std::string find_beside_binaries(const std::string& relative);

}  // namespace wpca
