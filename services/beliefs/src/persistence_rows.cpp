// A belief as a row of the `beliefs` table: the one SQLite conversion of a
// Belief. Its value and uncertainty are stored in their flat layout
// (belief_values.hpp, the IDL's), as BLOBs of little-endian doubles.
#include "persistence_impl.hpp"

namespace wpca::beliefs {

using namespace db;

BeliefDb::Result BeliefDb::Impl::bind_belief(const Belief& b) const {
  if (!b.provenance.transform.empty() && b.provenance.transform.size() != 16)
    return store_error(ErrorCode::Invalid, path,
                       fmt::format("belief {}: provenance.transform has {} numbers, not 0 or 16 (4x4 row-major)", b.id, b.provenance.transform.size()));
  sqlite3_stmt* s = upsert.get();
  int rc = SQLITE_OK;
  auto ok = [&](int r) {
    if (rc == SQLITE_OK) rc = r;
  };
  ok(sqlite3_bind_int64(s, 2, b.id));
  ok(sqlite3_bind_int(s, 3, static_cast<int>(b.type)));
  ok(bind_text(s, 4, b.name));
  ok(bind_vector(s, 5, b.flat_value()));  // the flat layout (belief_values.hpp), as on the wire
  ok(bind_vector(s, 6, b.flat_sigma()));
  ok(sqlite3_bind_int64(s, 7, b.parent));
  ok(bind_vector(s, 8, b.children));
  ok(bind_text(s, 9, b.wp));
  ok(bind_text(s, 10, b.source_robot));
  ok(sqlite3_bind_int64(s, 11, b.revision));
  ok(sqlite3_bind_int64(s, 12, b.observations));
  ok(sqlite3_bind_int(s, 13, static_cast<int>(b.frame)));
  ok(bind_u64(s, 14, b.first_seq));
  ok(bind_u64(s, 15, b.last_seq));
  ok(bind_vector(s, 16, b.image));
  ok(sqlite3_bind_int64(s, 17, b.provenance.source_id));
  ok(sqlite3_bind_int64(s, 18, b.provenance.source_revision));
  ok(bind_vector(s, 19, b.provenance.transform));
  ok(sqlite3_bind_double(s, 20, b.provenance.transform_sigma_m));
  ok(sqlite3_bind_double(s, 21, b.provenance.transform_sigma_rad));
  const std::string contributors = fmt::format("{}", fmt::join(b.contributors, "\n"));  // origins ("robot#id") hold no newline
  ok(sqlite3_bind_text64(s, 22, contributors.data(), contributors.size(), SQLITE_TRANSIENT, SQLITE_UTF8));  // a local: copied
  if (rc != SQLITE_OK) return error(fmt::format("cannot bind belief {}", b.id), rc);
  return std::monostate{};
}


Expected<Belief> BeliefDb::Impl::read_belief(sqlite3_stmt* s) const {
  Belief b;
  b.id = column_u32(s, 0);
  const auto type = sqlite3_column_int64(s, 1);
  const auto frame = sqlite3_column_int64(s, 11);
  if (type < 0 || type >= kBeliefTypeCount || (frame != 0 && frame != 1))
    return store_error(ErrorCode::Parse, path, fmt::format("belief {} has a bad type {} or frame {}", b.id, type, frame));
  b.type = static_cast<BeliefType>(type);
  b.name = column_text(s, 2);
  b.parent = column_u32(s, 5);
  b.wp = column_text(s, 7);
  b.source_robot = column_text(s, 8);
  b.revision = column_u32(s, 9);
  b.observations = column_u32(s, 10);
  b.frame = static_cast<Frame>(frame);
  b.first_seq = column_u64(s, 12);
  b.last_seq = column_u64(s, 13);
  std::vector<double> value, uncertainty;
  if (!column_vector(s, 3, value) || !column_vector(s, 4, uncertainty) || !column_vector(s, 6, b.children) ||
      !column_vector(s, 14, b.image) || !column_vector(s, 17, b.provenance.transform))
    return store_error(ErrorCode::Parse, path, fmt::format("belief {} has a BLOB of a bad length", b.id));
  b.set_flat_value(std::move(value));
  b.set_flat_sigma(std::move(uncertainty));
  b.provenance.source_id = column_u32(s, 15);
  b.provenance.source_revision = column_u32(s, 16);
  b.provenance.transform_sigma_m = sqlite3_column_double(s, 18);
  b.provenance.transform_sigma_rad = sqlite3_column_double(s, 19);
  const std::string contributors = column_text(s, 20);
  for (std::string_view rest = contributors; !rest.empty();) {
    const std::size_t end = rest.find('\n');
    b.contributors.emplace_back(rest.substr(0, end));
    rest = end == std::string_view::npos ? std::string_view{} : rest.substr(end + 1);
  }
  return b;
}


}  // namespace wpca::beliefs
