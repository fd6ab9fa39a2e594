#pragma once

// A bound IPv4 UDP socket, closed on destruction: the X-Plane bridge's input and both ends of
// the cyclic drive protocol (docs/drives.md).

#include <netinet/in.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace stewart {

// "A.B.C.D:PORT" as a socket address; throws std::runtime_error naming the text.
sockaddr_in ParseHostPort(const std::string& host_port);

class UdpSocket {
 public:
  // Bound to address:port (port 0: any free port). Throws std::runtime_error with the reason.
  UdpSocket(const std::string& address, int port);
  explicit UdpSocket(const std::string& host_port);
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  int fd() const { return fd_; }
  int local_port() const;

  // Sends one datagram to `to`; false (errno set) when the kernel refused it.
  bool SendTo(std::span<const std::uint8_t> bytes, const sockaddr_in& to) const;
  // Waits up to timeout_ms (0: not at all, -1: for ever) for one datagram; its size, or -1
  // when none came (or EINTR). *from: its sender.
  long Receive(std::span<std::uint8_t> buffer, int timeout_ms, sockaddr_in* from) const;

 private:
  int fd_ = -1;
};

// The same address and port.
bool SameEndpoint(const sockaddr_in& a, const sockaddr_in& b);
std::string ToString(const sockaddr_in& address);

}  // namespace stewart
