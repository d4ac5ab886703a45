// peic's exception for setup-time failures (bad files, bad configuration).
// Setup code throws peic::Error with a message that names the file or value
// and says what to do; the real-time path never throws.
#pragma once

#include <stdexcept>
#include <string>

namespace peic {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Error in a file: the message starts with "<path>: ".
class FileError : public Error {
 public:
  FileError(const std::string& path, const std::string& what) : Error(path + ": " + what), path_(path) {}
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace peic
