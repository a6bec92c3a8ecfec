#include "bridge/emulator/emulator_server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace brids::bridge::emulator {

using Clock = std::chrono::steady_clock;

namespace {
std::unique_ptr<Responder> MakeResponder(config::RobotLink::Protocol p) {
  switch (p) {
    case config::RobotLink::EPUCK2_WIFI:
      return std::make_unique<WifiResponder>();
    case config::RobotLink::EPUCK2_SERCOM_V2:
      return std::make_unique<SercomResponder>(true);
    default:
      return std::make_unique<SercomResponder>(false);
  }
}
void CloseFd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}
void WriteSome(int fd, const Bytes& b) {
  std::size_t done = 0;
  while (fd >= 0 && done < b.size()) {
    const ssize_t n = ::write(fd, b.data() + done, b.size() - done);
    if (n <= 0) return;  // buffer full or closed: the rest is lost, as on a radio link
    done += static_cast<std::size_t>(n);
  }
}
}  // namespace

EmulatorServer::EmulatorServer(EmulatorOptions options)
    : options_(std::move(options)),
      robot_(options_.params, options_.start, options_.robot_id),
      responder_(MakeResponder(options_.protocol)),
      board_(options_.board_timeout_ms),
      random_(options_.seed, "epuck_emulator", static_cast<std::uint32_t>(options_.robot_id)) {
  if (!options_.pty_link.empty()) OpenPty(master_, slave_hold_, slave_path_, options_.pty_link);
  if (!options_.board_link.empty()) {
    OpenPty(board_master_, board_slave_hold_, board_slave_path_, options_.board_link);
  }
  if (options_.tcp_port >= 0) OpenListener();
  thread_ = std::thread([this] { Run(); });
}

EmulatorServer::~EmulatorServer() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  ClosePty(master_, slave_hold_, options_.pty_link);
  ClosePty(board_master_, board_slave_hold_, options_.board_link);
  CloseFd(client_fd_);
  CloseFd(listen_fd_);
}

void EmulatorServer::OpenPty(int& master, int& slave_hold, std::string& slave,
                             const std::string& link) {
  master = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (master < 0 || ::grantpt(master) != 0 || ::unlockpt(master) != 0) {
    throw std::runtime_error("emulator: posix_openpt failed: " + std::string(std::strerror(errno)));
  }
  const char* name = ::ptsname(master);
  if (name == nullptr) throw std::runtime_error("emulator: ptsname failed");
  slave = name;
  // Holding the slave open keeps the master from seeing a hang-up while no bridge is attached.
  slave_hold = ::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (slave_hold < 0) throw std::runtime_error("emulator: cannot open " + slave);
  termios t{};
  ::tcgetattr(slave_hold, &t);
  ::cfmakeraw(&t);
  ::tcsetattr(slave_hold, TCSANOW, &t);
  if (!link.empty()) {
    ::unlink(link.c_str());
    if (::symlink(name, link.c_str()) != 0) {
      throw std::runtime_error("emulator: cannot create symlink " + link + ": " +
                               std::strerror(errno));
    }
  }
}

void EmulatorServer::ClosePty(int& master, int& slave_hold, const std::string& link) {
  if (master >= 0 && !link.empty()) ::unlink(link.c_str());
  CloseFd(slave_hold);
  CloseFd(master);
}

void EmulatorServer::OpenListener() {
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  int one = 1;
  ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // loopback only
  a.sin_port = htons(static_cast<std::uint16_t>(tcp_port_ > 0 ? tcp_port_ : options_.tcp_port));
  if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::listen(listen_fd_, 1) != 0) {
    throw std::runtime_error("emulator: cannot listen on 127.0.0.1:" +
                             std::to_string(options_.tcp_port) + ": " + std::strerror(errno));
  }
  socklen_t len = sizeof a;
  ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len);
  tcp_port_ = ntohs(a.sin_port);
}

std::string EmulatorServer::slave_path() const {
  std::lock_guard lock(mu_);
  return slave_path_;
}
std::string EmulatorServer::board_slave_path() const {
  std::lock_guard lock(mu_);
  return board_slave_path_;
}
Pose2 EmulatorServer::true_pose() const {
  std::lock_guard lock(mu_);
  return robot_.pose();
}
std::pair<int, int> EmulatorServer::wheel_speeds() const {
  std::lock_guard lock(mu_);
  return {robot_.given_left(), robot_.given_right()};
}
board::State EmulatorServer::board_state() const {
  std::lock_guard lock(mu_);
  return board_.state();
}
std::uint64_t EmulatorServer::commands() const {
  std::lock_guard lock(mu_);
  return responder_->commands();
}
void EmulatorServer::Place(const Pose2& p) {
  std::lock_guard lock(mu_);
  robot_ = EmulatedEpuck(options_.params, p, options_.robot_id);
}
void EmulatorServer::SetFaults(double drop, double garbage) {
  std::lock_guard lock(mu_);
  options_.drop_probability = drop;
  options_.garbage_probability = garbage;
}

