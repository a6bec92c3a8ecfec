#include "perception/node/tracker_node.hpp"

int main(int argc, char** argv) {
  return brids::dds::RunNode<brids::perception::TrackerNode>(argc, argv);
}
