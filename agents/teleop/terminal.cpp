#include "agents/teleop/terminal.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace brids::teleop {

RawTerminal::RawTerminal(int fd) : fd_(fd) {
  if (isatty(fd_) == 0) {
    throw NotATerminal("file descriptor " + std::to_string(fd_) + " is not a terminal");
  }
  if (tcgetattr(fd_, &saved_) != 0) {
    throw std::runtime_error(std::string("cannot read the terminal settings: ") +
                             std::strerror(errno));
  }
  termios raw = saved_;
  raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO | ISIG | IEXTEN);
  raw.c_iflag &= ~static_cast<tcflag_t>(IXON | ICRNL | INLCR | BRKINT | ISTRIP);
  raw.c_cc[VMIN] = 1;
  raw.c_cc[VTIME] = 0;
  if (tcsetattr(fd_, TCSANOW, &raw) != 0) {
    throw std::runtime_error(std::string("cannot put the terminal in raw mode: ") +
                             std::strerror(errno));
  }
}

RawTerminal::~RawTerminal() { tcsetattr(fd_, TCSANOW, &saved_); }

bool IsRaw(const termios& t) { return (t.c_lflag & (ICANON | ECHO | ISIG)) == 0; }

}  // namespace brids::teleop
