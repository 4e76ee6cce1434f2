#include "mqrbf/planner/files.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "mqrbf/planner/escape.hpp"

namespace mqrbf::planner {
namespace {

std::string errno_text(int error) { return std::strerror(error); }

// Closes on every path out, including the early returns.
class Descriptor {
 public:
  explicit Descriptor(int fd) : fd_(fd) {}
  Descriptor(const Descriptor&) = delete;
  Descriptor& operator=(const Descriptor&) = delete;
  ~Descriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }
  // Closing is where NFS reports a failed write; the caller must see that.
  int close() {
    const int result = ::close(fd_);
    fd_ = -1;
    return result;
  }

 private:
  int fd_;
};

const char* kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISFIFO(mode)) return "a FIFO";
  return "not a regular file";
}

std::string size_text(std::size_t bytes) {
  if (bytes % (std::size_t{1} << 20) == 0) return std::to_string(bytes >> 20) + " MiB";
  if (bytes % 1024 == 0) return std::to_string(bytes >> 10) + " KiB";
  return std::to_string(bytes) + " bytes";
}

bool write_all(int fd, std::string_view contents) {
  while (!contents.empty()) {
    const ssize_t written = ::write(fd, contents.data(), contents.size());
    if (written < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    contents.remove_prefix(static_cast<std::size_t>(written));
  }
  return true;
}

// The file a path finally names: symlinks followed one by one, as open() would, but
// also when the last one dangles (writing then creates its target). Relative links are
// relative to the link's directory.
Result<std::filesystem::path> resolve_links(const std::filesystem::path& path) {
  std::filesystem::path current = path;
  for (int hops = 0; hops < 40; ++hops) {  // Linux's own limit (ELOOP)
    struct stat info {};
    if (::lstat(current.c_str(), &info) != 0) {
      if (errno == ENOENT) return current;
      return Error{path_for_message(path) + ": cannot write file (" + errno_text(errno) + ")"};
    }
    if (!S_ISLNK(info.st_mode)) return current;
    std::error_code error;
    const std::filesystem::path link = std::filesystem::read_symlink(current, error);
    if (error) return Error{path_for_message(path) + ": cannot write file (" + error.message() + ")"};
    current = link.is_absolute() ? link : current.parent_path() / link;
  }
  return Error{path_for_message(path) + ": cannot write file (" + errno_text(ELOOP) + ")"};
}

mode_t creation_mode() {
  // What open(O_CREAT, 0666) would give: the umask applies. umask can only be read by
  // setting it; the tool is single-threaded where it writes files.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  return 0666 & ~mask;
}

}  // namespace

std::string path_for_message(const std::filesystem::path& path) {
  const std::string& text = path.native();
  return escape::visible(text) == text ? text : escape::for_message(text);
}

Result<std::string> read_input_file(const std::filesystem::path& path, std::size_t max_bytes) {
  const std::string shown = path_for_message(path);
  // O_NONBLOCK: opening a FIFO without a writer would otherwise wait forever. Cleared
  // below, so reads wait for a writer that is there (a process substitution).
  const Descriptor file(::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY));
  if (file.get() < 0) return Error{shown + ": cannot open file (" + errno_text(errno) + ")"};
  struct stat info {};
  if (::fstat(file.get(), &info) != 0) return Error{shown + ": cannot read file (" + errno_text(errno) + ")"};
  if (!S_ISREG(info.st_mode) && !S_ISFIFO(info.st_mode) && !S_ISCHR(info.st_mode)) {
    return Error{shown + ": is " + kind_of(info.st_mode) + ", not a file to read"};
  }
  const int flags = ::fcntl(file.get(), F_GETFL);
  if (flags < 0 || ::fcntl(file.get(), F_SETFL, flags & ~O_NONBLOCK) != 0) {
    return Error{shown + ": cannot read file (" + errno_text(errno) + ")"};
  }
  // The size a regular file states is a hint only (/proc reports 0); the loop enforces.
  if (S_ISREG(info.st_mode) && static_cast<std::uintmax_t>(info.st_size) > max_bytes) {
    return Error{shown + ": larger than " + size_text(max_bytes) + ", the limit for an input file"};
  }
  std::string text;
  char buffer[65536];
  for (;;) {
    const ssize_t count = ::read(file.get(), buffer, sizeof buffer);
    if (count < 0) {
      if (errno == EINTR) continue;
      return Error{shown + ": cannot read file (" + errno_text(errno) + ")"};
    }
    if (count == 0) break;
    if (text.size() + static_cast<std::size_t>(count) > max_bytes) {
      return Error{shown + ": larger than " + size_text(max_bytes) + ", the limit for an input file"};
    }
    text.append(buffer, static_cast<std::size_t>(count));
  }
  return text;
}

