#include "perception/node/viewer_node.hpp"

int main(int argc, char** argv) {
  return brids::dds::RunNode<brids::perception::ViewerNode>(argc, argv);
}
