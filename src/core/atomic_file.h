// Outputs are written atomically: to a temporary file in the destination's folder, then renamed
// over the destination, so a crash or a failed write never leaves a half-written file under the
// final name and never touches an existing output. Every write, flush and close is checked, and
// a failure is an InputError naming the destination with the OS's reason ("No space left on
// device"); the temporary is removed.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

namespace vdtm {

// What the destination path of a write holds. Symbolic links are followed: the link is kept and
// the file it names is replaced. Throws InputError naming the destination when it exists and is
// not a regular file (a folder, a device such as /dev/full, a FIFO, a socket), or when its folder
// does not exist or is not a folder. Returns the path the rename must target.
std::filesystem::path CheckReplaceableDestination(const std::filesystem::path& destination);

// "Permission denied", "No space left on device": the OS's words for errno `error`.
std::string SystemReason(int error);

// A temporary path beside `destination` with the same extension (so format-by-extension
// writers such as OpenImageIO and ffmpeg pick the right format). The temporary is created when
// the object is. Either Write() fills it, or another writer (OpenImageIO, ffmpeg) writes to
// temp_path() by name; Commit() flushes it to disk and renames it into place; destruction without
// Commit() removes it.
class AtomicOutput {
 public:
  // Throws InputError as CheckReplaceableDestination does, or when the temporary cannot be
  // created (with the OS's reason).
  explicit AtomicOutput(std::filesystem::path destination);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::filesystem::path& temp_path() const { return temp_path_; }
  // The destination as given (for messages).
  const std::filesystem::path& destination() const { return destination_; }
  // Appends bytes to the temporary; throws InputError naming the destination with the OS's reason.
  void Write(const void* data, size_t size);
  // Flushes (fsync) and closes the temporary, checks that something was written, and renames it
  // over the destination; throws InputError naming the destination with the OS's reason.
  void Commit();

 private:
  [[noreturn]] void Fail(const std::string& what, int error) const;

  std::filesystem::path destination_;
  std::filesystem::path target_;  // destination_ with a final symbolic link followed
  std::filesystem::path temp_path_;
  int fd_ = -1;
  bool written_here_ = false;  // Write() was used (else another writer wrote by name)
  bool committed_ = false;
};

// Lets `write` fill a stream on a temporary file, checks every write, renames.
void WriteFileAtomically(const std::filesystem::path& destination,
                         const std::function<void(std::ostream&)>& write);

}  // namespace vdtm
