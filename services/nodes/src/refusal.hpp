#pragma once
// Why DDS Security may keep a participant apart from the others (issue 22
// §5): a sentence for the "nobody answered" errors of the query client and
// the fleet observer, naming the likely cause instead of a bare timeout. The
// member's own facts (fleet.json: revoked, certificate dates) come first.

#include <string>

#include "wpca/dds/participant.hpp"

namespace wpca::nodes {

// What is wrong with `member`'s own entry in the fleet folder `fleet_dir`
// (not in fleet.json, revoked, certificate expired or not yet valid), as a
// sentence; empty when nothing is (or the folder cannot be read).
[[nodiscard]] std::string local_security_problem(const std::string& fleet_dir, const std::string& member);

// The sentence for these counts; empty when every count is 0. `fleet_dir`
// and `member`: this participant's DDS Security identity (empty: none).
[[nodiscard]] std::string refusal_sentence(const dds::Participant::RefusedPeers& refused, const std::string& fleet_dir,
                                           const std::string& member);

// The sentence for `participant` now: empty when DDS Security kept no
// discovered participant from it, the message stays as it was.
[[nodiscard]] std::string refusal_hint(const dds::Participant& participant);

// "; " + refusal_hint, or "" (to append to an error message).
[[nodiscard]] std::string with_refusal_hint(const dds::Participant& participant);

}  // namespace wpca::nodes
