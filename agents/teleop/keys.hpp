// Decoding raw terminal input (a terminal in raw mode) into keys: printable characters,
// control characters, the arrow keys in both of their encodings (CSI "ESC [ A" and SS3
// "ESC O A", also with modifiers "ESC [ 1 ; 5 A"), Tab / Shift-Tab, and whatever else as an
// unknown key carrying its bytes, so a message can name it. A plain library: no I/O.
//
// Bytes may arrive split anywhere (a read can end inside an escape sequence): Feed keeps a
// partial sequence until its end arrives. A lone ESC cannot be told from the start of a
// sequence until the input pauses: call Flush when no byte has come for a moment.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace brids::teleop {

enum class KeyKind {
  kChar,  // a printable character or a control character (ch)
  kUp,
  kDown,
  kLeft,
  kRight,
  kTab,
  kBackTab,  // Shift-Tab
  kEscape,   // a lone ESC
  kUnknown,  // an escape sequence or byte this program has no use for (raw holds it)
};

struct Key {
  KeyKind kind = KeyKind::kChar;
  char ch = 0;      // kChar
  std::string raw;  // the bytes that made the key
  friend bool operator==(const Key&, const Key&) = default;
};

class KeyDecoder {
 public:
  // Decodes 'bytes' after whatever was pending; a partial sequence at the end stays pending.
  std::vector<Key> Feed(std::string_view bytes);
  // The input paused: a pending lone ESC is the Escape key, a pending partial sequence an
  // unknown key.
  std::vector<Key> Flush();
  [[nodiscard]] bool pending() const { return !pending_.empty(); }

 private:
  // Decodes the sequence in pending_ if it is complete; true when it produced a key.
  bool TryDecode(std::vector<Key>& out);
  std::string pending_;
};

// A short human name: "'x'", "Ctrl-X (0x18)", "up", "ESC [ 3 ~", "0xc3 0xa9".
std::string Describe(const Key& key);

}  // namespace brids::teleop
