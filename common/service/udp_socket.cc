#include "common/service/udp_socket.h"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace stewart {

sockaddr_in ParseHostPort(const std::string& host_port) {
  const size_t colon = host_port.rfind(':');
  sockaddr_in a{};
  a.sin_family = AF_INET;
  const std::string host = colon == std::string::npos ? "" : host_port.substr(0, colon);
  const std::string port = colon == std::string::npos ? "" : host_port.substr(colon + 1);
  const bool digits = !port.empty() && port.size() <= 5 &&
                      port.find_first_not_of("0123456789") == std::string::npos;
  if (!digits || std::stoi(port) > 65535 || inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) {
    throw std::runtime_error("not an IPv4-ADDRESS:PORT: \"" + host_port + "\"");
  }
  a.sin_port = htons(static_cast<std::uint16_t>(std::stoi(port)));
  return a;
}

UdpSocket::UdpSocket(const std::string& address, int port)
    : UdpSocket(address + ":" + std::to_string(port)) {}

UdpSocket::UdpSocket(const std::string& host_port) {
  const sockaddr_in a = ParseHostPort(host_port);
  fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
  if (bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const std::string why = std::strerror(errno);
    close(fd_);
    throw std::runtime_error("cannot bind udp " + host_port + ": " + why);
  }
}

UdpSocket::~UdpSocket() { close(fd_); }

int UdpSocket::local_port() const {
  sockaddr_in a{};
  socklen_t n = sizeof a;
  if (getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &n) != 0) return -1;
  return ntohs(a.sin_port);
}

bool UdpSocket::SendTo(std::span<const std::uint8_t> bytes, const sockaddr_in& to) const {
  const ssize_t n = sendto(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT,
                           reinterpret_cast<const sockaddr*>(&to), sizeof to);
  return n == static_cast<ssize_t>(bytes.size());
}

long UdpSocket::Receive(std::span<std::uint8_t> buffer, int timeout_ms, sockaddr_in* from) const {
  if (timeout_ms != 0) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return -1;
  }
  sockaddr_in a{};
  socklen_t n = sizeof a;
  const ssize_t got = recvfrom(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT | MSG_TRUNC,
                               reinterpret_cast<sockaddr*>(&a), &n);
  if (got < 0) return -1;
  if (from != nullptr) *from = a;
  return static_cast<long>(got);
}

bool SameEndpoint(const sockaddr_in& a, const sockaddr_in& b) {
  return a.sin_addr.s_addr == b.sin_addr.s_addr && a.sin_port == b.sin_port;
}

std::string ToString(const sockaddr_in& a) {
  char host[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &a.sin_addr, host, sizeof host);
  return std::string(host) + ":" + std::to_string(ntohs(a.sin_port));
}

}  // namespace stewart
