#include "bridge/link/byte_link.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace brids::bridge {
namespace {

std::string Errno() { return std::strerror(errno); }

speed_t BaudConstant(unsigned baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    default:
      return B115200;
  }
}

class FdLink final : public ByteLink {
 public:
  FdLink(int fd, std::string where, bool socket)
      : fd_(fd), where_(std::move(where)), socket_(socket) {}
  ~FdLink() override { ::close(fd_); }

  void Write(std::span<const std::uint8_t> bytes, std::chrono::milliseconds timeout) override {
    std::size_t done = 0;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (done < bytes.size()) {
      const ssize_t n = socket_
                            ? ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL)
                            : ::write(fd_, bytes.data() + done, bytes.size() - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
        throw LinkError(where_ + ": write failed: " + Errno());
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        throw LinkError(where_ + ": write timed out after " + std::to_string(done) + " of " +
                        std::to_string(bytes.size()) + " bytes");
      }
      pollfd p{fd_, POLLOUT, 0};
      ::poll(&p, 1, static_cast<int>(left.count()));
    }
  }

  std::size_t Read(Bytes& out, std::chrono::milliseconds timeout) override {
    pollfd p{fd_, POLLIN, 0};
    const int rc = ::poll(&p, 1, static_cast<int>(timeout.count()));
    if (rc < 0) {
      if (errno == EINTR) return 0;
      throw LinkError(where_ + ": poll failed: " + Errno());
    }
    if (rc == 0) return 0;
    if ((p.revents & POLLIN) == 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) {
      throw LinkError(where_ + ": peer hung up");
    }
    std::uint8_t buf[4096];
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n == 0) throw LinkError(where_ + ": end of stream (peer closed the link)");
    if (n < 0) {
      if (errno == EAGAIN || errno == EINTR) return 0;
      throw LinkError(where_ + ": read failed: " + Errno());
    }
    out.insert(out.end(), buf, buf + n);
    return static_cast<std::size_t>(n);
  }

  [[nodiscard]] const std::string& where() const override { return where_; }

 private:
  int fd_;
  std::string where_;
  bool socket_;
};

}  // namespace

std::size_t ByteLink::Drain() {
  Bytes junk;
  std::size_t total = 0;
  while (Read(junk, std::chrono::milliseconds(0)) > 0) {
    total += junk.size();
    junk.clear();
  }
  return total;
}

std::unique_ptr<ByteLink> OpenSerial(const std::string& device, unsigned baud) {
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw LinkError(device + ": open failed: " + Errno());
  termios t{};
  if (::tcgetattr(fd, &t) != 0) {
    const std::string why = Errno();
    ::close(fd);
    throw LinkError(device + ": not a terminal device (tcgetattr: " + why + ")");
  }
  ::cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);
  t.c_cflag = (t.c_cflag & ~static_cast<tcflag_t>(CSIZE)) | CS8;
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  ::cfsetispeed(&t, BaudConstant(baud));
  ::cfsetospeed(&t, BaudConstant(baud));
  if (::tcsetattr(fd, TCSANOW, &t) != 0) {
    const std::string why = Errno();
    ::close(fd);
    throw LinkError(device + ": tcsetattr failed: " + why);
  }
  ::tcflush(fd, TCIOFLUSH);
  return std::make_unique<FdLink>(fd, device, false);
}

std::unique_ptr<ByteLink> OpenTcp(const std::string& host, unsigned port,
                                  std::chrono::milliseconds timeout) {
  const std::string where = host + ":" + std::to_string(port);
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  if (::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res) != 0 ||
      res == nullptr) {
    throw LinkError(where + ": cannot resolve host");
  }
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    ::freeaddrinfo(res);
    throw LinkError(where + ": socket failed: " + Errno());
  }
  const int rc = ::connect(fd, res->ai_addr, res->ai_addrlen);
  ::freeaddrinfo(res);
  if (rc != 0 && errno != EINPROGRESS) {
    const std::string why = Errno();
    ::close(fd);
    throw LinkError(where + ": connect failed: " + why);
  }
  pollfd p{fd, POLLOUT, 0};
  if (::poll(&p, 1, static_cast<int>(timeout.count())) <= 0) {
    ::close(fd);
    throw LinkError(where + ": connect timed out");
  }
  int err = 0;
  socklen_t len = sizeof err;
  ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
  if (err != 0) {
    ::close(fd);
    throw LinkError(where + ": connect failed: " + std::strerror(err));
  }
  int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return std::make_unique<FdLink>(fd, where, true);
}

}  // namespace brids::bridge
