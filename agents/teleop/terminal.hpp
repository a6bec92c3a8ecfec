// The terminal of the teleop console: raw mode while it lives, the original settings back
// when it goes (destruction, also while an exception unwinds; the node runtime turns
// SIGINT/SIGTERM into a normal return, so they restore too).
//
// Raw mode here: no line buffering, no echo, no signal keys (Ctrl-C arrives as a byte and
// quits the console), no flow control or CR translation on input; output processing stays on
// so '\n' still starts a new line.
#pragma once

#include <termios.h>

#include <stdexcept>
#include <string>

namespace brids::teleop {

// 'fd' is not a terminal.
class NotATerminal : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RawTerminal {
 public:
  // Throws NotATerminal when 'fd' is not a terminal, std::runtime_error when its settings
  // cannot be read or changed (with the reason).
  explicit RawTerminal(int fd);
  ~RawTerminal();
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;

  [[nodiscard]] const termios& saved() const { return saved_; }

 private:
  int fd_;
  termios saved_{};
};

// True when 't' is in the raw mode RawTerminal sets (ICANON, ECHO and ISIG off).
bool IsRaw(const termios& t);

}  // namespace brids::teleop
