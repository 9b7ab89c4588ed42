#pragma once
// The DDS Security documents (internal to wpca_security): the governance and a
// member's permissions, filled in from the XML templates in
// security/templates/ (compiled in at build time).
#include <optional>
#include <string>
#include <string_view>

#include "wpca/security/fleet_pki.hpp"

namespace wpca::security::detail {

// OMG DDS Security 1.1 governance: authenticated, access-controlled,
// discovery, liveliness and data encrypted (templates/governance.xml).
[[nodiscard]] const std::string& governance_xml();

// The grant of one member (templates/permissions.xml): a robot publishes in
// its own partition wpca/<name> (its store's query replies included) and
// query requests and proposals in the default partition
// (robot_publish.xml), a client only sends queries (client_publish.xml);
// both subscribe to everything (subscribe.xml).
[[nodiscard]] std::string permissions_xml(const MemberInfo& m);

// The <subject_name> of a permissions document as written (XML escapes
// kept: compare it with xml_escape of a subject), or nullopt without one.
[[nodiscard]] std::optional<std::string> permissions_subject(std::string_view xml);

// XML character escapes for text and attribute values.
[[nodiscard]] std::string xml_escape(std::string_view text);

}  // namespace wpca::security::detail
