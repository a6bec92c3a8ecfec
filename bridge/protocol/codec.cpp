#include "bridge/protocol/codec.hpp"

#include <stdexcept>

#include "bridge/protocol/epuck1.hpp"
#include "bridge/protocol/epuck2.hpp"

namespace brids::bridge {

std::unique_ptr<RobotCodec> MakeCodec(config::RobotLink::Protocol protocol) {
  switch (protocol) {
    case config::RobotLink::EPUCK1_ASCII:
      return std::make_unique<epuck1::AsciiCodec>();
    case config::RobotLink::EPUCK1_BINARY:
      return std::make_unique<epuck1::BinaryCodec>();
    case config::RobotLink::EPUCK2_SERCOM_V2:
      return std::make_unique<epuck2::SercomV2Codec>();
    case config::RobotLink::EPUCK2_WIFI:
      return std::make_unique<epuck2::WifiCodec>();
  }
  throw std::invalid_argument("unknown robot protocol " + std::to_string(protocol));
}

}  // namespace brids::bridge
