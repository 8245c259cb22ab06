#include "core/fingerprint.h"

#include <cerrno>
#include <cstdio>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"

namespace vdtm {

void Fingerprint::Add(const void* data, size_t size) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) {
    hash_ ^= bytes[i];
    hash_ *= 1099511628211ull;
  }
}

void Fingerprint::Add(const std::string& text) {
  const uint64_t size = text.size();
  Add(&size, sizeof(size));
  Add(text.data(), text.size());
}

void Fingerprint::AddFileContent(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(path.string(), "cannot read: " + SystemReason(errno));
  std::vector<char> buffer(1 << 16);
  for (;;) {
    const ssize_t n = ::read(fd, buffer.data(), buffer.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      ::close(fd);
      throw InputError(path.string(), "cannot read: " + SystemReason(error));
    }
    if (n == 0) break;
    Add(buffer.data(), static_cast<size_t>(n));
  }
  ::close(fd);
}

void Fingerprint::AddFileStamp(const std::filesystem::path& path) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) {
    Add("missing");
    return;
  }
  const int64_t stamp[3] = {static_cast<int64_t>(info.st_size), static_cast<int64_t>(info.st_mtim.tv_sec),
                            static_cast<int64_t>(info.st_mtim.tv_nsec)};
  Add(stamp, sizeof(stamp));
}

std::string Fingerprint::Hex() const {
  return Format("%016llx", static_cast<unsigned long long>(hash_));
}

}  // namespace vdtm
