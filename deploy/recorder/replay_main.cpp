#include "deploy/recorder/replay_node.hpp"

int main(int argc, char** argv) {
  return brids::dds::RunNode<brids::record::ReplayNode>(argc, argv);
}
