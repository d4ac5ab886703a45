// The device example's frames (examples/device_driver/serial_protocol.hpp): a frame
// goes through as written; a frame with one flipped bit is dropped and counted, and
// costs that frame alone; garbage between frames is skipped; a header that cannot be
// one (length beyond the maximum) does not stall the reader; the byte buffer never
// overflows, and a burst of frames read at once loses none. And the port: raw mode over
// a real pseudo-terminal pair; a UNIX-domain socket, whose closed end reads as gone.
#include "serial_protocol.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <vector>

#include "peic/core/error.hpp"
#include "peic/rt/periodic_clock.hpp"

namespace peic::device {
namespace {

std::vector<std::uint8_t> frame(std::uint8_t type, std::uint16_t seq, const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> out(kMaxFrame);
  const int n = encode_frame(type, seq, payload.data(), static_cast<int>(payload.size()), out.data());
  out.resize(static_cast<std::size_t>(n));
  return out;
}

std::vector<std::uint8_t> reading_payload(std::int32_t counts, float velocity) {
  std::vector<std::uint8_t> p(2 + 8);
  p[0] = 0;
  p[1] = 1;
  put_i32(p.data() + 2, counts);
  put_f32(p.data() + 6, velocity);
  return p;
}

// Reads port until one whole frame came (at most 2 s).
void receive_one(SerialPort& port, Frame& out) {
  FrameReader r;
  const std::int64_t until = rt::monotonic_ns() + 2'000'000'000;
  while (!r.next(out)) {
    ASSERT_EQ(port.wait_readable(until), 1) << "nothing arrived within 2 s";
    std::uint8_t buf[256];
    const int n = port.read(buf, sizeof buf);
    ASSERT_GE(n, 0);
    r.feed(buf, n);
  }
}

TEST(SerialFrames, AFrameGoesThroughAsWritten) {
  FrameReader r;
  const auto f = frame(kReading, 513, reading_payload(-4095, 1.25f));
  EXPECT_EQ(f.size(), static_cast<std::size_t>(kHeader + 10 + kTrailer));
  r.feed(f.data(), static_cast<int>(f.size()));
  Frame out;
  ASSERT_TRUE(r.next(out));
  EXPECT_EQ(out.type, kReading);
  EXPECT_EQ(out.seq, 513);
  ASSERT_EQ(out.len, 10);
  EXPECT_EQ(get_i32(out.payload + 2), -4095);
  EXPECT_EQ(get_f32(out.payload + 6), 1.25f);
  EXPECT_FALSE(r.next(out));
  EXPECT_EQ(r.frames(), 1u);
  EXPECT_EQ(r.crc_errors(), 0u);
}

TEST(SerialFrames, AFrameArrivingInPiecesIsWhole) {
  FrameReader r;
  const auto f = frame(kAmplifier, 7, {1, 0, 0, 0x80, 0x3f});
  Frame out;
  for (std::size_t i = 0; i < f.size(); ++i) {
    EXPECT_FALSE(r.next(out)) << "a frame before its last byte, at " << i;
    r.feed(&f[i], 1);
  }
  ASSERT_TRUE(r.next(out));
  EXPECT_EQ(get_f32(out.payload + 1), 1.0f);
}

TEST(SerialFrames, EveryFlippedBitIsDroppedCountedAndCostsThatFrameAlone) {
  const auto good = frame(kReading, 1, reading_payload(100, 0.5f));
  for (std::size_t byte = 0; byte < good.size(); ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      auto bad = good;
      bad[byte] ^= static_cast<std::uint8_t>(1 << bit);
      FrameReader r;
      r.feed(bad.data(), static_cast<int>(bad.size()));
      for (int seq = 2; seq <= 9; ++seq) {
        const auto next = frame(kReading, static_cast<std::uint16_t>(seq), reading_payload(100 + seq, 0.5f));
        r.feed(next.data(), static_cast<int>(next.size()));
      }
      Frame out;
      std::vector<int> seqs;
      while (r.next(out)) seqs.push_back(out.seq);
      const std::string where = "byte " + std::to_string(byte) + " bit " + std::to_string(bit);
      ASSERT_FALSE(seqs.empty()) << where;
      EXPECT_EQ(seqs.back(), 9) << where << ": the stream was not taken up again";
      for (int s : seqs) EXPECT_NE(s, 1) << "a broken frame was accepted: " << where;
      if (byte != 5) {  // anything but the length: exactly that frame is lost
        EXPECT_EQ(seqs, (std::vector<int>{2, 3, 4, 5, 6, 7, 8, 9})) << where;
        EXPECT_EQ(r.crc_errors(), byte >= 2 ? 1u : 0u) << where;
      }  // a flipped length may take the frames within its false length with it
    }
  }
}

TEST(SerialFrames, GarbageBetweenFramesIsSkippedAndAnImpossibleLengthDoesNotStall) {
  FrameReader r;
  const std::uint8_t junk[] = {0x00, 0xA5, 0x11, 0xA5, 0x5A, 'R', 0, 0, 250, 0xff, 0x13};  // len 250 > max
  r.feed(junk, sizeof junk);
  const auto f = frame(kReading, 9, reading_payload(5, 0.0f));
  r.feed(f.data(), static_cast<int>(f.size()));
  Frame out;
  ASSERT_TRUE(r.next(out));
  EXPECT_EQ(out.seq, 9);
  EXPECT_GT(r.bytes_skipped(), 0u);
}

TEST(SerialFrames, AFloodOfBytesNeverOverflowsTheBuffer) {
  FrameReader r;
  std::vector<std::uint8_t> noise(10000, 0xA5);
  r.feed(noise.data(), static_cast<int>(noise.size()));
  for (int i = 0; i < 50; ++i) r.feed(noise.data(), 37);
  Frame out;
  EXPECT_FALSE(r.next(out));
  const auto f = frame(kReading, 4, reading_payload(1, 0.0f));
  r.feed(f.data(), static_cast<int>(f.size()));
  ASSERT_TRUE(r.next(out));
  EXPECT_EQ(out.seq, 4);
  EXPECT_EQ(encode_frame(kReading, 0, noise.data(), kMaxPayload + 1, noise.data()), 0);
}

TEST(SerialFrames, ABurstOfFramesReadAtOnceLosesNone) {
  // what a link delivers after its reader waited: 40 replies (1120 bytes, over twice the
  // reader's buffer) in one read
  std::vector<std::uint8_t> burst;
  for (int i = 0; i < 40; ++i) {
    const auto f = frame(kReading, static_cast<std::uint16_t>(i), reading_payload(i, 0.5f * i));
    burst.insert(burst.end(), f.begin(), f.end());
  }
  FrameReader r;
  std::vector<int> seen;
  r.feed_each(burst.data(), static_cast<int>(burst.size()), [&](const Frame& f) {
    seen.push_back(f.seq);
    EXPECT_EQ(get_i32(f.payload + 2), f.seq);
  });
  ASSERT_EQ(seen.size(), 40u);
  for (int i = 0; i < 40; ++i) EXPECT_EQ(seen[static_cast<std::size_t>(i)], i);
  EXPECT_EQ(r.bytes_skipped(), 0u);
  EXPECT_EQ(r.crc_errors(), 0u);
}

TEST(SerialPort, FramesCrossAUnixSocketAndItsClosedEndIsGone) {
  const std::string path = ::testing::TempDir() + "peic_serial_protocol_test.sock";
  const int listener = listen_unix(path);
  SerialPort host(path);  // connects
  const int conn = ::accept4(listener, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
  ASSERT_GE(conn, 0);
  ::close(listener);
  ::unlink(path.c_str());
  {
    SerialPort device(conn);
    const auto f = frame(kReading, 77, reading_payload(-5, 1.25f));
    ASSERT_TRUE(device.write(f.data(), static_cast<int>(f.size())));
    Frame out;
    ASSERT_NO_FATAL_FAILURE(receive_one(host, out));
    EXPECT_EQ(out.seq, 77);
    EXPECT_EQ(get_i32(out.payload + 2), -5);
    std::uint8_t none[16];
    EXPECT_EQ(host.wait_readable(rt::monotonic_ns() + 20'000'000), 0);
    EXPECT_EQ(host.read(none, sizeof none), 0);  // nothing there yet is not the end
  }
  // the device closed its end: readable, and gone; writing to it is an error, not a SIGPIPE
  std::uint8_t buf[16];
  EXPECT_EQ(host.wait_readable(rt::monotonic_ns() + 2'000'000'000), 1);
  EXPECT_EQ(host.read(buf, sizeof buf), -1);
  const auto f = frame(kSampleRequest, 1, {});
  EXPECT_FALSE(host.write(f.data(), static_cast<int>(f.size())));
}

TEST(SerialPort, ASocketPathTooLongOrWithNoListenerIsRefusedWithItsName) {
  EXPECT_THROW(listen_unix(std::string(200, 'x')), Error);
  const std::string path = ::testing::TempDir() + "peic_serial_protocol_nobody.sock";
  ::close(listen_unix(path));  // a socket file nobody listens on
  try {
    SerialPort p(path);
    ADD_FAILURE() << path << " accepted with nobody listening";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  ::unlink(path.c_str());
}

TEST(SerialPort, FramesCrossARealPseudoTerminalPairInRawMode) {
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(grantpt(master), 0);
  ASSERT_EQ(unlockpt(master), 0);
  const std::string slave_path = ptsname(master);
  ASSERT_EQ(::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK), 0);
  SerialPort device(master);
  SerialPort host(slave_path);  // raw mode: no echo, no line editing (0x0D, 0x03, 0x7F pass through)
  const auto f = frame(kReading, 0x0D03, {0x0D, 0x03, 0x7F, 0x11, 0x13, 0x0A});
  ASSERT_TRUE(device.write(f.data(), static_cast<int>(f.size())));
  Frame out;
  ASSERT_NO_FATAL_FAILURE(receive_one(host, out));
  EXPECT_EQ(out.seq, 0x0D03);
  ASSERT_EQ(out.len, 6);
  EXPECT_EQ(std::memcmp(out.payload, "\x0D\x03\x7F\x11\x13\x0A", 6), 0);
  // nothing came back to the device: no echo
  std::uint8_t echo[64];
  EXPECT_EQ(device.wait_readable(rt::monotonic_ns() + 20'000'000), 0);
  EXPECT_EQ(device.read(echo, sizeof echo), 0);
}

TEST(SerialPort, AFileThatIsNoTerminalIsRefusedWithItsName) {
  try {
    SerialPort p("/dev/null");
    ADD_FAILURE() << "/dev/null accepted as a serial port";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/null"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SerialPort("/nonexistent/ttyACM9"), Error);
}

}  // namespace
}  // namespace peic::device
