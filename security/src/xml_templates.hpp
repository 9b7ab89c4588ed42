#pragma once
// The text of security/templates/*.xml; xml_templates.cpp is generated in the
// build tree from xml_templates.cpp.in (security/CMakeLists.txt).
namespace wpca::security::detail::templates {

extern const char* const kGovernance;
extern const char* const kPermissions;    // {name} {subject} {not_before} {not_after} {rules}
extern const char* const kRobotPublish;   // {name}
extern const char* const kClientPublish;
extern const char* const kSubscribe;

}  // namespace wpca::security::detail::templates
