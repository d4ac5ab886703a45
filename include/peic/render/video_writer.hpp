// An MP4 (H.264) written frame by frame through ffmpeg (Debian package ffmpeg):
// raw RGB frames sent to its stdin. The file appears only when the video is
// complete (written beside it, renamed by finish()); a writer destroyed
// unfinished stops ffmpeg and leaves nothing behind.
#pragma once

#include <sys/types.h>

#include <string>

namespace peic::render {

struct VideoOptions {
  double fps = 30.0;              ///< frames per second of the video, (0, 240]
  int crf = 18;                   ///< x264 quality, 0 (lossless) .. 51; 18 looks lossless
  std::string ffmpeg = "ffmpeg";  ///< the program (looked up on PATH)

  /// Throws peic::Error naming the field and the accepted range.
  void validate() const;
};

class VideoWriter {
 public:
  /// Starts ffmpeg. Throws peic::Error if it cannot (not installed: says which package).
  VideoWriter(const std::string& path, int width, int height, const VideoOptions& options);
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// One frame: width x height x 3 bytes, RGB, the top row first. Throws peic::Error with
  /// ffmpeg's own message if it has stopped.
  void write(const unsigned char* rgb);
  /// Ends the stream, waits for ffmpeg and moves the file into place. Throws peic::Error with
  /// ffmpeg's message if it failed (and leaves no file).
  void finish();

  long frames() const { return frames_; }

 private:
  [[noreturn]] void fail(const std::string& what);
  void stop_ffmpeg();
  std::string path_, tmp_path_, log_path_;
  int width_, height_;
  int stdin_fd_ = -1;
  pid_t pid_ = -1;
  long frames_ = 0;
};

}  // namespace peic::render
