// A shape-query client over DDS (`wpca query`, `wpca beliefs`, the tests):
// wpca/query_requests out (default partition), wpca/query_replies in, read in
// the partition of the robot asked (wpca/<robot>, or wpca/* for any store),
// correlated by client id and request id. A reply is bound to its writer by
// the fleet's ownership rule: its `robot` must be the robot of the partition
// its writer writes in, else it is dropped and logged (issue 22 §3). Both
// topics are volatile, so nothing is sent before a store's endpoints have
// matched ours.
#include <atomic>
#include <map>

#include <fmt/format.h>
#include <unistd.h>

#include "common.hpp"
#include "convert.hpp"
#include "refusal.hpp"
#include "wpca/nodes/query_client.hpp"

namespace wpca::nodes {

namespace {
const char* query_error_name(msg::QueryError e) {
  switch (e) {
    case msg::QUERY_OK: return "QUERY_OK";
    case msg::QUERY_SYNTAX: return "QUERY_SYNTAX";
    case msg::QUERY_UNKNOWN_NAME: return "QUERY_UNKNOWN_NAME";
    case msg::QUERY_UNSUPPORTED: return "QUERY_UNSUPPORTED";
    case msg::QUERY_UNKNOWN_ROBOT: return "QUERY_UNKNOWN_ROBOT";
  }
  return "QUERY_?";
}
std::atomic<std::uint32_t> client_counter{0};
}  // namespace

struct QueryClient::Impl {
  std::unique_ptr<dds::Participant> participant;
  eprosima::fastdds::dds::DataWriter* requests = nullptr;
  std::map<std::string, eprosima::fastdds::dds::DataReader*> replies;  // by robot asked ("": any, wpca/*)
  std::string client_id;
  std::size_t forged = 0;  // replies dropped by the ownership rule

  Expected<eprosima::fastdds::dds::DataReader*> replies_of(const std::string& robot) {
    if (auto it = replies.find(robot); it != replies.end()) return it->second;
    auto r = robot.empty() ? participant->fleet_reader<msg::ShapeQueryReplyPubSubType>(dds::kQueryReplies)
                           : participant->robot_reader<msg::ShapeQueryReplyPubSubType>(dds::kQueryReplies, robot);
    if (!r) return r.error();
    replies.emplace(robot, *r);
    return *r;
  }
  std::uint64_t next_request = 1;
};

QueryClient::QueryClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
QueryClient::~QueryClient() { impl_->participant.reset(); }

Expected<std::unique_ptr<QueryClient>> QueryClient::create(int domain_id, std::string client_id) {
  auto impl = std::make_unique<Impl>();
  impl->client_id = client_id.empty() ? fmt::format("wpca-query-{}-{}", ::getpid(), client_counter++) : std::move(client_id);
  auto participant = dds::Participant::create(domain_id, impl->client_id);
  if (!participant) {
    // DDS Security refused this member itself: say what its fleet folder knows of it first.
    if (const auto security = dds::current_security())
      if (auto local = local_security_problem(security->fleet_dir, dds::security_member("")); !local.empty())
        return Error{participant.error().code, participant.error().message + ": " + local};
    return participant.error();
  }
  impl->participant = std::move(*participant);
  auto w = impl->participant->writer<msg::ShapeQueryRequestPubSubType>(dds::kQueryRequests);
  if (!w) return w.error();
  impl->requests = *w;
  if (auto r = impl->replies_of(""); !r) return r.error();  // any store's: discovery starts now
  return std::unique_ptr<QueryClient>(new QueryClient(std::move(impl)));
}

Expected<QueryReply> QueryClient::query(const std::string& text, const std::string& robot, std::chrono::milliseconds timeout,
                                        std::uint32_t max_results) {
  const int domain = impl_->participant->domain_id();
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  auto remaining = [&] {
    return std::max(std::chrono::milliseconds(0), std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()));
  };
  if (!robot.empty())
    if (auto id = dds::check_robot_id(robot); !id) return id.error();
  auto replies = impl_->replies_of(robot);
  if (!replies) return replies.error();
  // The stores whose reply writers discovery found (for a message that says which robots there are).
  auto stores_seen = [&] {
    std::string seen;
    for (const auto& r : impl_->participant->writer_robots(dds::kQueryReplies)) seen += (seen.empty() ? "" : ", ") + r;
    return seen;
  };
  // Participants DDS Security keeps from this one (issue 22 §5): the likely cause, appended; nothing when there are none.
  auto no_store = [&](const char* what) {
    const std::string seen = stores_seen();
    const std::string refused = with_refusal_hint(*impl_->participant);
    if (!robot.empty() && !seen.empty())
      return Error{ErrorCode::NotFound, fmt::format("no belief store of robot '{}' on DDS domain {} (stores seen: {}){}", robot, domain, seen, refused)};
    if (!robot.empty())
      return Error{ErrorCode::NotFound, fmt::format("no belief store of robot '{}' {} on DDS domain {} within {:.1f} s{}", robot, what, domain,
                                                    timeout.count() / 1000.0, refused)};
    return Error{ErrorCode::NotFound, fmt::format("no belief store {} on DDS domain {} within {:.1f} s{}", what, domain, timeout.count() / 1000.0, refused)};
  };
  if (!dds::wait_matched(impl_->requests, 1, remaining()) || !dds::wait_matched(*replies, 1, remaining())) return no_store("answered");
  if (text.size() > 4096) return Error{ErrorCode::Invalid, fmt::format("the query is {} characters long; at most 4096 fit a request", text.size())};
  msg::ShapeQueryRequest request;
  request.client(impl_->client_id);
  request.request_id(impl_->next_request++);
  request.robot(robot);
  request.query(text);
  request.max_results(max_results);
  if (!impl_->requests->write(&request)) return Error{ErrorCode::Io, "could not send the query request"};

