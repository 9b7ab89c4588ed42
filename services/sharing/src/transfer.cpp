// Belief-set exchange between robots (thesis §5.5; transfer.hpp): chunking,
// reassembly, credit window, validation of foreign beliefs.

#include "wpca/sharing/transfer.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <set>

namespace wpca::sharing {

namespace {
Error invalid(std::string message) { return Error{ErrorCode::Invalid, std::move(message)}; }
}  // namespace

// ---- chunks ------------------------------------------------------------------------

std::size_t encoded_size(const Belief& b) {
  return kBeliefOverheadBytes + 8 * (b.flat_value().size() + b.flat_sigma().size() + b.provenance.transform.size()) + 4 * b.children.size() +
         b.name.size() + b.wp.size() + b.source_robot.size() + b.image.size();
}

std::vector<Chunk> split(const std::vector<Belief>& set, std::size_t beliefs_per_chunk, std::size_t max_chunk_bytes) {
  const std::size_t per_chunk = std::max<std::size_t>(1, beliefs_per_chunk);
  std::vector<Chunk> out;
  Chunk current;
  std::size_t bytes = 0;
  for (const Belief& b : set) {
    const std::size_t size = encoded_size(b);
    const bool full = current.beliefs.size() >= per_chunk || (!current.beliefs.empty() && bytes + size > max_chunk_bytes);
    if (full) {
      out.push_back(std::move(current));
      current = Chunk{};
      bytes = 0;
    }
    current.beliefs.push_back(b);
    bytes += size;
  }
  if (!current.beliefs.empty() || out.empty()) out.push_back(std::move(current));
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].index = i;
    out[i].count = out.size();
    out[i].total_beliefs = set.size();
  }
  return out;
}

// ---- Assembler --------------------------------------------------------------------------

Assembler::Assembler(std::string peer, AssemblerLimits limits, Clock::time_point started)
    : peer_(std::move(peer)), limits_(limits), last_activity_(started) {}

Status Assembler::add(const Chunk& c, Clock::time_point now) {
  auto fail = [&](const std::string& what) { return invalid(fmt::format("transfer from '{}': chunk {}: {}", peer_, c.index, what)); };
  if (aborted_) return fail("the transfer was rolled back; start a new one");
  if (taken_) return fail("the transfer is complete and was taken");
  if (c.count == 0) return fail("count is 0 (a transfer has at least one chunk)");
  if (c.count > limits_.max_chunks) return fail(fmt::format("count {} is more than max_chunks ({})", c.count, limits_.max_chunks));
  if (c.total_beliefs > limits_.max_beliefs)
    return fail(fmt::format("total_beliefs {} is more than max_beliefs ({})", c.total_beliefs, limits_.max_beliefs));
  if (c.index >= c.count) return fail(fmt::format("index {} is out of range (count {})", c.index, c.count));
  if (count_ != 0 && c.count != count_) return fail(fmt::format("count {} does not match the transfer's count {}", c.count, count_));
  if (count_ != 0 && c.total_beliefs != total_)
    return fail(fmt::format("total_beliefs {} does not match the transfer's total_beliefs {}", c.total_beliefs, total_));
  if (auto it = chunks_.find(c.index); it != chunks_.end()) {
    if (it->second != c.beliefs) return fail("arrived again with other beliefs than the first time");
    last_activity_ = now;
    return std::monostate{};  // a redelivery: idempotent
  }
  if (beliefs_ + c.beliefs.size() > c.total_beliefs)
    return fail(fmt::format("{} beliefs would make {} in the transfer, more than its total_beliefs {}", c.beliefs.size(),
                            beliefs_ + c.beliefs.size(), c.total_beliefs));
  // The last missing chunk must bring exactly the rest.
  if (chunks_.size() + 1 == c.count && beliefs_ + c.beliefs.size() != c.total_beliefs)
    return fail(fmt::format("the chunks hold {} beliefs, the transfer announced total_beliefs {}", beliefs_ + c.beliefs.size(), c.total_beliefs));
  count_ = c.count;
  total_ = c.total_beliefs;
  beliefs_ += c.beliefs.size();
  chunks_.emplace(c.index, c.beliefs);
  last_activity_ = now;
  return std::monostate{};
}

bool Assembler::complete() const { return !aborted_ && !taken_ && count_ != 0 && chunks_.size() == count_; }

