#include "core/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <system_error>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/error.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

std::filesystem::path TempPathFor(const std::filesystem::path& target) {
  static std::atomic<unsigned> counter{0};
  // name.tmp-<pid>-<n>.ext keeps the extension last for format-by-extension writers.
  std::filesystem::path temp = target;
  temp.replace_filename(target.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                        std::to_string(counter++) + target.extension().string());
  return temp;
}

const char* KindOf(fs::file_type type) {
  switch (type) {
    case fs::file_type::directory: return "a folder";
    case fs::file_type::character: return "a character device";
    case fs::file_type::block: return "a block device";
    case fs::file_type::fifo: return "a FIFO";
    case fs::file_type::socket: return "a socket";
    default: return "not a regular file";
  }
}

// The folder a relative file name lives in, for messages ("." rather than "").
fs::path FolderOf(const fs::path& path) {
  return path.has_parent_path() ? path.parent_path() : fs::path(".");
}

// A stream buffer over an AtomicOutput: 64 KiB chunks, every chunk written through Write().
// An error is kept (streams swallow exceptions from their buffers) and rethrown by the owner.
class AtomicStreambuf : public std::streambuf {
 public:
  explicit AtomicStreambuf(AtomicOutput* output) : output_(output), buffer_(64 * 1024) {
    setp(buffer_.data(), buffer_.data() + buffer_.size());
  }
  // Writes what is buffered; rethrows the first write error.
  void Finish() {
    Drain();
    if (error_) std::rethrow_exception(error_);
  }

 protected:
  int_type overflow(int_type ch) override {
    if (!Drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(ch, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(ch);
      pbump(1);
    }
    return traits_type::not_eof(ch);
  }
  int sync() override { return Drain() ? 0 : -1; }

 private:
  bool Drain() {
    if (error_) return false;
    try {
      output_->Write(pbase(), static_cast<size_t>(pptr() - pbase()));
    } catch (...) {
      error_ = std::current_exception();
      return false;
    }
    setp(buffer_.data(), buffer_.data() + buffer_.size());
    return true;
  }

  AtomicOutput* output_;
  std::vector<char> buffer_;
  std::exception_ptr error_;
};

}  // namespace

std::string SystemReason(int error) { return std::strerror(error); }

fs::path CheckReplaceableDestination(const fs::path& destination) {
  if (destination.empty()) throw InputError("(empty path)", "an output needs a file name");
  std::error_code error;
  fs::path target = destination;
  if (fs::is_symlink(fs::symlink_status(destination, error))) {
    target = fs::weakly_canonical(fs::absolute(destination), error);
    if (error) throw InputError(destination.string(), "cannot follow symbolic link: " + error.message());
  }
  const fs::file_status status = fs::status(target, error);
  if (fs::exists(status) && !fs::is_regular_file(status)) {
    throw InputError(destination.string(),
                     std::string("is ") + KindOf(status.type()) +
                         ", not a regular file; vdtm replaces only regular files");
  }
  const fs::path folder = FolderOf(target);
  const fs::file_status folder_status = fs::status(folder, error);
  if (!fs::exists(folder_status)) {
    throw InputError(destination.string(), "folder " + folder.string() + " does not exist");
  }
  if (!fs::is_directory(folder_status)) {
    throw InputError(destination.string(), folder.string() + " is not a folder");
  }
  return target;
}

AtomicOutput::AtomicOutput(std::filesystem::path destination)
    : destination_(std::move(destination)),
      target_(CheckReplaceableDestination(destination_)),
      temp_path_(TempPathFor(target_)) {
  fd_ = ::open(temp_path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd_ < 0) Fail("cannot create a file in " + FolderOf(target_).string(), errno);
}

AtomicOutput::~AtomicOutput() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_) {
    std::error_code ignored;
    std::filesystem::remove(temp_path_, ignored);
  }
}

void AtomicOutput::Fail(const std::string& what, int error) const {
  throw InputError(destination_.string(), what + ": " + SystemReason(error));
}

void AtomicOutput::Write(const void* data, size_t size) {
  VDTM_CHECK(fd_ >= 0 && !committed_);
  written_here_ = true;
  const char* bytes = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd_, bytes, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) Fail("cannot write", n < 0 ? errno : ENOSPC);
    bytes += n;
    size -= static_cast<size_t>(n);
  }
}

void AtomicOutput::Commit() {
  VDTM_CHECK(fd_ >= 0 && !committed_);
  if (!written_here_) {
    // Written by name by another writer (OpenImageIO, ffmpeg): flush what is there now.
    ::close(fd_);
    fd_ = ::open(temp_path_.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) Fail("cannot reopen " + temp_path_.string(), errno);
    struct stat info {};
    if (::fstat(fd_, &info) != 0) Fail("cannot stat " + temp_path_.string(), errno);
    if (info.st_size == 0) {
      throw InputError(destination_.string(), "nothing was written (the writer left an empty file)");
    }
  }
  if (::fsync(fd_) != 0) Fail("cannot write", errno);
  const int closed = ::close(fd_);
  fd_ = -1;
  if (closed != 0) Fail("cannot write", errno);
  // The destination may have changed since the check in the constructor.
  CheckReplaceableDestination(destination_);
  if (::rename(temp_path_.c_str(), target_.c_str()) != 0) Fail("cannot replace", errno);
  committed_ = true;
}

void WriteFileAtomically(const std::filesystem::path& destination,
                         const std::function<void(std::ostream&)>& write) {
  AtomicOutput output(destination);
  AtomicStreambuf buffer(&output);
  std::ostream out(&buffer);
  write(out);
  buffer.Finish();
  if (!out) throw InputError(destination.string(), "cannot write: the stream failed");
  output.Commit();
}

}  // namespace vdtm
