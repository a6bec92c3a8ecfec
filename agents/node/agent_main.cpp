#include "agents/node/agent_node.hpp"

int main(int argc, char** argv) {
  return brids::dds::RunNode<brids::agents::AgentNode>(argc, argv);
}
