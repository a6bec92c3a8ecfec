#include "coordinator/node/coordinator_node.hpp"

int main(int argc, char** argv) {
  brids::coordinator::KeepFreedHeap();  // it merges after every episode
  return brids::dds::RunNode<brids::coordinator::CoordinatorNode>(argc, argv);
}
