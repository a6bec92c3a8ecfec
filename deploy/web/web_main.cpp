#include "deploy/web/web_node.hpp"

int main(int argc, char** argv) { return brids::dds::RunNode<brids::web::WebNode>(argc, argv); }
