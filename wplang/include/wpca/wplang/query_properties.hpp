#pragma once
// The properties a shape query's `where` can constrain (thesis §3.6.4,
// DESIGN §4.2): one table for the compiler, which checks a declared query,
// and the belief store, which evaluates a query sent over DDS
// (services/beliefs/src/query.cpp maps each name to what it reads).

#include <string_view>
#include <vector>

namespace wpca::lang {

struct QueryProperty {
  enum class Type {
    Direction,  // compared with perp / parallel: a VECTOR belief or a direction tuple
    Length,     // compared with < <= > >= == != and a length
    Number,     // ... and a plain number
    Point,      // == / != a point (within the store's point match distance)
    CornerKind, // == / != concave, convex or unknown
    // Called with a point, compared with < <= > >= == != and a length:
    // distance_from((x, y, z) m) <= 2 m (issue 23 §4).
    PointDistance,
  };
  std::string_view name;
  Type type;
  std::string_view doc;
};

// Besides the properties, `where` may hold one `nearest_to(POINT)` (alone or
// a conjunct of its top-level `and`): of the beliefs the rest matches, the
// one whose distance_from(POINT) is least (issue 23 §4).
inline constexpr std::string_view kNearestTo = "nearest_to";

[[nodiscard]] const std::vector<QueryProperty>& query_properties();
[[nodiscard]] const QueryProperty* find_query_property(std::string_view name);

}  // namespace wpca::lang
