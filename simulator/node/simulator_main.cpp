#include "simulator/node/simulator_node.hpp"

int main(int argc, char** argv) {
  return brids::dds::RunNode<brids::sim::SimulatorNode>(argc, argv);
}
