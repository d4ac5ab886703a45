// The example rig's wire: a microcontroller on a serial port (a USB CDC device,
// /dev/ttyACM0; in the test a pseudo-terminal), small frames with a CRC.
//
//   frame   = 0xA5 0x5A | type u8 | seq u16 | len u8 | payload[len] | crc u32
//   crc     = CRC-32 (zlib's crc32, the IEEE 802.3 polynomial; an MCU's CRC unit
//             computes the same) over type .. payload; little endian throughout.
//   'S'  host -> device   sample request, no payload; the device answers with 'R', same seq
//   'R'  device -> host   status u8 (kStatusSensorFault, ...) | joints u8 | per joint:
//                         encoder counts i32, velocity estimate f32 [rad/s or m/s]
//   'U'  host -> device   inputs u8 | per input: f32 (V, N*m); held until the next
//
// The byte stream is a serial port (a tty in raw mode) or, for a device whose far end is
// a process on the same host (the simulated device of the tests), a UNIX-domain stream
// socket: the same frames, reads and writes.
//
// A frame whose CRC does not match is dropped whole and counted; the reader then
// looks for the next 0xA5 0x5A, so one broken frame costs that frame alone.
// Nothing here allocates after construction; nothing throws but open().
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace peic::device {

inline constexpr std::uint8_t kSync0 = 0xA5, kSync1 = 0x5A;
inline constexpr std::uint8_t kSampleRequest = 'S', kReading = 'R', kAmplifier = 'U';
inline constexpr int kMaxPayload = 96;
inline constexpr int kHeader = 6, kTrailer = 4;
inline constexpr int kMaxFrame = kHeader + kMaxPayload + kTrailer;
inline constexpr int kMaxChannels = 8;

/// Encodes one frame into out (at least kMaxFrame bytes); returns its size (0: payload too long).
int encode_frame(std::uint8_t type, std::uint16_t seq, const std::uint8_t* payload, int len, std::uint8_t* out) noexcept;

struct Frame {
  std::uint8_t type = 0;
  std::uint16_t seq = 0;
  int len = 0;
  std::uint8_t payload[kMaxPayload] = {};
};

/// Splits a byte stream into frames; counts what it drops.
class FrameReader {
 public:
  /// Adds received bytes (the buffer holds 4 frames; older unparsed bytes beyond it are dropped).
  void feed(const std::uint8_t* data, int size) noexcept;
  /// The next whole, intact frame; false when none is there yet.
  bool next(Frame& out) noexcept;
  /// Feeds a read's bytes a frame's length at a time and hands each whole frame to
  /// on_frame(const Frame&) as it completes: a burst of any size (a link that delivers what
  /// queued up while its reader waited) loses nothing to the buffer's size.
  template <class OnFrame>
  void feed_each(const std::uint8_t* data, int size, OnFrame&& on_frame) noexcept {
    Frame f;
    for (int off = 0; off < size; off += kMaxFrame) {
      feed(data + off, size - off < kMaxFrame ? size - off : kMaxFrame);
      while (next(f)) on_frame(f);
    }
  }

  std::uint64_t frames() const noexcept { return frames_; }
  std::uint64_t crc_errors() const noexcept { return crc_errors_; }       ///< frames dropped: CRC mismatch
  std::uint64_t bytes_skipped() const noexcept { return skipped_; }     ///< bytes between frames (resync)

 private:
  static constexpr int kBuffer = 4 * kMaxFrame;
  std::uint8_t buf_[kBuffer] = {};
  int size_ = 0;
  std::uint64_t frames_ = 0, crc_errors_ = 0, skipped_ = 0;
  void drop(int n) noexcept;
};

/// Little-endian fields of a payload.
void put_u16(std::uint8_t* p, std::uint16_t v) noexcept;
void put_i32(std::uint8_t* p, std::int32_t v) noexcept;
void put_f32(std::uint8_t* p, float v) noexcept;
std::uint16_t get_u16(const std::uint8_t* p) noexcept;
std::int32_t get_i32(const std::uint8_t* p) noexcept;
float get_f32(const std::uint8_t* p) noexcept;

/// A serial port in raw mode (termios: no echo, no line editing, 8N1), non-blocking; or a
/// UNIX-domain stream socket carrying the same bytes.
class SerialPort {
 public:
  /// Opens path: a tty (/dev/ttyACM0, /dev/ttyUSB0, a pseudo-terminal's slave), set to raw
  /// mode, or a listening UNIX-domain socket, connected to; throws peic::Error naming the
  /// path and the reason.
  explicit SerialPort(const std::string& path);
  /// An open descriptor (a pseudo-terminal's master side, an accepted socket); the port owns it.
  explicit SerialPort(int fd) noexcept;
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  /// Writes a whole frame or nothing (the port's buffer full: false, counted by the caller).
  bool write(const std::uint8_t* data, int size) noexcept;
  /// Reads what is there (never waits); -1: the other end is gone (a socket's end of file too).
  int read(std::uint8_t* data, int size) noexcept;
  /// Waits until bytes are there or the absolute CLOCK_MONOTONIC time until_ns. 1: readable,
  /// 0: the time came, -1: the other end is gone.
  int wait_readable(std::int64_t until_ns) noexcept;
  int fd() const noexcept { return fd_; }

 private:
  int fd_ = -1;
  bool socket_ = false;
};

/// Sets a tty descriptor to raw mode (shared by both ends); false on failure (errno set).
bool make_raw(int fd) noexcept;

/// A listening UNIX-domain stream socket at path (an old socket file there is replaced);
/// throws peic::Error naming the path and the reason. The caller closes it.
int listen_unix(const std::string& path);

}  // namespace peic::device
