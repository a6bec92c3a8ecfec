#include "idl/dds/shared_memory.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace brids::dds {

bool RouDiRunning() {
  const int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::memcpy(address.sun_path, kRouDiSocket.data(), kRouDiSocket.size());
  const bool connected =
      connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0;
  close(fd);
  return connected;
}

void RequireRouDi(std::chrono::milliseconds wait) {
  const auto deadline = std::chrono::steady_clock::now() + wait;
  while (!RouDiRunning()) {
    if (std::chrono::steady_clock::now() >= deadline) {
      throw std::runtime_error(
          "runtime.network.shared_memory is true but no iceoryx RouDi runs on this machine "
          "(nothing listens on " +
          std::string(kRouDiSocket) + " after " + std::to_string(wait.count()) +
          " ms): start iox-roudi first (brids_launch starts it when the config asks for shared "
          "memory) or set runtime.network.shared_memory=false");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

int ShmReaderDepth(const config::Config& config) {
  return static_cast<int>(std::clamp<std::uint32_t>(config.episode().agents() + 4, 32, 256));
}

std::string RouDiConfigToml() {
  std::string toml =
      "# RouDi config written by BRIDS (idl/dds/shared_memory.hpp kRouDiPools)\n"
      "[general]\nversion = 1\n\n[[segment]]\n";
  for (const RouDiPool& pool : kRouDiPools) {
    toml += "\n[[segment.mempool]]\nsize = " + std::to_string(pool.chunk_bytes) +
            "\ncount = " + std::to_string(pool.count) + "\n";
  }
  return toml;
}

}  // namespace brids::dds
