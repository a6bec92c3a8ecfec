#include "deploy/recorder/recorder_node.hpp"

int main(int argc, char** argv) {
  return brids::dds::RunNode<brids::record::RecorderNode>(argc, argv);
}
