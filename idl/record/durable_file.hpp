// Durable files: what BRIDS writes so that a kill (SIGKILL, power loss) never leaves a
// half-written record that is then loaded. Two forms, no DDS:
//  - WriteFileAtomically: the whole file replaced at once (temp file beside it, fsync,
//    rename, fsync of the directory): a reader sees the old file or the new one, never a mix.
//  - framed append-only logs: each record is a frame (sync word, length, CRC-32 of length and
//    payload, payload), appended and fsync'ed (AppendFramesDurably); a reader checks every
//    frame (CheckFrame) and, after a torn or corrupt one, resynchronises on the next frame
//    that checks out (ResyncFrame). The old session log (read only now:
//    deploy/recorder/legacy_log.hpp) and the coordinator checkpoint
//    (coordinator/checkpoint.hpp) share these frames.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace brids::record {

inline constexpr std::uint32_t kFrameSync = 0x4252444C;
inline constexpr std::size_t kFrameHeaderBytes = 12;          // sync, length, CRC
inline constexpr std::uint32_t kMaxPayloadBytes = 64u << 20;  // larger is corruption

// The frame bytes of 'payload' (sync, length, CRC-32, payload).
std::string FrameBytes(std::string_view payload);

enum class FrameResult { kOk, kEnd, kTorn, kBad };
// Checks the frame at byte 'at' of 'data'. kOk: 'payload' and 'next' (the offset after it)
// are set; kTorn (the data ends inside the frame) and kBad (no sync word, implausible length,
// CRC mismatch): 'why' says what is wrong; kEnd: 'at' is the end of 'data'.
FrameResult CheckFrame(std::string_view data, std::uint64_t at, std::string& payload,
                       std::uint64_t& next, std::string& why);
// The first offset at or after 'from' where a frame checks out (data.size() if none).
std::uint64_t ResyncFrame(std::string_view data, std::uint64_t from);

// The whole file; throws std::runtime_error("FILE: cannot read") if it cannot be opened.
std::string ReadWholeFile(const std::filesystem::path& path);

// Replaces 'path' with 'bytes' atomically and durably (creating its directory). Throws
// std::runtime_error naming the file and the failing step.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view bytes);

// Appends 'bytes' to 'path' (created if missing) and fsyncs it before returning. Throws
// std::runtime_error naming the file.
void AppendDurably(const std::filesystem::path& path, std::string_view bytes);

}  // namespace brids::record