Result<std::vector<std::byte>> read_input_bytes(const std::filesystem::path& path, std::size_t max_bytes) {
  Result<std::string> text = read_input_file(path, max_bytes);
  if (!text) return text.error();
  std::vector<std::byte> bytes(text->size());
  if (!text->empty()) std::memcpy(bytes.data(), text->data(), text->size());
  return bytes;
}

namespace {

// Where write_file_atomically puts the bytes: straight into a character device or FIFO,
// or a temporary file beside the target that is then renamed over it.
struct OutputTarget {
  bool direct = false;
  std::filesystem::path target;
  mode_t mode = 0;
  std::filesystem::path directory() const { return target.has_parent_path() ? target.parent_path() : "."; }
};

Result<OutputTarget> output_target(const std::filesystem::path& path, const std::string& shown) {
  const auto failure = [&shown](const std::string& why) { return Error{shown + ": cannot write file (" + why + ")"}; };
  OutputTarget out;
  out.mode = creation_mode();
  struct stat info {};
  if (::stat(path.c_str(), &info) == 0) {
    if (S_ISCHR(info.st_mode) || S_ISFIFO(info.st_mode)) {
      // Nothing to replace: the bytes go where the user pointed (a pipe, a terminal,
      // /dev/stdout, whose /proc/self/fd link names no file that could be renamed).
      out.direct = true;
      out.target = path;
      return out;
    }
    if (!S_ISREG(info.st_mode)) {
      return Error{shown + ": is " + std::string(kind_of(info.st_mode)) + "; refusing to write over it"};
    }
    // The file itself, through any symlinks: it is replaced, the links stay links.
    char* real = ::realpath(path.c_str(), nullptr);
    if (real == nullptr) return failure(errno_text(errno));
    out.target = real;
    std::free(real);
    out.mode = info.st_mode & 07777;
  } else if (errno == ENOENT) {
    // A new file, or a symlink whose target is yet to be created.
    Result<std::filesystem::path> resolved = resolve_links(path);
    if (!resolved) return resolved.error();
    out.target = *resolved;
  } else {
    return failure(errno_text(errno));
  }
  return out;
}

}  // namespace

Result<bool> check_output_path(const std::filesystem::path& path) {
  const std::string shown = path_for_message(path);
  const Result<OutputTarget> out = output_target(path, shown);
  if (!out) return out.error();
  // What the write will need: the device or FIFO writable, or a directory to create the
  // temporary file in and rename it.
  const std::filesystem::path& probe = out->direct ? out->target : out->directory();
  struct stat info {};
  if (!out->direct && ::stat(probe.c_str(), &info) == 0 && !S_ISDIR(info.st_mode)) {
    return Error{shown + ": cannot write file (" + errno_text(ENOTDIR) + ")"};
  }
  if (::access(probe.c_str(), out->direct ? W_OK : W_OK | X_OK) != 0) {
    return Error{shown + ": cannot write file (" + errno_text(errno) + ")"};
  }
  return true;
}

Result<bool> write_file_atomically(const std::filesystem::path& path, std::string_view contents) {
  const std::string shown = path_for_message(path);
  const auto failure = [&shown](const std::string& why) { return Error{shown + ": cannot write file (" + why + ")"}; };
  const Result<OutputTarget> resolved = output_target(path, shown);
  if (!resolved) return resolved.error();
  if (resolved->direct) {
    Descriptor out(::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY));
    if (out.get() < 0) return failure(errno_text(errno));
    if (!write_all(out.get(), contents)) return failure(errno_text(errno));
    if (out.close() != 0) return failure(errno_text(errno));
    return true;
  }
  const std::filesystem::path& target = resolved->target;
  const mode_t mode = resolved->mode;
  const std::filesystem::path directory = resolved->directory();
  std::string temporary = (directory / ("." + target.filename().string() + ".XXXXXX")).string();
  Descriptor out(::mkostemp(temporary.data(), O_CLOEXEC));
  if (out.get() < 0) return failure(errno_text(errno));
  const auto discard = [&](int error) {
    ::unlink(temporary.c_str());
    return failure(errno_text(error));
  };
  if (!write_all(out.get(), contents)) return discard(errno);
  if (::fchmod(out.get(), mode) != 0) return discard(errno);
  // fsync before rename: a crash must leave the old file or the new one, never a
  // renamed empty one (ext4 with delayed allocation).
  if (::fsync(out.get()) != 0) return discard(errno);
  if (out.close() != 0) return discard(errno);
  if (::rename(temporary.c_str(), target.c_str()) != 0) return discard(errno);
  // The rename itself is durable once the directory is; a failure here changes nothing
  // the user can act on, so it is not reported.
  if (const int dir = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
  return true;
}

}  // namespace mqrbf::planner
