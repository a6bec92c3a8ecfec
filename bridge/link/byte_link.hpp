// Byte links to one robot: a termios serial device (RFCOMM, USB serial, pty) or a TCP
// connection. Blocking calls with explicit timeouts (poll); every error throws LinkError
// naming the device or host:port. One link is used by one thread.
#pragma once

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>

#include "bridge/protocol/codec.hpp"

namespace brids::bridge {

class LinkError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ByteLink {
 public:
  ByteLink() = default;
  ByteLink(const ByteLink&) = delete;
  ByteLink& operator=(const ByteLink&) = delete;
  virtual ~ByteLink() = default;
  // Writes every byte (waiting up to 'timeout' for the device to accept them).
  virtual void Write(std::span<const std::uint8_t> bytes, std::chrono::milliseconds timeout) = 0;
  // Waits up to 'timeout' for bytes and appends what is available to 'out'. Returns the
  // number appended (0 = timeout). Throws LinkError when the peer hung up.
  virtual std::size_t Read(Bytes& out, std::chrono::milliseconds timeout) = 0;
  // Discards pending input; returns the number of bytes discarded.
  std::size_t Drain();
  [[nodiscard]] virtual const std::string& where() const = 0;
};

// Opens 'device' raw 8N1 at 'baud' (cfmakeraw, CLOCAL|CREAD, no flow control, VMIN=VTIME=0;
// timeouts by poll).
std::unique_ptr<ByteLink> OpenSerial(const std::string& device, unsigned baud);
// Connects to host:port within 'timeout' (TCP_NODELAY).
std::unique_ptr<ByteLink> OpenTcp(const std::string& host, unsigned port,
                                  std::chrono::milliseconds timeout);

}  // namespace brids::bridge
