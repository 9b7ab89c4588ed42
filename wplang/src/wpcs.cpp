// WPCS strings (§4.9): "R;R;R;Z2R;" is a list of WPs.
#include "sema_internal.hpp"

#include <algorithm>
#include <cctype>

#include <fmt/format.h>

#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::lang {

// -------------------------------------------------------------- WPCS ----

std::vector<WpExpr> parse_wpcs(const std::string& text, const SourceRange& at, DiagnosticSink& sink) {
  // Items are separated by ';'. In an item the groups are written outermost
  // first: "Z2R" is the symmetry Z2 acting on R, i.e. R ≀ Z2 (§4.9).
  std::vector<WpExpr> out;
  auto position = [&](std::size_t offset, std::size_t length) {
    SourceRange r = at;
    r.begin.column += static_cast<int>(offset) + 1;  // after the opening quote
    r.end = r.begin;
    r.end.column += static_cast<int>(std::max<std::size_t>(length, 1));
    return r;
  };
  if (text.empty()) {
    sink.error(at, "an empty WPCS string: write items like \"R;O;Z2R;\"");
    return out;
  }
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find(';', start);
    if (end == std::string::npos) {
      sink.error(position(text.size(), 1), "a WPCS item must end with ';'");
      end = text.size();
    }
    const std::string item = text.substr(start, end - start);
    if (item.empty()) {
      sink.error(position(start, 1), "an empty WPCS item");
    } else {
      std::vector<WpGroup> outer_first;
      std::size_t i = 0;
      bool ok = true;
      while (i < item.size() && ok) {
        WpGroup g;
        g.range = position(start + i, 1);
        if (item[i] == 'Z') {
          std::size_t j = i + 1;
          while (j < item.size() && std::isdigit(static_cast<unsigned char>(item[j]))) ++j;
          g.kind = GroupKind::Cyclic;
          g.digits = item.substr(i + 1, j - i - 1);
          if (g.digits.empty() || !cyclic_order(g.digits)) {
            sink.error(position(start + i, j - i), fmt::format("'{}' in WPCS item '{}' is not a cyclic group Zn (n from 1 to {})",
                                                               item.substr(i, j - i), item, kMaxCyclicOrder));
            ok = false;
          }
          i = j;
        } else if (item.compare(i, 2, "R2") == 0) {
          g.kind = GroupKind::Translation2;
          i += 2;
        } else if (item[i] == 'R' || item[i] == 'O' || item[i] == 'e' || item[i] == 'T') {
          g.kind = item[i] == 'R' ? GroupKind::Translation : item[i] == 'O' ? GroupKind::Rotation
                   : item[i] == 'e' ? GroupKind::Identity : GroupKind::FiniteTranslation;
          ++i;
        } else {
          // Show the whole character, not one byte of it.
          std::size_t n = 1;
          while (i + n < item.size() && (static_cast<unsigned char>(item[i + n]) & 0xC0) == 0x80) ++n;
          sink.error(position(start + i, 1), fmt::format("unexpected '{}' in WPCS item '{}' (items are made of R, O, R2, e, T and Zn)",
                                                         item.substr(i, n), item));
          ok = false;
        }
        if (ok) outer_first.push_back(std::move(g));
      }
      if (ok && !outer_first.empty()) {
        WpExpr wp;
        wp.range = position(start, item.size());
        wp.groups.assign(outer_first.rbegin(), outer_first.rend());
        out.push_back(std::move(wp));
      }
    }
    start = end + 1;
  }
  return out;
}


}  // namespace wpca::lang
