#include "idl/record/durable_file.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "idl/core/file_bytes.hpp"

namespace brids::record {
namespace {

void PutU32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
std::uint32_t GetU32(std::string_view in, std::uint64_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) {
    v |= static_cast<std::uint32_t>(static_cast<unsigned char>(in[at + static_cast<unsigned>(i)]))
         << (8 * i);
  }
  return v;
}
std::uint32_t Crc(const char* data, std::size_t n, std::uint32_t crc = 0) {
  return static_cast<std::uint32_t>(
      crc32(crc, reinterpret_cast<const Bytef*>(data), static_cast<uInt>(n)));
}

[[noreturn]] void Fail(const std::filesystem::path& path, const std::string& step) {
  throw std::runtime_error(path.string() + ": " + step + ": " + std::strerror(errno));
}

// Writes all of 'bytes' to 'fd' and fsyncs it.
void WriteAllAndSync(int fd, std::string_view bytes, const std::filesystem::path& path) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) Fail(path, "write");
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) Fail(path, "fsync");
}

class Fd {
 public:
  Fd(const std::filesystem::path& path, int flags) : fd_(::open(path.c_str(), flags, 0644)) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  [[nodiscard]] int get() const { return fd_; }
  // Closes it, reporting a failure (close can report a deferred write error).
  void Close(const std::filesystem::path& path) {
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) Fail(path, "close");
  }

 private:
  int fd_;
};

void MakeParent(const std::filesystem::path& path) {
  if (!path.has_parent_path()) return;
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
}

}  // namespace

std::string FrameBytes(std::string_view payload) {
  std::string out;
  out.reserve(kFrameHeaderBytes + payload.size());
  PutU32(out, kFrameSync);
  std::string length;
  PutU32(length, static_cast<std::uint32_t>(payload.size()));
  out += length;
  PutU32(out, Crc(payload.data(), payload.size(), Crc(length.data(), length.size())));
  out += payload;
  return out;
}

FrameResult CheckFrame(std::string_view data, std::uint64_t at, std::string& payload,
                       std::uint64_t& next, std::string& why) {
  const std::uint64_t size = data.size();
  if (at >= size) return FrameResult::kEnd;
  if (size - at < kFrameHeaderBytes) {
    why = "the file ends inside a frame header (torn write)";
    return FrameResult::kTorn;
  }
  if (GetU32(data, at) != kFrameSync) {
    why = "no frame sync word";
    return FrameResult::kBad;
  }
  const std::uint32_t length = GetU32(data, at + 4);
  if (length > kMaxPayloadBytes) {
    why = "implausible frame length " + std::to_string(length);
    return FrameResult::kBad;
  }
  if (size - at - kFrameHeaderBytes < length) {
    why = "the file ends inside a frame of " + std::to_string(length) + " bytes (torn write)";
    return FrameResult::kTorn;
  }
  const char* body = data.data() + at + kFrameHeaderBytes;
  if (Crc(body, length, Crc(data.data() + at + 4, 4)) != GetU32(data, at + 8)) {
    why = "CRC mismatch";
    return FrameResult::kBad;
  }
  payload.assign(body, length);
  next = at + kFrameHeaderBytes + length;
  return FrameResult::kOk;
}

std::uint64_t ResyncFrame(std::string_view data, std::uint64_t from) {
  std::string payload, why;
  std::uint64_t next = 0;
  for (std::uint64_t at = from; at + kFrameHeaderBytes <= data.size(); ++at) {
    if (GetU32(data, at) == kFrameSync &&
        CheckFrame(data, at, payload, next, why) == FrameResult::kOk)
      return at;
  }
  return data.size();
}

std::string ReadWholeFile(const std::filesystem::path& path) {
  std::optional<std::string> bytes = ReadFileBytes(path);
  if (!bytes) throw std::runtime_error(path.string() + ": cannot read");
  return std::move(*bytes);
}

void WriteFileAtomically(const std::filesystem::path& path, std::string_view bytes) {
  MakeParent(path);
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    Fd fd(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC);
    if (fd.get() < 0) Fail(tmp, "open");
    WriteAllAndSync(fd.get(), bytes, tmp);
    fd.Close(tmp);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) Fail(path, "rename");
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  Fd d(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (d.get() < 0 || ::fsync(d.get()) != 0) Fail(dir, "fsync of the directory");
}

void AppendDurably(const std::filesystem::path& path, std::string_view bytes) {
  MakeParent(path);
  Fd fd(path, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC);
  if (fd.get() < 0) Fail(path, "open");
  WriteAllAndSync(fd.get(), bytes, path);
  fd.Close(path);
}

}  // namespace brids::record
