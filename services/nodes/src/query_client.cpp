// A shape-query client over DDS (`wpca query`, `wpca beliefs`, the tests):
// wpca/query_requests out, wpca/query_replies in, correlated by client id and
// request id. Both topics are volatile, so nothing is sent before a store's
// endpoints have matched ours.
#include <atomic>
#include <set>

#include <fmt/format.h>
#include <unistd.h>

#include "common.hpp"
#include "convert.hpp"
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
  eprosima::fastdds::dds::DataReader* replies = nullptr;
  std::string client_id;
  std::uint64_t next_request = 1;
};

QueryClient::QueryClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
QueryClient::~QueryClient() { impl_->participant.reset(); }

Expected<std::unique_ptr<QueryClient>> QueryClient::create(int domain_id, std::string client_id) {
  auto impl = std::make_unique<Impl>();
  impl->client_id = client_id.empty() ? fmt::format("wpca-query-{}-{}", ::getpid(), client_counter++) : std::move(client_id);
  auto participant = dds::Participant::create(domain_id, impl->client_id);
  if (!participant) return participant.error();
  impl->participant = std::move(*participant);
  auto w = impl->participant->writer<msg::ShapeQueryRequestPubSubType>(dds::kQueryRequests);
  if (!w) return w.error();
  impl->requests = *w;
  auto r = impl->participant->reader<msg::ShapeQueryReplyPubSubType>(dds::kQueryReplies);
  if (!r) return r.error();
  impl->replies = *r;
  return std::unique_ptr<QueryClient>(new QueryClient(std::move(impl)));
}

Expected<QueryReply> QueryClient::query(const std::string& text, const std::string& robot, std::chrono::milliseconds timeout,
                                        std::uint32_t max_results) {
  const int domain = impl_->participant->domain_id();
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  auto remaining = [&] {
    return std::max(std::chrono::milliseconds(0), std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()));
  };
  if (!dds::wait_matched(impl_->requests, 1, remaining()) || !dds::wait_matched(impl_->replies, 1, remaining()))
    return Error{ErrorCode::NotFound, fmt::format("no belief store answered on DDS domain {} within {:.1f} s", domain, timeout.count() / 1000.0)};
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
  std::set<std::string> other_robots;
  std::optional<QueryReply> reply;
  auto resend_in = std::chrono::milliseconds(50);
  auto next_send = std::chrono::steady_clock::now() + resend_in;
  while (!reply && remaining().count() > 0) {
    if (std::chrono::steady_clock::now() >= next_send) {
      impl_->requests->write(&request);
      resend_in = std::min(resend_in * 2, std::chrono::milliseconds(1000));
      next_send = std::chrono::steady_clock::now() + resend_in;
    }
    take_all<msg::ShapeQueryReply>(impl_->replies, [&](const msg::ShapeQueryReply& r) {
      if (reply || r.client().to_string() != impl_->client_id || r.request_id() != request.request_id()) return;
      if (r.error() == msg::QUERY_UNKNOWN_ROBOT) {  // another robot's store: wait for ours
        other_robots.insert(r.robot().to_string());
        return;
      }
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
    }, std::min(remaining(), std::chrono::milliseconds(25)));
  }
  if (reply) return *reply;
  std::string seen;
  for (const auto& r : other_robots) seen += (seen.empty() ? "" : ", ") + r;
  if (!other_robots.empty())
    return Error{ErrorCode::NotFound, fmt::format("no belief store of robot '{}' on DDS domain {} (stores seen: {})", robot, domain, seen)};
  return Error{ErrorCode::NotFound, fmt::format("no reply to the query on DDS domain {} within {:.1f} s", domain, timeout.count() / 1000.0)};
}

}  // namespace wpca::nodes
