#include "agents/teleop/teleop_node.hpp"

int main(int argc, char** argv) {
  return brids::dds::RunNode<brids::teleop::TeleopNode>(argc, argv);
}
