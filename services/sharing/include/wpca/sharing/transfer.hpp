#pragma once
// Fleet belief-set exchange, the logic half (thesis §5.5: "it acquires the
// belief set from robot A"; issue 10 §2, §4): a peer's belief set travels in
// bounded chunks, is reassembled in order, is sent under a credit window, and
// is validated as foreign input before BeliefStore::adopt sees it. Pure C++:
// the DDS request/reply adapter (services/nodes) is a thin layer on this.
//
// One transfer: the sender split()s its set, a SendWindow says which chunks
// may go out, the receiver add()s each chunk to an Assembler and
// acknowledges next_expected() (cumulative); when complete() it take()s the
// beliefs, validate_set()s them against the partition they arrived in and
// adopts them. A peer that falls silent: expired() turns true, and abort()
// drops what arrived and returns the log line; the store was never touched.

#include <chrono>
#include <cstddef>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "wpca/beliefs/belief.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/core/expected.hpp"

namespace wpca::sharing {

using beliefs::Belief;
using beliefs::Status;  // Expected<std::monostate>

// ---- chunks ---------------------------------------------------------------------

struct Chunk {
  std::size_t index = 0;          // 0 .. count-1
  std::size_t count = 0;          // chunks in this transfer
  std::size_t total_beliefs = 0;  // beliefs in this transfer (all chunks)
  std::vector<Belief> beliefs;    // in the set's order
  friend bool operator==(const Chunk&, const Chunk&) = default;
};

// What a belief counts for against a chunk's byte bound: an estimate of its
// CDR size (wpca::msg::Belief) plus an IMAGE2's pixels: fixed fields
// (kBeliefOverheadBytes), 8 bytes a double, 4 a child id, the strings' bytes.
inline constexpr std::size_t kBeliefOverheadBytes = 96;
[[nodiscard]] std::size_t encoded_size(const Belief& belief);

// Consecutive runs of at most beliefs_per_chunk beliefs and at most
// max_chunk_bytes (encoded_size summed); a belief larger than max_chunk_bytes
// on its own is a chunk of its own. An empty set is one empty chunk (the
// receiver still learns that it is complete). beliefs_per_chunk 0 counts as 1.
[[nodiscard]] std::vector<Chunk> split(const std::vector<Belief>& set, std::size_t beliefs_per_chunk, std::size_t max_chunk_bytes);

// ---- the receiver ------------------------------------------------------------------

struct AssemblerLimits {
  std::size_t max_chunks = 65536;
  std::size_t max_beliefs = 1u << 20;  // BeliefStore::adopt's default bound (a store holds 100k+ beliefs)
  std::chrono::steady_clock::duration timeout = std::chrono::seconds(10);  // silence before expired()
};

// Reassembles one transfer from one peer. The first chunk fixes count and
// total_beliefs; later chunks must agree. A chunk that arrives again with the
// same content is accepted and changes nothing (DDS may redeliver); with
// other content it is an error. No chunk is applied anywhere until take().
class Assembler {
 public:
  using Clock = std::chrono::steady_clock;

  explicit Assembler(std::string peer, AssemblerLimits limits = {}, Clock::time_point started = Clock::now());

  // Errors name the chunk and the field: "transfer from 'bob': chunk 7: index 7 is out of range (count 5)".
  [[nodiscard]] Status add(const Chunk& chunk, Clock::time_point now);
  [[nodiscard]] Status add(const Chunk& chunk) { return add(chunk, Clock::now()); }

  [[nodiscard]] bool complete() const;
  // The beliefs in order, once complete (an Error before, or after an abort
  // or a take: a transfer is taken once).
  [[nodiscard]] Expected<std::vector<Belief>> take();

  [[nodiscard]] std::vector<std::size_t> missing() const;  // indexes not received yet (all of 0..count-1 once count is known; empty before)
  [[nodiscard]] std::size_t received() const;              // distinct chunks received
  [[nodiscard]] std::size_t received_beliefs() const;
  [[nodiscard]] std::size_t next_expected() const;         // the cumulative acknowledgement: the first index not received
  [[nodiscard]] std::size_t count() const { return count_; }  // 0 until the first chunk
  [[nodiscard]] const std::string& peer() const { return peer_; }

  // No chunk for limits.timeout (since the start or the last chunk) and not complete.
  [[nodiscard]] bool expired(Clock::time_point now) const;
  // Drops every chunk (nothing was adopted) and returns the log line, e.g.
  // "transfer from 'bob' rolled back (peer silent for 10 s): 3 of 5 chunks, 30 of 47 beliefs; missing chunks 3, 4".
  std::string abort(std::string_view reason);
  [[nodiscard]] bool aborted() const { return aborted_; }
  [[nodiscard]] std::string describe() const;  // "3 of 5 chunks, 30 of 47 beliefs; missing chunks 3, 4"

 private:
  std::string peer_;
  AssemblerLimits limits_;
  Clock::time_point last_activity_;
  std::size_t count_ = 0, total_ = 0, beliefs_ = 0;
  std::map<std::size_t, std::vector<Belief>> chunks_;
  bool aborted_ = false, taken_ = false;
};

// ---- the sender ------------------------------------------------------------------------

// Credit-based flow control: at most `window` chunks sent and not yet
// acknowledged. acked(n) is cumulative (chunks 0..n-1 arrived), as the
// Assembler's next_expected() reports it.
class SendWindow {
 public:
  SendWindow(std::size_t count, std::size_t window);  // window 0 counts as 1

  // The chunks that may be sent now (in order); they count as sent.
  [[nodiscard]] std::vector<std::size_t> ready();
  // A stale acknowledgement (below an earlier one) is ignored; one beyond
  // what was sent is the receiver's error and changes nothing.
  [[nodiscard]] Status acked(std::size_t next_expected);
  // After a timeout without acknowledgement: the unacknowledged chunks are
  // sent again by the next ready().
  void rewind();

  [[nodiscard]] bool done() const { return acked_ == count_; }
  [[nodiscard]] std::size_t in_flight() const { return sent_ - acked_; }
  [[nodiscard]] std::size_t next_expected() const { return acked_; }
  [[nodiscard]] std::size_t count() const { return count_; }
  [[nodiscard]] std::size_t window() const { return window_; }

 private:
  std::size_t count_, window_, sent_ = 0, acked_ = 0;
};

// ---- validation of foreign beliefs ----------------------------------------------------------

// beliefs::check_foreign (finite numbers, sizes for the type, bounds, the
// WP and its structure, the image) and the partition: the belief's
// source_robot is the peer whose partition it arrived in, unless the peer
// itself adopted it (provenance.source_id != 0: relayed; its source_robot
// names its origin). Messages name the belief id and the field.
[[nodiscard]] Status validate_foreign(const Belief& belief, std::string_view partition_robot);

// Every belief, unique ids, at most max_beliefs.
[[nodiscard]] Status validate_set(const std::vector<Belief>& set, std::string_view partition_robot, std::size_t max_beliefs = 1u << 20);

}  // namespace wpca::sharing
