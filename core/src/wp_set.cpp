#include "wpca/core/wp_set.hpp"

namespace wpca::wp {

const char* status_name(Status s) {
  switch (s) {
    case Status::Ok: return "ok";
    case Status::EmptyFrame: return "empty frame (no valid depth)";
    case Status::NoPlanes: return "no planes found";
    case Status::NoFloor: return "no floor found";
  }
  return "?";
}

const char* corner_kind_name(geom::CornerKind k) {
  switch (k) {
    case geom::CornerKind::Unknown: return "unknown";
    case geom::CornerKind::Concave: return "concave";
    case geom::CornerKind::Convex: return "convex";
  }
  return "?";
}

}  // namespace wpca::wp