Expected<std::vector<Belief>> Assembler::take() {
  if (aborted_) return invalid(fmt::format("transfer from '{}': rolled back, nothing to take", peer_));
  if (taken_) return invalid(fmt::format("transfer from '{}': already taken", peer_));
  if (!complete()) return invalid(fmt::format("transfer from '{}': not complete ({})", peer_, describe()));
  std::vector<Belief> out;
  out.reserve(total_);
  for (auto& [index, beliefs] : chunks_)
    for (auto& b : beliefs) out.push_back(std::move(b));
  chunks_.clear();
  taken_ = true;
  return out;
}

std::vector<std::size_t> Assembler::missing() const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < count_; ++i)
    if (!chunks_.contains(i)) out.push_back(i);
  return out;
}

std::size_t Assembler::received() const { return chunks_.size(); }
std::size_t Assembler::received_beliefs() const { return beliefs_; }

std::size_t Assembler::next_expected() const {
  std::size_t n = 0;
  while (chunks_.contains(n)) ++n;
  return n;
}

bool Assembler::expired(Clock::time_point now) const {
  return !aborted_ && !taken_ && !complete() && now - last_activity_ >= limits_.timeout;
}

std::string Assembler::describe() const {
  if (count_ == 0) return "no chunk yet";
  const auto gaps = missing();
  std::string out = fmt::format("{} of {} chunks, {} of {} beliefs", chunks_.size(), count_, beliefs_, total_);
  if (!gaps.empty()) {
    constexpr std::size_t kShown = 16;
    const std::vector<std::size_t> shown(gaps.begin(), gaps.begin() + static_cast<long>(std::min(gaps.size(), kShown)));
    out += fmt::format("; missing chunks {}{}", fmt::join(shown, ", "), gaps.size() > kShown ? fmt::format(" and {} more", gaps.size() - kShown) : "");
  }
  return out;
}

std::string Assembler::abort(std::string_view reason) {
  std::string line = fmt::format("transfer from '{}' rolled back ({}): {}; nothing adopted", peer_, reason, describe());
  chunks_.clear();
  beliefs_ = 0;
  aborted_ = true;
  return line;
}

// ---- SendWindow -----------------------------------------------------------------------------

SendWindow::SendWindow(std::size_t count, std::size_t window) : count_(count), window_(std::max<std::size_t>(1, window)) {}

std::vector<std::size_t> SendWindow::ready() {
  std::vector<std::size_t> out;
  while (sent_ < count_ && sent_ - acked_ < window_) out.push_back(sent_++);
  return out;
}

Status SendWindow::acked(std::size_t next_expected) {
  if (next_expected > sent_)
    return invalid(fmt::format("acknowledgement of {} chunks, but only {} were sent (of {})", next_expected, sent_, count_));
  acked_ = std::max(acked_, next_expected);  // a stale (reordered) acknowledgement changes nothing
  return std::monostate{};
}

void SendWindow::rewind() { sent_ = acked_; }

// ---- validation -------------------------------------------------------------------------------

Status validate_foreign(const Belief& b, std::string_view partition_robot) {
  if (auto ok = beliefs::check_foreign(b); !ok) return ok;
  if (b.source_robot.empty()) return invalid(fmt::format("belief {}: source_robot is empty (the partition is '{}')", b.id, partition_robot));
  if (b.source_robot != partition_robot && !b.provenance.adopted())
    return invalid(fmt::format("belief {}: source_robot '{}' does not match the partition '{}' it arrived in", b.id, b.source_robot, partition_robot));
  return std::monostate{};
}

Status validate_set(const std::vector<Belief>& set, std::string_view partition_robot, std::size_t max_beliefs) {
  if (set.size() > max_beliefs) return invalid(fmt::format("set from '{}': {} beliefs, more than {}", partition_robot, set.size(), max_beliefs));
  std::set<beliefs::BeliefId> ids;
  for (std::size_t i = 0; i < set.size(); ++i) {
    if (auto ok = validate_foreign(set[i], partition_robot); !ok) {
      Error e = ok.error();
      e.message = fmt::format("set from '{}': set[{}]: {}", partition_robot, i, e.message);
      return e;
    }
    if (!ids.insert(set[i].id).second)
      return invalid(fmt::format("set from '{}': set[{}]: belief {}: the id appears twice in the set", partition_robot, i, set[i].id));
  }
  return std::monostate{};
}

}  // namespace wpca::sharing
