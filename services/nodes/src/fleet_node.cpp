// Fleet sharing over DDS (issue 10, thesis §5.5; idl/README.md "Fleet"):
//   wpca/fleet               RobotStatus, once a second, in wpca/<robot>
//   wpca/belief_set_requests a peer asks for this robot's belief set
//   wpca/belief_set_chunks   the set, in bounded chunks (sharing::split)
//   wpca/belief_set_acks     the requester's credit (sharing::SendWindow)
// Every robot writes in its own partition and reads the fleet's (wpca/*);
// a sample whose robot field is not the robot of its writer's partition is
// dropped (the ownership rule the security issue enforces with permissions).
#include "wpca/nodes/fleet_node.hpp"

#include <atomic>
#include <charconv>
#include <condition_variable>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include <fmt/format.h>
#include <unistd.h>

#include "common.hpp"
#include "convert.hpp"
#include "refusal.hpp"
#include "wpca/security/fleet_pki.hpp"
#include "wpca/sharing/transfer.hpp"

namespace wpca::nodes {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

const char* fleet_event_name(FleetEvent::Kind kind) {
  switch (kind) {
    case FleetEvent::Kind::Joined: return "joined";
    case FleetEvent::Kind::Gone: return "gone";
    case FleetEvent::Kind::Back: return "back";
  }
  return "?";
}

namespace {
constexpr std::size_t kChunkBeliefBound = 4096;  // BeliefSetChunk.beliefs
constexpr std::size_t kImageSliceBytes = 65536;  // BeliefImage.rgb
constexpr std::size_t kImageMaxBytes = 6291456;  // BeliefImage.total_bytes (2048 x 1024 RGB)
constexpr std::size_t kTransferImageBytes = 64u << 20;  // every image of one transfer together

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// BeliefSetRequest.images_known: "id:revision:bytes" per line, as many as fit.
constexpr std::size_t kImagesKnownBound = 1024;
std::string encode_images_known(const std::map<beliefs::BeliefId, KnownImage>& known) {
  std::string out;
  for (const auto& [id, k] : known) {
    if (!k.rgb) continue;
    std::string line = fmt::format("{}:{}:{}\n", id, k.revision, k.rgb->size());
    if (out.size() + line.size() > kImagesKnownBound) break;  // the rest is sent again: slower, never wrong
    out += line;
  }
  return out;
}

struct ImageKey {
  std::uint32_t revision = 0;
  std::size_t bytes = 0;
};
// A requester's list; a malformed line is ignored (its pixels are then sent, as without the list).
std::map<beliefs::BeliefId, ImageKey> decode_images_known(std::string_view text) {
  std::map<beliefs::BeliefId, ImageKey> out;
  while (!text.empty()) {
    const std::size_t end = std::min(text.find('\n'), text.size());
    const std::string_view line = text.substr(0, end);
    text.remove_prefix(std::min(end + 1, text.size()));
    beliefs::BeliefId id = 0;
    ImageKey key;
    const char* p = line.data();
    const char* const last = line.data() + line.size();
    auto r = std::from_chars(p, last, id);
    if (r.ec != std::errc{} || r.ptr == last || *r.ptr != ':') continue;
    r = std::from_chars(r.ptr + 1, last, key.revision);
    if (r.ec != std::errc{} || r.ptr == last || *r.ptr != ':') continue;
    r = std::from_chars(r.ptr + 1, last, key.bytes);
    if (r.ec != std::errc{} || r.ptr != last) continue;
    out[id] = key;
  }
  return out;
}

std::string host_name() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof(buf) - 1) != 0) return {};
  return buf;
}

}  // namespace

struct FleetNode::Impl {
  std::unique_ptr<dds::Participant> participant;
  std::string robot;  // empty: an observer
  FleetOptions options;
  Provider provider;
  std::function<void(const FleetEvent&)> on_event;

  fdds::DataWriter *status_out = nullptr, *requests_out = nullptr, *chunks_out = nullptr, *acks_out = nullptr;
  fdds::DataReader *status_in = nullptr, *requests_in = nullptr, *chunks_in = nullptr, *acks_in = nullptr;

