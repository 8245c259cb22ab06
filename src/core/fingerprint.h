// A 64-bit FNV-1a digest of bytes and files, to tell whether inputs changed (resumed renders).
// Not cryptographic: it guards against accidents (another project, an edited model), not attacks.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace vdtm {

class Fingerprint {
 public:
  void Add(const void* data, size_t size);
  void Add(const std::string& text);  // the text and its length, so "ab"+"c" != "a"+"bc"
  // The file's whole content; throws InputError naming it, with the OS's reason, when unreadable.
  void AddFileContent(const std::filesystem::path& path);
  // The file's size and modification time (cheap: for photographs, which may be gigabytes);
  // a missing file adds a marker instead.
  void AddFileStamp(const std::filesystem::path& path);
  std::string Hex() const;  // 16 hex digits

 private:
  uint64_t hash_ = 14695981039346656037ull;
};

}  // namespace vdtm
