#include "agents/formation/formation_node.hpp"

int main(int argc, char** argv) {
  return brids::dds::RunNode<brids::formation::FormationNode>(argc, argv);
}
