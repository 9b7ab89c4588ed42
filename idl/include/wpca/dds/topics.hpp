#pragma once
// The names of every WPCA topic, their IDL types and QoS profiles
// (config/wpca_qos.xml). idl/README.md documents who writes and reads each.
// Plain constants: no Fast DDS header here, so anything may include it.

namespace wpca::dds {

struct TopicSpec {
  const char* name;     // the DDS topic name
  const char* type;     // the IDL type name, as every DDS implementation registers it
  const char* profile;  // data_writer / data_reader profile in config/wpca_qos.xml
};

inline constexpr TopicSpec kDepthFrames{"wpca/depth_frames", "wpca::msg::DepthFrame", "wpca.frames"};
inline constexpr TopicSpec kWpSets{"wpca/wp_sets", "wpca::msg::WpSet", "wpca.frames"};
inline constexpr TopicSpec kBeliefs{"wpca/beliefs", "wpca::msg::Belief", "wpca.beliefs"};
inline constexpr TopicSpec kBeliefUpdates{"wpca/belief_updates", "wpca::msg::BeliefUpdate", "wpca.state"};
// Beliefs other participants propose (fleet sharing, tools): validated, then merged.
inline constexpr TopicSpec kBeliefProposals{"wpca/belief_proposals", "wpca::msg::Belief", "wpca.requests"};
inline constexpr TopicSpec kQueryRequests{"wpca/query_requests", "wpca::msg::ShapeQueryRequest", "wpca.requests"};
inline constexpr TopicSpec kQueryReplies{"wpca/query_replies", "wpca::msg::ShapeQueryReply", "wpca.requests"};
inline constexpr TopicSpec kActions{"wpca/actions", "wpca::msg::Action", "wpca.state"};
inline constexpr TopicSpec kActionResults{"wpca/action_results", "wpca::msg::ActionResult", "wpca.state"};
inline constexpr TopicSpec kPlanStatus{"wpca/plan_status", "wpca::msg::PlanStatus", "wpca.state"};
inline constexpr TopicSpec kServices{"wpca/services", "wpca::msg::ServiceAnnouncement", "wpca.state"};

// The environment variable that names another QoS profile file.
inline constexpr const char* kQosFileEnv = "WPCA_QOS";
inline constexpr const char* kQosFileBesideBinaries = "share/wpca/wpca_qos.xml";

}  // namespace wpca::dds
