// LCM URLs for tests that may run in parallel (ctest -j, two checkouts at once).
// A test that does not need the network uses memq:// (LCM's in-process
// provider: publish queues the message, the same lcm instance's handle()
// dispatches it; its fileno is a pipe, so Node's handleTimeout loop works).
// A test that needs UDP multicast gets a port of its own: PrivateUdpmUrl holds
// a UDP socket bound to a port the kernel picked as free, with SO_REUSEADDR as
// LCM's own receive socket has, so that LCM can bind it too while no other
// process is given it, for as long as the object lives.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

namespace peic::test {

inline constexpr const char* kMemqUrl = "memq://";

class PrivateUdpmUrl {
 public:
  PrivateUdpmUrl() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
    const int one = 1, zero = 0;
    ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
    ::setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_ALL, &zero, sizeof(zero));  // no copies of the test's traffic
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_ANY);
    addr.sin_port = 0;  // the kernel picks a port no socket is bound to
    socklen_t len = sizeof(addr);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 ||
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
      const std::string why = std::strerror(errno);
      ::close(fd_);
      throw std::runtime_error("binding a UDP socket to a free port: " + why);
    }
    port_ = ntohs(addr.sin_port);
    url_ = "udpm://239.255.76.67:" + std::to_string(port_) + "?ttl=0";
  }
  ~PrivateUdpmUrl() { ::close(fd_); }
  PrivateUdpmUrl(const PrivateUdpmUrl&) = delete;
  PrivateUdpmUrl& operator=(const PrivateUdpmUrl&) = delete;

  int port() const { return port_; }
  const std::string& url() const { return url_; }

 private:
  int fd_ = -1;
  int port_ = 0;
  std::string url_;
};

}  // namespace peic::test
