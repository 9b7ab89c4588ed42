#include <algorithm>
#include <limits>
#include <fmt/format.h>

#include "wpca/wplang/source.hpp"

namespace wpca::lang {

void DiagnosticSink::error(const SourceRange& range, std::string message) {
  ++error_count_;
  if (error_count_ < kMaxShown) {
    diagnostics_.push_back({Severity::Error, range, std::move(message)});
  } else if (error_count_ == kMaxShown) {
    diagnostics_.push_back({Severity::Error, range, fmt::format("too many errors ({}); the rest are not shown", kMaxShown)});
  }
}
void DiagnosticSink::warning(const SourceRange& range, std::string message) {
  if (error_count_ < kMaxShown) diagnostics_.push_back({Severity::Warning, range, std::move(message)});
}
void DiagnosticSink::note(const SourceRange& range, std::string message) {
  if (error_count_ < kMaxShown) diagnostics_.push_back({Severity::Note, range, std::move(message)});
}

namespace {
// Source lines longer than this (in bytes) are shown clipped around the caret.
constexpr std::size_t kMaxShownColumns = 240;
constexpr int kColumnsBeforeCaret = 80;
constexpr int kColumnsAfterCaret = 160;

std::string_view source_line(const std::string& source, const std::vector<std::size_t>& line_starts, int line) {
  if (line < 1 || static_cast<std::size_t>(line) > line_starts.size()) return {};
  std::size_t start = line_starts[static_cast<std::size_t>(line) - 1];
  if (line == 1 && has_utf8_bom(source)) start = 3;  // the scanner does not see the mark
  std::size_t end = source.find('\n', start);
  if (end == std::string::npos) end = source.size();
  if (end > start && source[end - 1] == '\r') --end;  // CRLF files
  return std::string_view(source).substr(start, end - start);
}

// Length of the valid UTF-8 sequence at line[i], or 0 when the bytes there are invalid.
std::size_t utf8_length(std::string_view line, std::size_t i) {
  const auto c = static_cast<unsigned char>(line[i]);
  std::size_t n = c < 0x80 ? 1 : (c >= 0xC2 && c <= 0xDF) ? 2 : (c >= 0xE0 && c <= 0xEF) ? 3 : (c >= 0xF0 && c <= 0xF4) ? 4 : 0;
  if (n == 0 || i + n > line.size()) return 0;
  for (std::size_t k = 1; k < n; ++k)
    if ((static_cast<unsigned char>(line[i + k]) & 0xC0) != 0x80) return 0;
  return n;
}

const char* severity_name(Severity s) {
  switch (s) {
    case Severity::Error: return "error";
    case Severity::Warning: return "warning";
    case Severity::Note: return "note";
  }
  return "error";
}
}  // namespace

std::string DiagnosticSink::render(const std::string& source) const {
  return render([&](const std::string*) { return &source; });
}

std::string DiagnosticSink::render(const TextOf& text_of) const {
  // Notes stay right after the diagnostic they belong to: sort groups, not lines.
  std::vector<std::vector<const Diagnostic*>> groups;
  for (const auto& d : diagnostics_) {
    if (d.severity == Severity::Note && !groups.empty())
      groups.back().push_back(&d);
    else
      groups.push_back({&d});
  }
  std::vector<const std::string*> file_order;
  auto file_index = [&](const std::string* file) {
    for (std::size_t i = 0; i < file_order.size(); ++i)
      if (file_order[i] == file) return i;
    file_order.push_back(file);
    return file_order.size() - 1;
  };
  for (const auto& g : groups) file_index(g.front()->range.file);
  std::stable_sort(groups.begin(), groups.end(), [&](const auto& a, const auto& b) {
    const std::size_t fa = file_index(a.front()->range.file), fb = file_index(b.front()->range.file);
    if (fa != fb) return fa < fb;
    const SourcePoint pa = a.front()->range.begin, pb = b.front()->range.begin;
    return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
  });
  // Line starts of each file, computed when first needed.
  std::vector<std::pair<const std::string*, std::vector<std::size_t>>> lines_of;
  static const std::string kNoText;
  auto line_starts_of = [&](const std::string& source) -> const std::vector<std::size_t>& {
    for (const auto& [text, starts] : lines_of)
      if (text == &source) return starts;
    std::vector<std::size_t> starts{0};
    for (std::size_t i = 0; i < source.size(); ++i)
      if (source[i] == '\n') starts.push_back(i + 1);
    lines_of.emplace_back(&source, std::move(starts));
    return lines_of.back().second;
  };
  std::string out;
  for (const auto& group : groups) {
    for (const Diagnostic* d : group) {
      const SourceRange& r = d->range;
      const std::string* text = text_of(r.file);
      const std::string& source = text ? *text : kNoText;
      const std::vector<std::size_t>& line_starts = line_starts_of(source);
      const std::string file = r.file ? *r.file : "<input>";
      out += fmt::format("{}:{}:{}: {}: {}\n", file, r.begin.line, r.begin.column, severity_name(d->severity), d->message);
      const std::string_view line = source_line(source, line_starts, r.begin.line);
      // A long line (generated input, one-line files) is shown as a window
      // around the caret, so 50 diagnostics on a 1 MB line are not 50 MB.
      const bool clip = line.size() > kMaxShownColumns;
      const int first = clip ? std::max(1, r.begin.column - kColumnsBeforeCaret) : 1;
      const int last = clip ? first + kColumnsBeforeCaret + kColumnsAfterCaret : std::numeric_limits<int>::max();
      std::string shown, marker;
      if (first > 1) shown = marker = "...";
      int column = 1;
      std::size_t i = 0;
      for (; i < line.size() && column < last;) {
        const auto c = static_cast<unsigned char>(line[i]);
        const std::size_t n = utf8_length(line, i);
        const bool visible = column >= first;
        // Control and invalid bytes are shown as '?' so the output stays valid UTF-8.
        if (visible) {
          if (n == 0 || (c < 0x20 && c != '\t')) shown += '?';
          else shown.append(line.substr(i, n));
        }
        // Columns as the scanner counts them: every byte that is not a continuation byte.
        const std::size_t step = n == 0 ? 1 : n;
        for (std::size_t k = 0; k < step; ++k)
          if ((static_cast<unsigned char>(line[i + k]) & 0xC0) != 0x80) {
            if (visible && column < r.begin.column) marker += c == '\t' ? '\t' : ' ';
            ++column;
          }
        i += step;
      }
      if (i < line.size()) shown += "...";
      int width = (r.end.line == r.begin.line) ? std::max(1, r.end.column - r.begin.column) : 1;
      if (clip) width = std::min(width, std::max(1, last - r.begin.column));
      marker += '^';
      for (int i = 1; i < width; ++i) marker += '~';
      out += shown + "\n" + marker + "\n";
    }
  }
  return out;
}

}  // namespace wpca::lang
