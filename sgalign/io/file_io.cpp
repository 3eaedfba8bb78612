#include "sgalign/io/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <system_error>

namespace sgalign {
namespace {

std::string ErrnoText(int err) { return std::error_code(err, std::generic_category()).message(); }

// Closes a descriptor on scope exit unless released.
class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) : fd_(fd) {}
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }
  int Release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }

 private:
  int fd_;
};

}  // namespace

StatusOr<std::string> ReadFileBytes(const std::filesystem::path& file, std::uintmax_t max_bytes) {
  const std::string name = file.string();
  FileDescriptor fd(::open(file.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) {
    const int err = errno;
    if (err == ENOENT) return NotFound("{}: file does not exist", name);
    return IoError("{}: cannot open: {}", name, ErrnoText(err));
  }
  struct stat info {};
  if (::fstat(fd.get(), &info) != 0) return IoError("{}: cannot stat: {}", name, ErrnoText(errno));
  if (!S_ISREG(info.st_mode)) return InvalidArgument("{}: not a regular file", name);
  const auto size = static_cast<std::uintmax_t>(info.st_size);
  if (size > max_bytes) {
    return ResourceExhausted("{}: {} bytes exceed the input limit of {} bytes", name, size,
                             max_bytes);
  }
  std::string bytes(static_cast<std::size_t>(size), '\0');
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(fd.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return IoError("{}: read failed: {}", name, ErrnoText(errno));
    }
    if (n == 0) break;  // the file shrank while we read it
    done += static_cast<std::size_t>(n);
  }
  bytes.resize(done);
  return bytes;
}

Status WriteFileAtomically(const std::filesystem::path& file, std::string_view bytes) {
  const std::string name = file.string();
  if (file.filename().empty()) return InvalidArgument("{}: not a file name", name);
  std::filesystem::path dir = file.parent_path();
  if (dir.empty()) dir = ".";
  std::string temp = (dir / ("." + file.filename().string() + ".tmp-XXXXXX")).string();
  FileDescriptor fd(::mkstemp(temp.data()));
  if (fd.get() < 0) {
    return IoError("{}: cannot create a temporary file in {}: {}", name, dir.string(),
                   ErrnoText(errno));
  }
  auto fail = [&](std::string_view what, int err) {
    ::close(fd.Release());
    ::unlink(temp.c_str());
    return IoError("{}: {}: {}", name, what, ErrnoText(err));
  };
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail("write failed", errno);
    }
    done += static_cast<std::size_t>(n);
  }
  // mkstemp creates the file private to its owner; data files are meant to be shared.
  if (::fchmod(fd.get(), 0644) != 0) return fail("cannot set permissions", errno);
  if (::fsync(fd.get()) != 0) return fail("flush to disk failed", errno);
  if (::close(fd.Release()) != 0) {
    const int err = errno;
    ::unlink(temp.c_str());
    return IoError("{}: close failed: {}", name, ErrnoText(err));
  }
  if (::rename(temp.c_str(), file.c_str()) != 0) {
    const int err = errno;
    ::unlink(temp.c_str());
    return IoError("{}: cannot rename the temporary file into place: {}", name, ErrnoText(err));
  }
  return Status::Ok();
}

}  // namespace sgalign
