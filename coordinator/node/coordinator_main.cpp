#include "coordinator/node/coordinator_node.hpp"

int main(int argc, char** argv) {
  return brids::dds::RunNode<brids::coordinator::CoordinatorNode>(argc, argv);
}