  std::atomic<bool> stop{false};
  std::thread worker;
  std::atomic<std::size_t> drops{0}, served{0};

  // Peers.
  struct Peer {
    PeerInfo info;
    Clock::time_point heard;
  };
  mutable std::mutex peers_mutex;
  std::map<std::string, Peer> peers;

  // This robot's heartbeat.
  std::mutex state_mutex;
  RobotState state;
  std::uint64_t heartbeat = 0;

  // Transfers served: (requester, request id) -> what is left to send.
  // The chunks stay library beliefs until they are sent: each goes out
  // through one reused message (a wire Belief is ~1.5 kB of bounded strings:
  // building every chunk up front cost more than sending them).
  struct Outgoing {
    std::string requester;
    std::uint64_t request_id = 0;
    std::vector<sharing::Chunk> pieces;
    // The image slices, after the beliefs' chunks: chunk pieces.size() + i carries slices[i].
    struct Slice {
      beliefs::BeliefId id = 0;
      std::shared_ptr<const std::vector<std::uint8_t>> rgb;
      std::size_t offset = 0, length = 0;
    };
    std::vector<Slice> slices;
    std::optional<Error> error;  // the query failed: one chunk that says why
    bool world_frame_known = false;
    sharing::SendWindow window;
    Clock::time_point progress;
    [[nodiscard]] std::size_t count() const { return error ? 1 : pieces.size() + slices.size(); }
  };
  msg::BeliefSetChunk scratch;   // the chunk being sent
  msg::BeliefSetChunk incoming;  // the chunk being received (fetch)
  std::map<std::pair<std::string, std::uint64_t>, Outgoing> outgoing;

  // One fetch at a time.
  std::mutex fetch_mutex;
  std::uint64_t next_request = 1;

  bool owned(const std::string& claimed, const fdds::SampleInfo& info, const char* topic) {
    const std::string writer_robot = participant->sample_robot(info);
    if (!writer_robot.empty() && writer_robot == claimed) return true;
    ++drops;
    spdlog::warn("fleet: dropped a {} sample claiming robot '{}' from a writer in {} (the ownership rule)", topic, claimed,
                 writer_robot.empty() ? std::string("no robot's partition") : "partition " + dds::partition_of(writer_robot));
    return false;
  }

  void event(FleetEvent::Kind kind, const std::string& peer, std::string detail = {}) {
    spdlog::info("fleet: {} {}{}", peer, fleet_event_name(kind), detail.empty() ? "" : " (" + detail + ")");
    if (on_event) on_event(FleetEvent{kind, peer, std::move(detail)});
  }