void EmulatorServer::DropLink(std::chrono::milliseconds down_for) {
  std::lock_guard lock(mu_);
  ClosePty(master_, slave_hold_, options_.pty_link);
  CloseFd(client_fd_);
  CloseFd(listen_fd_);
  outbox_.clear();
  down_ = true;
  reopen_at_ = Clock::now() + down_for;
}

Bytes EmulatorServer::Garble(const Bytes& reply) {
  Bytes out;
  for (const std::uint8_t b : reply) {
    if (options_.garbage_probability > 0 && random_.Uniform() < options_.garbage_probability) {
      out.push_back(static_cast<std::uint8_t>(random_.Index(256)));
    }
    if (options_.drop_probability > 0 && random_.Uniform() < options_.drop_probability) continue;
    out.push_back(b);
  }
  return out;
}

void EmulatorServer::Run() {
  auto last = Clock::now();
  const auto start = last;
  const bool wifi = options_.protocol == config::RobotLink::EPUCK2_WIFI;
  while (!stop_) {
    std::vector<pollfd> fds;
    int robot_fd = -1, board_fd = -1, lfd = -1, cfd = -1;
    {
      std::lock_guard lock(mu_);
      robot_fd = master_;
      board_fd = board_master_;
      lfd = listen_fd_;
      cfd = client_fd_;
    }
    for (const int fd : {robot_fd, board_fd, lfd, cfd}) {
      if (fd >= 0) fds.push_back({fd, POLLIN, 0});
    }
    ::poll(fds.data(), fds.size(), 2);
    std::lock_guard lock(mu_);
    const auto now = Clock::now();
    robot_.Advance(std::chrono::duration<double>(now - last).count());
    last = now;
    const std::int64_t now_ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(now - start).count();
    board_.Tick(now_ms);
    if (down_ && now >= reopen_at_) {
      down_ = false;
      if (!options_.pty_link.empty()) OpenPty(master_, slave_hold_, slave_path_, options_.pty_link);
      if (options_.tcp_port >= 0) OpenListener();
    }
    std::uint8_t buf[4096];
    auto feed = [&](int fd, bool tcp) {
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n == 0 && tcp) CloseFd(client_fd_);
      if (n <= 0) return;
      const Bytes reply =
          responder_->Feed(std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)), robot_);
      if (reply.empty()) return;
      const auto due = now + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(options_.reply_delay_s));
      Bytes g = Garble(reply);
      g.insert(g.begin(), tcp ? 1 : 0);  // first byte: channel tag (stripped below)
      outbox_.emplace_back(due, std::move(g));
    };
    for (const pollfd& p : fds) {
      if ((p.revents & POLLIN) == 0) continue;
      if (p.fd == robot_fd && robot_fd == master_ && !wifi) {
        feed(master_, false);
      } else if (p.fd == cfd && cfd == client_fd_) {
        feed(client_fd_, true);
      } else if (p.fd == board_fd && board_fd == board_master_) {
        const ssize_t n = ::read(board_master_, buf, sizeof buf);
        if (n > 0) {
          const std::string reply = board_.Receive(
              std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)), now_ms);
          WriteSome(board_master_, Bytes(reply.begin(), reply.end()));
        }
      } else if (p.fd == lfd && lfd == listen_fd_) {
        const int c = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (c >= 0) {
          CloseFd(client_fd_);  // one bridge at a time: the newest wins
          client_fd_ = c;
          int one = 1;
          ::setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        }
      } else if (p.fd == robot_fd && robot_fd == master_) {
        ::read(master_, buf, sizeof buf);  // WiFi robot: bytes on the pty are ignored
      }
    }
    for (auto it = outbox_.begin(); it != outbox_.end();) {
      if (it->first > now) {
        ++it;
        continue;
      }
      const bool tcp = it->second[0] == 1;
      const Bytes body(it->second.begin() + 1, it->second.end());
      WriteSome(tcp ? client_fd_ : master_, body);
      it = outbox_.erase(it);
    }
  }
}

}  // namespace brids::bridge::emulator
