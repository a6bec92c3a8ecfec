#include "bridge/node/bridge_node.hpp"

int main(int argc, char** argv) {
  return brids::dds::RunNode<brids::bridge::BridgeNode>(argc, argv);
}
