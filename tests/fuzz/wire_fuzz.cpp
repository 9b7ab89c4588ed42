// Garbage from a DDS peer (rule 5): bytes as a CDR sample of the types the
// belief store reads (WpSet, Belief proposals, ShapeQueryRequest) and the
// perception node reads (DepthFrame), through the same deserializer Fast DDS
// uses, the wire conversions and the store. No crash, no sanitizer report;
// a rejected sample leaves the store as it was.
#include <cstdint>
#include <cstdlib>
#include <string>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>

#include "convert.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/msg/wpca.h"

namespace {

template <class Msg>
bool read_sample(const std::uint8_t* data, std::size_t size, Msg& out) {
  eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(const_cast<std::uint8_t*>(data)), size);
  eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
  try {
    cdr.read_encapsulation();
    out.deserialize(cdr);
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return false;  // Fast DDS drops such a sample too
  }
  return true;
}

const wpca::beliefs::BeliefStore& base_store() {
  static const wpca::beliefs::BeliefStore store("symmbot");
  return store;
}

void check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t kind = data[0] % 4;
  ++data;
  --size;
  switch (kind) {
    case 0: {
      wpca::msg::WpSet wire;
      if (!read_sample(data, size, wire)) return 0;
      auto obs = wpca::nodes::observation_from_wire(wire);
      if (!obs) return 0;
      wpca::beliefs::BeliefStore store = base_store();
      auto report = store.revise(*obs);
      if (!report) check(store.all() == base_store().all());  // rejected: untouched
      return 0;
    }
    case 1: {
      wpca::msg::Belief wire;
      if (!read_sample(data, size, wire)) return 0;
      auto belief = wpca::nodes::from_wire(wire);
      if (!belief) return 0;
      wpca::beliefs::BeliefStore store = base_store();
      auto report = store.assert_belief(*belief, wire.robot().to_string());
      if (!report) check(store.all() == base_store().all());
      return 0;
    }
    case 2: {
      wpca::msg::ShapeQueryRequest wire;
      if (!read_sample(data, size, wire)) return 0;
      (void)base_store().query(wire.query().to_string(), wire.max_results());
      return 0;
    }
    default: {
      wpca::msg::DepthFrame wire;
      if (!read_sample(data, size, wire)) return 0;
      (void)wpca::nodes::from_wire(wire);
      return 0;
    }
  }
}
