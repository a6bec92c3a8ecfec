#include "agents/teleop/keys.hpp"

#include <cstdio>

namespace brids::teleop {

namespace {

constexpr char kEsc = '\x1b';
constexpr std::size_t kMaxSequence = 16;

unsigned char Byte(char c) { return static_cast<unsigned char>(c); }

Key Unknown(std::string_view raw) { return {KeyKind::kUnknown, 0, std::string(raw)}; }

Key FromFinal(char final_byte, std::string_view raw) {
  switch (final_byte) {
    case 'A':
      return {KeyKind::kUp, 0, std::string(raw)};
    case 'B':
      return {KeyKind::kDown, 0, std::string(raw)};
    case 'C':
      return {KeyKind::kRight, 0, std::string(raw)};
    case 'D':
      return {KeyKind::kLeft, 0, std::string(raw)};
    case 'Z':
      return {KeyKind::kBackTab, 0, std::string(raw)};
    default:
      return Unknown(raw);
  }
}

// Decodes the key at the start of 'in' into 'key' and sets 'used'; false while 'in' holds
// only the beginning of a sequence.
bool DecodeOne(std::string_view in, Key& key, std::size_t& used) {
  const unsigned char b = Byte(in[0]);
  if (in[0] == kEsc) {
    if (in.size() < 2) return false;
    if (in[1] == '[') {
      // CSI: parameter and intermediate bytes 0x20..0x3f, then a final byte 0x40..0x7e.
      for (std::size_t k = 2; k < in.size(); ++k) {
        const unsigned char c = Byte(in[k]);
        if (c >= 0x40 && c <= 0x7e) {
          used = k + 1;
          key = FromFinal(in[k], in.substr(0, used));
          return true;
        }
        if (c < 0x20 || c > 0x3f || k + 1 >= kMaxSequence) {  // malformed: stop before it
          used = k;
          key = Unknown(in.substr(0, used));
          return true;
        }
      }
      return false;
    }
    if (in[1] == 'O') {  // SS3: one final byte
      if (in.size() < 3) return false;
      used = 3;
      key = FromFinal(in[2], in.substr(0, 3));
      return true;
    }
    if (in[1] == kEsc) {  // ESC ESC: the first is a lone Escape
      used = 1;
      key = {KeyKind::kEscape, 0, std::string(1, kEsc)};
      return true;
    }
    used = 2;  // Alt + key
    key = Unknown(in.substr(0, 2));
    return true;
  }
  if (b >= 0x80) {
    // A UTF-8 character (one unknown key), or a stray byte.
    const std::size_t length = b >= 0xf0 && b <= 0xf7 ? 4 : b >= 0xe0 ? 3 : b >= 0xc0 ? 2 : 1;
    std::size_t k = 1;
    while (k < length && k < in.size() && (Byte(in[k]) & 0xc0) == 0x80) ++k;
    if (k < length && k == in.size()) return false;
    used = k;
    key = Unknown(in.substr(0, used));
    return true;
  }
  used = 1;
  if (in[0] == '\t') {
    key = {KeyKind::kTab, 0, "\t"};
  } else {
    key = {KeyKind::kChar, in[0], std::string(1, in[0])};
  }
  return true;
}

}  // namespace

std::vector<Key> KeyDecoder::Feed(std::string_view bytes) {
  pending_.append(bytes);
  std::vector<Key> out;
  std::size_t at = 0;
  while (at < pending_.size()) {
    Key key;
    std::size_t used = 0;
    if (!DecodeOne(std::string_view(pending_).substr(at), key, used)) break;
    out.push_back(std::move(key));
    at += used;
  }
  pending_.erase(0, at);
  return out;
}

std::vector<Key> KeyDecoder::Flush() {
  std::vector<Key> out;
  if (pending_.empty()) return out;
  if (pending_ == std::string(1, kEsc)) {
    out.push_back({KeyKind::kEscape, 0, pending_});
  } else {
    out.push_back(Unknown(pending_));
  }
  pending_.clear();
  return out;
}

std::string Describe(const Key& key) {
  switch (key.kind) {
    case KeyKind::kUp:
      return "up";
    case KeyKind::kDown:
      return "down";
    case KeyKind::kLeft:
      return "left";
    case KeyKind::kRight:
      return "right";
    case KeyKind::kTab:
      return "Tab";
    case KeyKind::kBackTab:
      return "Shift-Tab";
    case KeyKind::kEscape:
      return "Esc";
    case KeyKind::kChar: {
      const unsigned char c = Byte(key.ch);
      char buf[32];
      if (c == ' ') return "Space";
      if (c >= 0x20 && c < 0x7f) {
        std::snprintf(buf, sizeof buf, "'%c'", key.ch);
      } else if (c < 0x20) {
        std::snprintf(buf, sizeof buf, "Ctrl-%c (0x%02x)", static_cast<char>(c + '@'), c);
      } else {
        std::snprintf(buf, sizeof buf, "0x%02x", c);
      }
      return buf;
    }
    case KeyKind::kUnknown:
      break;
  }
  std::string out;
  for (std::size_t k = 0; k < key.raw.size(); ++k) {
    const unsigned char c = Byte(key.raw[k]);
    if (!out.empty()) out += ' ';
    if (c == 0x1b) {
      out += "ESC";
    } else if (c > 0x20 && c < 0x7f) {
      out += key.raw[k];
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "0x%02x", c);
      out += buf;
    }
  }
  return out;
}

}  // namespace brids::teleop
