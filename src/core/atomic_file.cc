#include "core/atomic_file.h"

#include <atomic>
#include <fstream>
#include <system_error>

#include <unistd.h>

#include "core/error.h"

namespace vdtm {
namespace {

std::filesystem::path TempPathFor(const std::filesystem::path& destination) {
  static std::atomic<unsigned> counter{0};
  // name.tmp-<pid>-<n>.ext keeps the extension last for format-by-extension writers.
  std::filesystem::path temp = destination;
  temp.replace_filename(destination.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                        std::to_string(counter++) + destination.extension().string());
  return temp;
}

}  // namespace

AtomicOutput::AtomicOutput(std::filesystem::path destination)
    : destination_(std::move(destination)), temp_path_(TempPathFor(destination_)) {}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    std::error_code ignored;
    std::filesystem::remove(temp_path_, ignored);
  }
}

void AtomicOutput::Commit() {
  std::error_code error;
  std::filesystem::rename(temp_path_, destination_, error);
  if (error) {
    throw InputError(destination_.string(), "cannot move " + temp_path_.string() +
                                                " into place: " + error.message());
  }
  committed_ = true;
}

void WriteFileAtomically(const std::filesystem::path& destination,
                         const std::function<void(std::ostream&)>& write) {
  AtomicOutput output(destination);
  {
    std::ofstream out(output.temp_path(), std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(destination.string(), "cannot create " + output.temp_path().string());
    write(out);
    out.flush();
    if (!out) throw InputError(destination.string(), "write failed (disk full?)");
  }
  output.Commit();
}

}  // namespace vdtm
