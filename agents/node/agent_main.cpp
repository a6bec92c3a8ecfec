#include "agents/node/agent_host.hpp"

int main(int argc, char** argv) {
  return brids::dds::RunNode<brids::agents::AgentHost>(argc, argv);
}