  // Matched both ways on our side is not yet matched on the store's side: a
  // reply written in that gap is lost. Queries are read-only, so the request
  // goes out again (after 50 ms, doubling up to 1 s) until a reply arrives.
  const std::size_t forged_before = impl_->forged;
  std::optional<QueryReply> reply;
  auto resend_in = std::chrono::milliseconds(50);
  auto next_send = std::chrono::steady_clock::now() + resend_in;
  while (!reply && remaining().count() > 0) {
    if (std::chrono::steady_clock::now() >= next_send) {
      impl_->requests->write(&request);
      resend_in = std::min(resend_in * 2, std::chrono::milliseconds(1000));
      next_send = std::chrono::steady_clock::now() + resend_in;
    }
    (void)(*replies)->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 25'000'000));
    take_with_info<msg::ShapeQueryReply>(*replies, [&](const msg::ShapeQueryReply& r, const eprosima::fastdds::dds::SampleInfo& info) {
      if (reply || r.client().to_string() != impl_->client_id || r.request_id() != request.request_id()) return;
      // The ownership rule: only robot R's writer, in wpca/R, answers as R's store.
      const std::string claimed = r.robot().to_string();
      const std::string writer_robot = impl_->participant->sample_robot(info);
      if (writer_robot.empty() || writer_robot != claimed || (!robot.empty() && claimed != robot)) {
        ++impl_->forged;
        spdlog::warn("query: dropped a reply claiming robot '{}' from a writer in {} (the ownership rule); waiting for the store's own", claimed,
                     writer_robot.empty() ? std::string("no robot's partition") : "partition " + dds::partition_of(writer_robot));
        return;
      }
      if (r.error() == msg::QUERY_UNKNOWN_ROBOT) return;  // another robot's store (a third party's wpca/* reader): wait for ours
      QueryReply out;
      out.error = static_cast<int>(r.error());
      out.error_name = query_error_name(r.error());
      out.error_message = r.error_message().to_string();
      out.robot = r.robot().to_string();
      out.total_matches = r.total_matches();
      for (const auto& m : r.matches()) {
        auto b = from_wire(m);
        if (b) out.matches.push_back(std::move(*b));
        else spdlog::warn("query reply from {}: skipped a malformed belief: {}", out.robot, b.error().message);
      }
      reply = std::move(out);
    });
  }
  if (reply) return *reply;
  if (impl_->forged > forged_before)
    return Error{ErrorCode::NotFound, fmt::format("no authentic reply to the query on DDS domain {} within {:.1f} s ({} claimed another robot than "
                                                  "their writer's partition and were dropped)",
                                                  domain, timeout.count() / 1000.0, impl_->forged - forged_before)};
  return Error{ErrorCode::NotFound, fmt::format("no reply to the query on DDS domain {} within {:.1f} s{}", domain, timeout.count() / 1000.0,
                                                with_refusal_hint(*impl_->participant))};
}

}  // namespace wpca::nodes
