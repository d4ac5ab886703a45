#include "serial_protocol.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <termios.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "peic/core/error.hpp"

namespace peic::device {

namespace {
std::uint32_t crc_of(const std::uint8_t* data, int size) noexcept {
  return static_cast<std::uint32_t>(crc32(0L, data, static_cast<uInt>(size)));
}
std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24;
}
void put_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
}  // namespace

void put_u16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_i32(std::uint8_t* p, std::int32_t v) noexcept { put_u32(p, static_cast<std::uint32_t>(v)); }
void put_f32(std::uint8_t* p, float v) noexcept {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  put_u32(p, u);
}
std::uint16_t get_u16(const std::uint8_t* p) noexcept { return static_cast<std::uint16_t>(p[0] | p[1] << 8); }
std::int32_t get_i32(const std::uint8_t* p) noexcept { return static_cast<std::int32_t>(get_u32(p)); }
float get_f32(const std::uint8_t* p) noexcept {
  const std::uint32_t u = get_u32(p);
  float v;
  std::memcpy(&v, &u, 4);
  return v;
}

int encode_frame(std::uint8_t type, std::uint16_t seq, const std::uint8_t* payload, int len, std::uint8_t* out) noexcept {
  if (len < 0 || len > kMaxPayload) return 0;
  out[0] = kSync0;
  out[1] = kSync1;
  out[2] = type;
  put_u16(out + 3, seq);
  out[5] = static_cast<std::uint8_t>(len);
  if (len > 0) std::memcpy(out + kHeader, payload, static_cast<std::size_t>(len));
  put_u32(out + kHeader + len, crc_of(out + 2, kHeader - 2 + len));
  return kHeader + len + kTrailer;
}

void FrameReader::feed(const std::uint8_t* data, int size) noexcept {
  if (size <= 0) return;
  if (size >= kBuffer) {  // more than the buffer holds: the newest bytes
    skipped_ += static_cast<std::uint64_t>(size_ + size - kBuffer);
    data += size - kBuffer;
    size = kBuffer;
    size_ = 0;
  } else if (size_ + size > kBuffer) {
    drop(size_ + size - kBuffer);  // the oldest unparsed bytes
  }
  std::memcpy(buf_ + size_, data, static_cast<std::size_t>(size));
  size_ += size;
}

void FrameReader::drop(int n) noexcept {
  if (n >= size_) {
    skipped_ += static_cast<std::uint64_t>(size_);
    size_ = 0;
    return;
  }
  skipped_ += static_cast<std::uint64_t>(n);
  std::memmove(buf_, buf_ + n, static_cast<std::size_t>(size_ - n));
  size_ -= n;
}

bool FrameReader::next(Frame& out) noexcept {
  for (;;) {
    int start = 0;  // the next sync pair
    while (start + 1 < size_ && !(buf_[start] == kSync0 && buf_[start + 1] == kSync1)) ++start;
    if (start > 0) drop(start);
    if (size_ < kHeader) return false;
    const int len = buf_[5];
    if (len > kMaxPayload) {  // not a frame's header: look further
      drop(1);
      continue;
    }
    const int total = kHeader + len + kTrailer;
    if (size_ < total) return false;
    if (crc_of(buf_ + 2, kHeader - 2 + len) != get_u32(buf_ + kHeader + len)) {
      ++crc_errors_;  // a broken frame: dropped whole (as MAVLink's parser does); then the next sync pair
      std::memmove(buf_, buf_ + total, static_cast<std::size_t>(size_ - total));
      size_ -= total;
      continue;
    }
    out.type = buf_[2];
    out.seq = get_u16(buf_ + 3);
    out.len = len;
    std::memcpy(out.payload, buf_ + kHeader, static_cast<std::size_t>(len));
    std::memmove(buf_, buf_ + total, static_cast<std::size_t>(size_ - total));
    size_ -= total;
    ++frames_;
    return true;
  }
}

bool make_raw(int fd) noexcept {
  termios t{};
  if (tcgetattr(fd, &t) != 0) return false;
  cfmakeraw(&t);
  cfsetispeed(&t, B921600);
  cfsetospeed(&t, B921600);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  return tcsetattr(fd, TCSANOW, &t) == 0;
}

namespace {
bool is_socket(int fd) noexcept {
  struct stat st {};
  return ::fstat(fd, &st) == 0 && S_ISSOCK(st.st_mode);
}
sockaddr_un unix_address(const std::string& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof a.sun_path)
    throw Error("socket " + path + ": a UNIX socket's path must have 1 to " + std::to_string(sizeof a.sun_path - 1) +
                " characters; choose a shorter one");
  std::memcpy(a.sun_path, path.c_str(), path.size());
  return a;
}
}  // namespace

int listen_unix(const std::string& path) {
  const sockaddr_un a = unix_address(path);
  ::unlink(path.c_str());
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0 || ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0 || ::listen(fd, 1) != 0) {
    const std::string why = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    throw Error("socket " + path + ": cannot listen (" + why + ")");
  }
  return fd;
}

SerialPort::SerialPort(int fd) noexcept : fd_(fd), socket_(is_socket(fd)) {}

SerialPort::SerialPort(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISSOCK(st.st_mode)) {
    const sockaddr_un a = unix_address(path);
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0 || ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0 ||
        ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) | O_NONBLOCK) != 0) {
      const std::string why = std::strerror(errno);
      if (fd_ >= 0) ::close(fd_);
      fd_ = -1;
      throw Error("socket " + path + ": cannot connect (" + why + "); is the device listening?");
    }
    socket_ = true;
    return;
  }
  fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) throw Error("serial port " + path + ": cannot open (" + std::strerror(errno) + ")");
  if (!isatty(fd_) || !make_raw(fd_)) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
    throw Error("serial port " + path + ": not a terminal in raw mode (" + why + ")");
  }
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

bool SerialPort::write(const std::uint8_t* data, int size) noexcept {
  // a socket whose reader is gone: an error here, not a SIGPIPE
  const ssize_t n = socket_ ? ::send(fd_, data, static_cast<std::size_t>(size), MSG_NOSIGNAL)
                            : ::write(fd_, data, static_cast<std::size_t>(size));
  return n == size;
}

int SerialPort::read(std::uint8_t* data, int size) noexcept {
  const ssize_t n = ::read(fd_, data, static_cast<std::size_t>(size));
  if (n > 0) return static_cast<int>(n);
  if (n == 0) return socket_ && size > 0 ? -1 : 0;  // a socket's end of file: the other end closed
  return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR ? 0 : -1;
}

int SerialPort::wait_readable(std::int64_t until_ns) noexcept {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  const std::int64_t left = until_ns - (std::int64_t(now.tv_sec) * 1'000'000'000 + now.tv_nsec);
  if (left <= 0) return 0;
  pollfd p{fd_, POLLIN, 0};
  const timespec timeout{static_cast<time_t>(left / 1'000'000'000), static_cast<long>(left % 1'000'000'000)};
  const int r = ppoll(&p, 1, &timeout, nullptr);
  if (r <= 0) return 0;  // the time came (or a signal: the caller looks again)
  if (p.revents & POLLIN) return 1;
  return (p.revents & (POLLHUP | POLLERR | POLLNVAL)) ? -1 : 0;
}

}  // namespace peic::device
