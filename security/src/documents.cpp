// The governance and permissions documents (documents.hpp) from the templates.
#include "documents.hpp"

#include <fmt/format.h>

#include "utc_time.hpp"
#include "xml_templates.hpp"

namespace wpca::security::detail {

const std::string& governance_xml() {
  static const std::string text = templates::kGovernance;
  return text;
}

std::string xml_escape(std::string_view text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

std::optional<std::string> permissions_subject(std::string_view xml) {
  constexpr std::string_view kOpen = "<subject_name>", kClose = "</subject_name>";
  const auto begin = xml.find(kOpen);
  if (begin == std::string_view::npos) return std::nullopt;
  const auto from = begin + kOpen.size();
  const auto end = xml.find(kClose, from);
  if (end == std::string_view::npos) return std::nullopt;
  return std::string(xml.substr(from, end - from));
}

std::string permissions_xml(const MemberInfo& m) {
  const std::string name = xml_escape(m.name);
  std::string rules = m.kind == MemberKind::Robot ? fmt::format(fmt::runtime(templates::kRobotPublish), fmt::arg("name", name))
                                                  : std::string(templates::kClientPublish);
  rules += templates::kSubscribe;
  return fmt::format(fmt::runtime(templates::kPermissions), fmt::arg("name", name),
                     fmt::arg("subject", xml_escape(m.subject_rfc2253)), fmt::arg("not_before", xml_time(m.not_before)),
                     fmt::arg("not_after", xml_time(m.not_after)), fmt::arg("rules", rules));
}

}  // namespace wpca::security::detail
