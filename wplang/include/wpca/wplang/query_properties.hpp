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
  };
  std::string_view name;
  Type type;
  std::string_view doc;
};

[[nodiscard]] const std::vector<QueryProperty>& query_properties();
[[nodiscard]] const QueryProperty* find_query_property(std::string_view name);

}  // namespace wpca::lang
