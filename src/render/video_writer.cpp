#include "peic/render/video_writer.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "peic/core/error.hpp"

extern char** environ;

namespace peic::render {

void VideoOptions::validate() const {
  if (!(fps > 0.0 && fps <= 240.0)) throw Error("video options: fps must be in (0, 240], got " + std::to_string(fps));
  if (crf < 0 || crf > 51) throw Error("video options: crf must be in [0, 51], got " + std::to_string(crf));
  if (ffmpeg.empty()) throw Error("video options: ffmpeg must name the program");
}

VideoWriter::VideoWriter(const std::string& path, int width, int height, const VideoOptions& options)
    : path_(path), width_(width), height_(height) {
  options.validate();
  if (width <= 0 || height <= 0 || width % 2 != 0 || height % 2 != 0)
    throw Error(path + ": the frame size must be even and positive for H.264 (4:2:0), got " + std::to_string(width) +
                " x " + std::to_string(height));
  tmp_path_ = path + ".part." + std::to_string(::getpid());
  log_path_ = tmp_path_ + ".log";
  // ffmpeg's stdin is a socket, not a pipe: send(MSG_NOSIGNAL) makes a stopped ffmpeg an error
  // of write() without touching this process's SIGPIPE disposition.
  int stream_fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, stream_fds) != 0)
    throw Error(path + ": socketpair: " + std::strerror(errno));
  const int log_fd = ::open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) {
    ::close(stream_fds[0]);
    ::close(stream_fds[1]);
    throw Error(log_path_ + ": cannot write: " + std::strerror(errno));
  }
  char rate[32], size[32], crf[8];
  std::snprintf(rate, sizeof rate, "%.6g", options.fps);
  std::snprintf(size, sizeof size, "%dx%d", width, height);
  std::snprintf(crf, sizeof crf, "%d", options.crf);
  std::vector<std::string> args = {options.ffmpeg, "-nostdin", "-hide_banner", "-loglevel", "error", "-y",
                                   "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", size, "-r", rate, "-i", "pipe:0",
                                   "-an", "-c:v", "libx264", "-preset", "medium", "-crf", crf,
                                   "-pix_fmt", "yuv420p", "-movflags", "+faststart", "-f", "mp4", tmp_path_};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, stream_fds[0], STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&actions, log_fd, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, log_fd, STDERR_FILENO);
  const int rc = posix_spawnp(&pid_, options.ffmpeg.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(stream_fds[0]);
  ::close(log_fd);
  if (rc != 0) {
    ::close(stream_fds[1]);
    ::unlink(log_path_.c_str());
    pid_ = -1;
    throw Error(path + ": cannot start " + options.ffmpeg + " (" + std::strerror(rc) +
                "): the videos are encoded by ffmpeg; install the Debian package ffmpeg (scripts/setup)");
  }
  stdin_fd_ = stream_fds[1];
}

VideoWriter::~VideoWriter() {
  if (pid_ > 0) {
    stop_ffmpeg();
    ::unlink(tmp_path_.c_str());
  }
  if (!log_path_.empty()) ::unlink(log_path_.c_str());
}

void VideoWriter::stop_ffmpeg() {
  if (stdin_fd_ >= 0) ::close(stdin_fd_);
  stdin_fd_ = -1;
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
  }
  pid_ = -1;
}

void VideoWriter::fail(const std::string& what) {
  std::string said;
  {
    std::ifstream log(log_path_);
    std::ostringstream text;
    text << log.rdbuf();
    said = text.str();
  }
  while (!said.empty() && (said.back() == '\n' || said.back() == ' ')) said.pop_back();
  stop_ffmpeg();
  ::unlink(tmp_path_.c_str());
  throw Error(path_ + ": " + what + (said.empty() ? std::string() : ": ffmpeg said: " + said));
}

void VideoWriter::write(const unsigned char* rgb) {
  if (stdin_fd_ < 0) throw Error(path_ + ": the video is finished");
  const std::size_t bytes = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_) * 3;
  std::size_t done = 0;
  while (done < bytes) {
    const ssize_t n = ::send(stdin_fd_, rgb + done, bytes - done, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("ffmpeg stopped taking frames at frame " + std::to_string(frames_));
    done += static_cast<std::size_t>(n);
  }
  ++frames_;
}

void VideoWriter::finish() {
  if (pid_ <= 0) throw Error(path_ + ": the video is finished");
  ::close(stdin_fd_);
  stdin_fd_ = -1;
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0) {
    if (errno != EINTR) fail(std::string("waiting for ffmpeg: ") + std::strerror(errno));
  }
  pid_ = -1;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    fail(WIFEXITED(status) ? "ffmpeg failed with exit status " + std::to_string(WEXITSTATUS(status))
                           : "ffmpeg was killed by signal " + std::to_string(WTERMSIG(status)));
  if (frames_ == 0) fail("no frames were written");
  if (std::rename(tmp_path_.c_str(), path_.c_str()) != 0)
    fail(std::string("cannot move the video into place: ") + std::strerror(errno));
}

}  // namespace peic::render
