#include "bridge/emulator/emulator_node.hpp"

int main(int argc, char** argv) {
  return brids::dds::RunNode<brids::bridge::emulator::EmulatorNode>(argc, argv);
}
