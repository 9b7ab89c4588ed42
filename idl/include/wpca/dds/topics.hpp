#pragma once
// The names of every WPCA topic, their IDL types and QoS profiles
// (config/wpca_qos.xml). idl/README.md documents who writes and reads each.
// Plain constants: no Fast DDS header here, so anything may include it.

namespace wpca::dds {

// Where a topic's samples travel (issue 10, idl/README.md "Partitions"):
// Robot topics are written in the writing robot's own partition
// `wpca/<robot>`, so the services of one robot never see another's cycle,
// and a fleet reader (partition `wpca/*`) sees every robot's; Public
// topics (query requests, proposals) stay in the default partition,
// where any DDS application finds them without configuration. A store's
// query replies are Robot-scope: written in its robot's partition, which
// only that robot may write (issue 22 §3).
enum class Scope { Robot, Public };

struct TopicSpec {
  const char* name;     // the DDS topic name
  const char* type;     // the IDL type name, as every DDS implementation registers it
  const char* profile;  // data_writer / data_reader profile in config/wpca_qos.xml
  Scope scope = Scope::Robot;
};

inline constexpr TopicSpec kDepthFrames{"wpca/depth_frames", "wpca::msg::DepthFrame", "wpca.frames"};
inline constexpr TopicSpec kWpSets{"wpca/wp_sets", "wpca::msg::WpSet", "wpca.frames"};
inline constexpr TopicSpec kBeliefs{"wpca/beliefs", "wpca::msg::Belief", "wpca.beliefs"};
inline constexpr TopicSpec kBeliefUpdates{"wpca/belief_updates", "wpca::msg::BeliefUpdate", "wpca.state"};
// Beliefs other participants propose (fleet sharing, tools): validated, then merged.
inline constexpr TopicSpec kBeliefProposals{"wpca/belief_proposals", "wpca::msg::Belief", "wpca.requests", Scope::Public};
inline constexpr TopicSpec kQueryRequests{"wpca/query_requests", "wpca::msg::ShapeQueryRequest", "wpca.requests", Scope::Public};
inline constexpr TopicSpec kQueryReplies{"wpca/query_replies", "wpca::msg::ShapeQueryReply", "wpca.requests", Scope::Robot};
inline constexpr TopicSpec kActions{"wpca/actions", "wpca::msg::Action", "wpca.state"};
inline constexpr TopicSpec kActionResults{"wpca/action_results", "wpca::msg::ActionResult", "wpca.state"};
inline constexpr TopicSpec kPlanStatus{"wpca/plan_status", "wpca::msg::PlanStatus", "wpca.state"};
inline constexpr TopicSpec kServices{"wpca/services", "wpca::msg::ServiceAnnouncement", "wpca.state"};
// Fleet sharing (issue 10, thesis §5.5): each robot's status once a second,
// and belief sets requested from a peer, sent in chunks with credit-based flow control.
inline constexpr TopicSpec kFleet{"wpca/fleet", "wpca::msg::RobotStatus", "wpca.state"};
inline constexpr TopicSpec kBeliefSetRequests{"wpca/belief_set_requests", "wpca::msg::BeliefSetRequest", "wpca.requests"};
inline constexpr TopicSpec kBeliefSetChunks{"wpca/belief_set_chunks", "wpca::msg::BeliefSetChunk", "wpca.transfer"};
inline constexpr TopicSpec kBeliefSetAcks{"wpca/belief_set_acks", "wpca::msg::BeliefSetAck", "wpca.requests"};

// The partition a robot writes in, and the one a fleet reader reads.
inline constexpr const char* kPartitionPrefix = "wpca/";
inline constexpr const char* kFleetPartition = "wpca/*";

// The environment variable that names another QoS profile file.
inline constexpr const char* kQosFileEnv = "WPCA_QOS";
inline constexpr const char* kQosFileBesideBinaries = "share/wpca/wpca_qos.xml";

}  // namespace wpca::dds
