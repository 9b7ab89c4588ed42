#pragma once
// A client of the belief stores' shape queries over DDS (wpca/query_requests
// out, wpca/query_replies in, read in the partition of the robot asked, a
// reply kept only if it names its writer's robot). No DDS type appears here.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "wpca/beliefs/belief.hpp"
#include "wpca/core/expected.hpp"

namespace wpca::nodes {

struct QueryReply {
  int error = 0;  // wpca::msg::QueryError
  std::string error_name;  // "QUERY_OK", "QUERY_SYNTAX", ...
  std::string error_message;
  std::string robot;
  std::size_t total_matches = 0;
  std::vector<beliefs::Belief> matches;
};

class QueryClient {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<QueryClient>> create(int domain_id, std::string client_id = {});
  ~QueryClient();
  QueryClient(const QueryClient&) = delete;
  QueryClient& operator=(const QueryClient&) = delete;
  // Waits for a store (matched endpoints), sends, waits for the reply with
  // this client's id and request id. `robot` empty: the first store to answer.
  // When none answers and discovery found participants DDS Security keeps
  // from this one (issue 22 §5: a certificate of another fleet, revoked or
  // expired; a client without --security on a secured domain), the error
  // says so and what may be wrong; otherwise it is the plain timeout.
  [[nodiscard]] Expected<QueryReply> query(const std::string& text, const std::string& robot = {},
                                           std::chrono::milliseconds timeout = std::chrono::seconds(10), std::uint32_t max_results = 0);

  struct Impl;

 private:
  explicit QueryClient(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace wpca::nodes