  void publish_status() {
    msg::RobotStatus s;
    {
      std::scoped_lock lock(state_mutex);
      s.robot(robot);
      s.pid(static_cast<std::uint32_t>(::getpid()));
      s.host(host_name().substr(0, 64));
      s.stamp_s(std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
      s.heartbeat(++heartbeat);
      s.program(state.program.substr(0, 256));
      s.goal(state.goal.substr(0, 64));
      s.plan(state.plan.substr(0, 64));
      s.state(state.state.substr(0, 64));
      s.last_cycle(state.last_cycle);
      s.belief_count(static_cast<std::uint32_t>(state.belief_count));
      s.world_frame_known(state.world_frame_known);
      s.done(state.done);
      s.message(state.message.substr(0, 256));
    }
    status_out->write(&s);
  }

  void read_status() {
    take_with_info<msg::RobotStatus>(status_in, [&](const msg::RobotStatus& s, const fdds::SampleInfo& info) {
      const std::string who = s.robot().to_string();
      if (who == robot || !owned(who, info, dds::kFleet.name)) return;
      std::optional<FleetEvent::Kind> kind;
      std::string detail;
      {
        std::scoped_lock lock(peers_mutex);
        auto [it, fresh] = peers.try_emplace(who);
        Peer& p = it->second;
        if (fresh) {
          kind = FleetEvent::Kind::Joined;
        } else if (!p.info.alive) {
          kind = FleetEvent::Kind::Back;
          ++p.info.comebacks;
          p.info.last_outage_s = seconds(Clock::now() - p.heard);
          detail = fmt::format("after {:.1f} s", p.info.last_outage_s);
        }
        p.heard = Clock::now();
        p.info.robot = who;
        p.info.alive = true;
        p.info.silent_s = 0;
        p.info.pid = s.pid();
        p.info.host = s.host().to_string();
        p.info.heartbeat = s.heartbeat();
        p.info.state = RobotState{s.program().to_string(), s.goal().to_string(), s.plan().to_string(), s.state().to_string(), s.last_cycle(),
                                  s.belief_count(), s.world_frame_known(), s.done(), s.message().to_string()};
      }
      if (kind) event(*kind, who, detail);
    });
  }

  void check_liveness() {
    std::vector<std::pair<std::string, double>> gone;
    {
      std::scoped_lock lock(peers_mutex);
      for (auto& [name, p] : peers) {
        p.info.silent_s = seconds(Clock::now() - p.heard);
        if (p.info.alive && Clock::now() - p.heard > options.gone_after) {
          p.info.alive = false;
          p.info.gone_silent_s = p.info.silent_s;
          gone.emplace_back(name, p.info.silent_s);
        }
      }
    }
    for (const auto& [name, silent] : gone) event(FleetEvent::Kind::Gone, name, fmt::format("silent for {:.1f} s", silent));
  }

  // --- serving --------------------------------------------------------------

  void serve(const msg::BeliefSetRequest& r) {
    const std::string requester = r.requester().to_string();
    const auto key = std::make_pair(requester, r.request_id());
    if (auto it = outgoing.find(key); it != outgoing.end()) {
      // Repeated: the requester heard nothing (its chunk reader had not
      // matched our writer yet when the first chunks went out): send again.
      it->second.window.rewind();
      it->second.progress = Clock::now();
      return;
    }
    const std::size_t per_chunk = std::clamp<std::size_t>(r.beliefs_per_chunk() ? r.beliefs_per_chunk() : options.beliefs_per_chunk, 1, kChunkBeliefBound);
    const std::size_t window = std::max<std::size_t>(1, r.window() ? r.window() : options.window);
    Outgoing out{requester, r.request_id(), {}, {}, std::nullopt, world_frame_known(), sharing::SendWindow(0, window), Clock::now()};
    Expected<std::vector<beliefs::Belief>> set = provider ? provider(r.query().to_string())
                                                         : Expected<std::vector<beliefs::Belief>>(Error{ErrorCode::Unsupported, "this robot serves no beliefs"});
    if (!set) {
      out.error = set.error();
    } else {
      if (!r.with_images()) {
        for (auto& b : *set) b.image.clear();
      } else if (r.images_known().size() > 0) {
        // Pixels the requester holds at this revision are not sent again (issue 22 §1).
        const auto known = decode_images_known(r.images_known().to_string());
        for (auto& b : *set)
          if (auto it = known.find(b.id); !b.image.empty() && it != known.end() && it->second.revision == b.revision && it->second.bytes == b.image.size())
            b.image.clear();
      }
      // The pixels leave the beliefs and follow them in slices.
      for (auto& b : *set) {
        if (b.image.empty()) continue;
        auto rgb = std::make_shared<const std::vector<std::uint8_t>>(std::move(b.image));
        b.image.clear();
        for (std::size_t at = 0; at < rgb->size(); at += kImageSliceBytes)
          out.slices.push_back({b.id, rgb, at, std::min(kImageSliceBytes, rgb->size() - at)});
      }
      out.pieces = sharing::split(*set, per_chunk, options.max_chunk_bytes);  // an empty set is one empty chunk
      const std::size_t count = out.pieces.size() + out.slices.size();
      for (auto& piece : out.pieces) piece.count = count;
    }
    out.window = sharing::SendWindow(out.count(), window);
    spdlog::info("fleet: serving {} belief(s) in {} chunk(s) to {} (request {}, query '{}')", set ? set->size() : 0, out.count(), requester,
                 r.request_id(), r.query().to_string());
    outgoing.emplace(key, std::move(out));
  }

  bool world_frame_known() {
    std::scoped_lock lock(state_mutex);
    return state.world_frame_known;
  }

  void send(const Outgoing& o, std::size_t i) {
    msg::BeliefSetChunk& c = scratch;
    c.robot(robot);
    c.requester(o.requester);
    c.request_id(o.request_id);
    c.beliefs().clear();  // keeps the capacity
    c.images().clear();
    if (o.error) {
      c.error(query_error(o.error->code));
      c.error_message(o.error->message.substr(0, 1024));
      c.index(0);
      c.count(0);
      c.total_beliefs(0);
    } else {
      c.error(msg::QUERY_OK);
      c.error_message("");
      c.index(static_cast<std::uint32_t>(i));
      c.count(static_cast<std::uint32_t>(o.count()));
      c.world_frame_known(o.world_frame_known);
      if (i < o.pieces.size()) {
        const sharing::Chunk& piece = o.pieces[i];
        c.total_beliefs(static_cast<std::uint32_t>(piece.total_beliefs));
        for (const auto& b : piece.beliefs) c.beliefs().push_back(to_wire(b, robot));
      } else {
        const Outgoing::Slice& slice = o.slices[i - o.pieces.size()];
        c.total_beliefs(static_cast<std::uint32_t>(o.pieces.front().total_beliefs));
        msg::BeliefImage image;
        image.id(slice.id);
        image.offset(static_cast<std::uint32_t>(slice.offset));
        image.total_bytes(static_cast<std::uint32_t>(slice.rgb->size()));
        const auto from = slice.rgb->begin() + static_cast<std::ptrdiff_t>(slice.offset);
        image.rgb().assign(from, from + static_cast<std::ptrdiff_t>(slice.length));
        c.images().push_back(std::move(image));
      }
    }
    chunks_out->write(&c);
  }

  void send_ready() {
    for (auto it = outgoing.begin(); it != outgoing.end();) {
      Outgoing& o = it->second;
      for (const std::size_t i : o.window.ready()) send(o, i);
      if (o.window.done()) {
        ++served;
        spdlog::info("fleet: request {} of {} served ({} chunk(s))", o.request_id, o.requester, o.count());
        it = outgoing.erase(it);
      } else if (Clock::now() - o.progress > options.transfer_timeout) {
        spdlog::warn("fleet: request {} of {} given up: no acknowledgement for {:.1f} s", o.request_id, o.requester, seconds(options.transfer_timeout));
        it = outgoing.erase(it);
      } else {
        ++it;
      }
    }
  }

  void read_requests() {
    take_with_info<msg::BeliefSetRequest>(requests_in, [&](const msg::BeliefSetRequest& r, const fdds::SampleInfo& info) {
      if (r.peer().to_string() != robot) return;
      if (!owned(r.requester().to_string(), info, dds::kBeliefSetRequests.name)) return;
      serve(r);
    });
    take_with_info<msg::BeliefSetAck>(acks_in, [&](const msg::BeliefSetAck& a, const fdds::SampleInfo& info) {
      if (a.peer().to_string() != robot) return;
      if (!owned(a.requester().to_string(), info, dds::kBeliefSetAcks.name)) return;
      auto it = outgoing.find({a.requester().to_string(), a.request_id()});
      if (it == outgoing.end()) return;
      if (a.abort()) {
        spdlog::info("fleet: request {} of {} aborted by the requester", a.request_id(), a.requester().to_string());
        outgoing.erase(it);
        return;
      }
      if (auto ok = it->second.window.acked(a.next_index()); !ok) {
        spdlog::warn("fleet: request {} of {}: {}", a.request_id(), a.requester().to_string(), ok.error().message);
        return;
      }
      it->second.progress = Clock::now();
    });
  }

  void run() {
    DataWaiter waiter;
    waiter.attach(status_in);
    if (requests_in) waiter.attach(requests_in);
    if (acks_in) waiter.attach(acks_in);
    auto next_beat = Clock::now();
    while (!stop) {
      if (status_out && Clock::now() >= next_beat) {
        publish_status();
        next_beat = Clock::now() + options.heartbeat;
      }
      waiter.wait(std::chrono::milliseconds(outgoing.empty() ? 100 : 5));
      read_status();
      if (requests_in) {
        read_requests();
        send_ready();
      }
      check_liveness();
    }
  }

  // --- fetching ---------------------------------------------------------------

  void ack(const std::string& peer, std::uint64_t id, std::size_t next, bool abort) {
    msg::BeliefSetAck a;
    a.requester(robot);
    a.request_id(id);
    a.peer(peer);
    a.next_index(static_cast<std::uint32_t>(next));
    a.abort(abort);
    acks_out->write(&a);
  }

  Expected<ReceivedSet> fetch(const std::string& peer, const FetchOptions& f) {
    if (robot.empty()) return Error{ErrorCode::Unsupported, "an observer cannot fetch belief sets (start the fleet node with a robot id)"};
    if (peer == robot) return Error{ErrorCode::Invalid, fmt::format("robot '{}' cannot fetch its own belief set", robot)};
    std::scoped_lock lock(fetch_mutex);
    // The peer's endpoints: its request reader must match ours before we write.
    if (!dds::wait_matched(requests_out, 1, options.discovery_timeout) || !dds::wait_matched(chunks_in, 1, options.discovery_timeout))
      return Error{ErrorCode::Io, fmt::format("no peer serves belief sets on this domain within {:.1f} s (is '{}' running?)",
                                                   seconds(options.discovery_timeout), peer)};
    const std::uint64_t id = next_request++;
    msg::BeliefSetRequest r;
    r.requester(robot);
    r.request_id(id);
    r.peer(peer);
    r.query(f.query.substr(0, 4096));
    r.beliefs_per_chunk(static_cast<std::uint32_t>(f.beliefs_per_chunk));
    r.window(static_cast<std::uint32_t>(f.window));
    r.with_images(f.with_images);
    r.images_known(f.with_images ? encode_images_known(f.images_known) : std::string());
    const auto started = Clock::now();
    requests_out->write(&r);

    sharing::Assembler assembler(peer);
    ReceivedSet out;
    out.peer = peer;
    out.request_id = id;
    // The images as their slices arrive: the bytes, and which of them came (a redelivered slice counts once).
    struct Incoming {
      std::vector<std::uint8_t> rgb;
      std::vector<bool> have;
      std::size_t filled = 0;
    };
    std::map<std::uint32_t, Incoming> images;
    std::size_t image_bytes = 0;  // allocated for them, bounded
    auto progress = Clock::now();
    auto resent = Clock::now();
    bool taken = false;
    auto fail = [&](Error e) -> Expected<ReceivedSet> {
      ack(peer, id, assembler.next_expected(), true);
      if (taken) spdlog::warn("fleet: transfer from '{}' rejected: {}; nothing adopted", peer, e.message);
      else spdlog::warn("fleet: {}", assembler.abort(e.message));
      return e;
    };
    while (!stop) {
      if (Clock::now() - started > f.timeout)
        return fail(Error{ErrorCode::Io, fmt::format("the transfer from '{}' did not complete in {:.1f} s ({} chunk(s) received)", peer,
                                                          seconds(f.timeout), assembler.received())});
      if (Clock::now() - progress > options.transfer_timeout)
        return fail(Error{ErrorCode::Io, fmt::format("'{}' stopped sending: nothing for {:.1f} s after {} chunk(s) of {} (is it gone?)", peer,
                                                          seconds(options.transfer_timeout), assembler.received(),
                                                          assembler.count() ? std::to_string(assembler.count()) : std::string("?"))});
      // The request, or the first chunks, may have been lost to a peer still discovering us: repeat it until the first chunk.
      if (assembler.received() == 0 && Clock::now() - resent > std::chrono::milliseconds(250)) {
        requests_out->write(&r);
        resent = Clock::now();
      }
      eprosima::fastrtps::Duration_t wait(0, 50'000'000);
      if (!chunks_in->wait_for_unread_message(wait)) continue;
      std::optional<Error> bad;
      take_with_info(chunks_in, incoming, [&](const msg::BeliefSetChunk& c, const fdds::SampleInfo& info) {
        if (bad || c.requester().to_string() != robot || c.request_id() != id) return;
        if (c.robot().to_string() != peer) return;  // another peer's answer to someone
        if (!owned(c.robot().to_string(), info, dds::kBeliefSetChunks.name)) return;
        if (c.error() != msg::QUERY_OK) {
          bad = Error{ErrorCode::Invalid, fmt::format("'{}' refused the request: {}", peer, c.error_message().to_string())};
          return;
        }
        sharing::Chunk chunk;
        chunk.index = c.index();
        chunk.count = c.count();
        chunk.total_beliefs = c.total_beliefs();
        for (const auto& image : c.images()) {
          const std::size_t total = image.total_bytes(), at = image.offset(), n = image.rgb().size();
          if (total == 0 || total > kImageMaxBytes || at > total || n > total - at) {
            bad = Error{ErrorCode::Invalid, fmt::format("chunk {} of '{}': image slice of belief {} at {} (+{}) does not fit an image of {} bytes "
                                                        "(at most {})", c.index(), peer, image.id(), at, n, total, kImageMaxBytes)};
            return;
          }
          Incoming& in = images[image.id()];
          if (in.rgb.empty()) {
            if (image_bytes + total > kTransferImageBytes) {
              bad = Error{ErrorCode::Invalid, fmt::format("chunk {} of '{}': images of more than {} bytes in one transfer", c.index(), peer,
                                                          kTransferImageBytes)};
              return;
            }
            image_bytes += total;
            in.rgb.assign(total, 0);
            in.have.assign(total, false);
          }
          if (in.rgb.size() != total) {
            bad = Error{ErrorCode::Invalid, fmt::format("chunk {} of '{}': belief {}'s image is {} bytes here, {} in an earlier slice", c.index(),
                                                        peer, image.id(), total, in.rgb.size())};
            return;
          }
          std::copy(image.rgb().begin(), image.rgb().end(), in.rgb.begin() + static_cast<std::ptrdiff_t>(at));
          std::size_t fresh = 0;
          for (std::size_t k = at; k < at + n; ++k)
            if (!in.have[k]) in.have[k] = true, ++fresh;
          in.filled += fresh;
          out.bytes += fresh;  // a redelivered slice counts once
        }
        for (const auto& wb : c.beliefs()) {
          if (wb.robot().to_string() != peer) {
            bad = Error{ErrorCode::Invalid, fmt::format("chunk {} of '{}' holds belief {} of robot '{}'", c.index(), peer, wb.id(), wb.robot().to_string())};
            return;
          }
          auto b = from_wire(wb);
          if (!b) {
            bad = Error{ErrorCode::Invalid, fmt::format("chunk {} of '{}': {}", c.index(), peer, b.error().message)};
            return;
          }
          out.bytes += sharing::encoded_size(*b);
          chunk.beliefs.push_back(std::move(*b));
        }
        if (auto added = assembler.add(chunk); !added) {
          bad = Error{ErrorCode::Invalid, fmt::format("chunk {} of '{}': {}", c.index(), peer, added.error().message)};
          return;
        }
        out.world_frame_known = c.world_frame_known();
        progress = Clock::now();
      });
      if (bad) return fail(*bad);
      ack(peer, id, assembler.next_expected(), false);
      if (assembler.complete()) break;
    }
    if (stop) return fail(Error{ErrorCode::Io, "the fleet node is stopping"});
    auto set = assembler.take();
    taken = true;
    if (!set) return fail(set.error());
    for (auto& b : *set) {
      if (auto it = images.find(b.id); it != images.end()) {
        if (it->second.filled != it->second.rgb.size())
          return fail(Error{ErrorCode::Invalid, fmt::format("from '{}': the image of belief {} is incomplete ({} of {} bytes)", peer, b.id,
                                                            it->second.filled, it->second.rgb.size())});
        b.image = std::move(it->second.rgb);
        images.erase(it);
        ++out.images_received;
      } else if (f.with_images && b.type == beliefs::BeliefType::Image2 && b.image.empty()) {
        // Not sent because we hold it: the same revision, the same size (else validation names the missing pixels).
        const auto k = f.images_known.find(b.id);
        if (k != f.images_known.end() && k->second.rgb && k->second.revision == b.revision &&
            k->second.rgb->size() == b.as<beliefs::Image2Value>().rgb_bytes()) {
          b.image = *k->second.rgb;
          ++out.images_reused;
        }
      }
    }
    if (!images.empty())
      return fail(Error{ErrorCode::Invalid, fmt::format("from '{}': image slices for belief {}, which is not in the set", peer, images.begin()->first)});
    if (!f.with_images)  // asked without images: the peer withheld their pixels (issue 22 §1)
      out.images_withheld = static_cast<std::size_t>(std::erase_if(*set, [](const beliefs::Belief& b) {
        return b.type == beliefs::BeliefType::Image2 && b.image.empty() && b.as<beliefs::Image2Value>().rgb_bytes() > 0;
      }));
    if (auto ok = sharing::validate_set(*set, peer); !ok) return fail(Error{ErrorCode::Invalid, fmt::format("from '{}': {}", peer, ok.error().message)});
    out.beliefs = std::move(*set);
    out.chunks = assembler.count();
    out.seconds = seconds(Clock::now() - started);
    spdlog::info("fleet: received {} belief(s) from {} in {} chunk(s), {:.3f} s", out.beliefs.size(), peer, out.chunks, out.seconds);
    return out;
  }
};

Expected<std::unique_ptr<FleetNode>> FleetNode::start(const NodeOptions& options, const FleetOptions& fleet, Provider provider,
                                                      std::function<void(const FleetEvent&)> on_event) {
  auto impl = std::make_unique<Impl>();
  impl->robot = options.robot_id;
  impl->options = fleet;
  impl->provider = std::move(provider);
  impl->on_event = std::move(on_event);
  auto participant = dds::Participant::create(options.domain_id, impl->robot.empty() ? "wpca-fleet-observer" : "wpca-fleet", {impl->robot});
  if (!participant) return participant.error();
  impl->participant = std::move(*participant);
  auto& p = *impl->participant;
  auto status_in = p.fleet_reader<msg::RobotStatusPubSubType>(dds::kFleet);
  if (!status_in) return status_in.error();
  impl->status_in = *status_in;
  if (!impl->robot.empty()) {
    auto status_out = p.writer<msg::RobotStatusPubSubType>(dds::kFleet);
    auto requests_out = p.writer<msg::BeliefSetRequestPubSubType>(dds::kBeliefSetRequests);
    auto chunks_out = p.writer<msg::BeliefSetChunkPubSubType>(dds::kBeliefSetChunks);
    auto acks_out = p.writer<msg::BeliefSetAckPubSubType>(dds::kBeliefSetAcks);
    auto requests_in = p.fleet_reader<msg::BeliefSetRequestPubSubType>(dds::kBeliefSetRequests);
    auto chunks_in = p.fleet_reader<msg::BeliefSetChunkPubSubType>(dds::kBeliefSetChunks);
    auto acks_in = p.fleet_reader<msg::BeliefSetAckPubSubType>(dds::kBeliefSetAcks);
    for (const auto* e : {&status_out, &requests_out, &chunks_out, &acks_out})
      if (!*e) return e->error();
    for (const auto* e : {&requests_in, &chunks_in, &acks_in})
      if (!*e) return e->error();
    impl->status_out = *status_out;
    impl->requests_out = *requests_out;
    impl->chunks_out = *chunks_out;
    impl->acks_out = *acks_out;
    impl->requests_in = *requests_in;
    impl->chunks_in = *chunks_in;
    impl->acks_in = *acks_in;
  }
  Impl* raw = impl.get();
  impl->worker = std::thread([raw] { raw->run(); });
  return std::unique_ptr<FleetNode>(new FleetNode(std::move(impl)));
}

FleetNode::FleetNode(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

FleetNode::~FleetNode() {
  impl_->stop = true;
  if (impl_->worker.joinable()) impl_->worker.join();
}

void FleetNode::update(const RobotState& state) {
  std::scoped_lock lock(impl_->state_mutex);
  impl_->state = state;
}

std::vector<PeerInfo> FleetNode::peers() const {
  std::scoped_lock lock(impl_->peers_mutex);
  std::vector<PeerInfo> out;
  for (const auto& [name, p] : impl_->peers) {
    PeerInfo info = p.info;
    info.silent_s = seconds(Clock::now() - p.heard);
    out.push_back(std::move(info));
  }
  return out;
}

std::string FleetNode::refusal_hint() const { return nodes::refusal_hint(*impl_->participant); }

Expected<ReceivedSet> FleetNode::fetch(const std::string& peer, const FetchOptions& options) { return impl_->fetch(peer, options); }
std::size_t FleetNode::ownership_drops() const { return impl_->drops; }
std::size_t FleetNode::transfers_served() const { return impl_->served; }

Expected<std::string> use_discovery_server(const std::string& address) {
  auto d = dds::parse_discovery_server(address, dds::Discovery::Kind::Client);
  if (!d) return d.error();
  dds::set_discovery(*d);
  return fmt::format("{}:{}", d->host, d->port);
}

Expected<std::string> use_security(const std::string& fleet_dir, const std::string& member) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path dir = fs::absolute(fleet_dir, ec);
  auto members = security::list_members(dir);
  if (!members) return members.error();
  if (!member.empty()) {
    if (auto checked = dds::check_robot_id(member); !checked) return checked.error();
    if (auto files = security::member_files(dir, member); !files) return files.error();
  }
  const auto now = std::chrono::system_clock::now();
  for (const auto& m : *members) {
    if (!member.empty() && m.name != member) continue;
    if (m.revoked) spdlog::warn("fleet {}: member '{}' is revoked: the fleet will not let it in", dir.string(), m.name);
    else if (m.not_after < now) spdlog::warn("fleet {}: the certificate of '{}' expired at {}", dir.string(), m.name, security::iso8601(m.not_after));
    else if (m.not_after < now + std::chrono::hours(24 * 7))
      spdlog::warn("fleet {}: the certificate of '{}' expires at {} (renew: wpca fleet add)", dir.string(), m.name, security::iso8601(m.not_after));
  }
  dds::Security s;
  s.fleet_dir = dir.string();
  s.member = member;
  s.files = [dir](const std::string& name) -> Expected<dds::SecurityFiles> {
    auto f = security::member_files(dir, name);
    if (!f) return Error{f.error().code, f.error().message + fmt::format(" (add it: wpca fleet add {} {})", dir.string(), name)};
    return dds::SecurityFiles{f->identity_ca.string(), f->certificate.string(), f->private_key.string(), f->crl.string(),
                              f->permissions_ca.string(), f->governance.string(), f->permissions.string()};
  };
  dds::set_security(std::move(s));
  return fmt::format("DDS Security on: fleet {} ({} members), as {}", dir.string(), members->size(),
                     member.empty() ? "each robot's own member (tools: operator)" : "'" + member + "'");
}

void use_udp_only() { dds::set_shared_memory(false); }

struct DiscoveryServer::Impl {
  std::unique_ptr<dds::Participant> participant;
};

Expected<std::unique_ptr<DiscoveryServer>> DiscoveryServer::start(const std::string& listen_address) {
  auto d = dds::parse_discovery_server(listen_address, dds::Discovery::Kind::Server);
  if (!d) return d.error();
  const dds::Discovery before = dds::discovery();
  dds::set_discovery(*d);
  auto participant = dds::Participant::create(0, "wpca-discovery-server");
  dds::set_discovery(before);  // only this participant is the server
  if (!participant) return participant.error();
  auto impl = std::make_unique<Impl>();
  impl->participant = std::move(*participant);
  return std::unique_ptr<DiscoveryServer>(new DiscoveryServer(std::move(impl), fmt::format("{}:{}", d->host, d->port)));
}

DiscoveryServer::DiscoveryServer(std::unique_ptr<Impl> impl, std::string address) : impl_(std::move(impl)), address_(std::move(address)) {}
DiscoveryServer::~DiscoveryServer() = default;

std::size_t DiscoveryServer::clients() const {
  return impl_->participant->discovered_participants();
}

}  // namespace wpca::nodes
