// Outputs are written atomically: to a temporary file in the destination's folder, then renamed
// over the destination, so a crash never leaves a half-written file under the final name.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>

namespace vdtm {

// A temporary path beside `destination` with the same extension (so format-by-extension
// writers such as OpenImageIO pick the right format). Commit() renames it into place;
// destruction without Commit() removes it.
class AtomicOutput {
 public:
  explicit AtomicOutput(std::filesystem::path destination);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::filesystem::path& temp_path() const { return temp_path_; }
  const std::filesystem::path& destination() const { return destination_; }
  void Commit();  // throws InputError naming the destination if the rename fails

 private:
  std::filesystem::path destination_;
  std::filesystem::path temp_path_;
  bool committed_ = false;
};

// Opens a binary stream on a temporary file, lets `write` fill it, checks the stream, renames.
void WriteFileAtomically(const std::filesystem::path& destination,
                         const std::function<void(std::ostream&)>& write);

}  // namespace vdtm
