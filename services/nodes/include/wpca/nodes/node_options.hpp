#pragma once
// What every DDS adapter of services/nodes is started with: the DDS domain
// and the robot it belongs to (its partition, wpca/<robot_id>).

#include <string>

namespace wpca::nodes {

struct NodeOptions {
  int domain_id = 0;
  std::string robot_id = "symmbot";
};

}  // namespace wpca::nodes
