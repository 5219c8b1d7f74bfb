#include "softwalk/hal/can/frame_link.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace softwalk::hal::can {

static_assert(error_class::kTxTimeout == CAN_ERR_TX_TIMEOUT, "mirror of linux/can/error.h");
static_assert(error_class::kController == CAN_ERR_CRTL, "mirror of linux/can/error.h");
static_assert(error_class::kBusOff == CAN_ERR_BUSOFF, "mirror of linux/can/error.h");
static_assert(error_class::kRestarted == CAN_ERR_RESTARTED, "mirror of linux/can/error.h");

namespace {

bool setNonBlocking(int fd) {
  const int flags = ::fcntl(fd, F_GETFL, 0);
  return flags >= 0 && ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) == 0;
}

std::string errnoText(int e) { return std::string(std::strerror(e)); }

}  // namespace

FrameLink::~FrameLink() { close(); }

FrameLink::FrameLink(FrameLink&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), last_errno_(other.last_errno_), name_(std::move(other.name_)) {}

FrameLink& FrameLink::operator=(FrameLink&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
    last_errno_ = other.last_errno_;
    name_ = std::move(other.name_);
  }
  return *this;
}

void FrameLink::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool FrameLink::openSocketCan(const std::string& interface, std::string& error) {
  close();
  name_ = interface;
  if (interface.empty() || interface.size() >= IFNAMSIZ) {
    error = "CAN interface name \"" + interface + "\" must have 1 to " +
            std::to_string(IFNAMSIZ - 1) + " characters";
    return false;
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    // The essence first: the HAL's error text is bounded.
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT)
      error = "this kernel has no SocketCAN (socket(PF_CAN): " + errnoText(e) +
              "); modprobe can_raw, or use the LCM HAL";
    else
      error = "cannot open a SocketCAN socket (socket(PF_CAN, SOCK_RAW, CAN_RAW): " + errnoText(e) + ")";
    return false;
  }
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, interface.c_str(), interface.size() + 1);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
    const int e = errno;
    ::close(fd);
    error = "no such CAN interface (" + errnoText(e) + "); set it up: ip link set " + interface +
            " type can bitrate 1000000 restart-ms 100 && ip link set " + interface + " up";
    return false;
  }
  // Error frames: bus-off and restarts latch a fault in the HAL; controller problems and
  // TX timeouts are counted.
  const can_err_mask_t mask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_BUSOFF | CAN_ERR_RESTARTED;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof(mask)) < 0) {
    const int e = errno;
    ::close(fd);
    error = interface + ": cannot enable CAN error frames (" + errnoText(e) + ")";
    return false;
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) < 0) {
    const int e = errno;
    ::close(fd);
    error = interface + ": cannot bind the CAN socket (" + errnoText(e) + ")";
    return false;
  }
  fd_ = fd;
  return true;
}

bool FrameLink::adopt(int fd, const std::string& name, std::string& error) {
  close();
  name_ = name;
  if (fd < 0 || !setNonBlocking(fd)) {
    error = name + ": not a usable file descriptor (" + errnoText(errno) + ")";
    if (fd >= 0) ::close(fd);
    return false;
  }
  fd_ = fd;
  return true;
}

IoResult FrameLink::send(const CanFrame& frame) {
  if (fd_ < 0) return IoResult::Failed;
  can_frame raw{};
  raw.can_id = frame.id & CAN_SFF_MASK;
  raw.can_dlc = frame.dlc > 8 ? 8 : frame.dlc;
  std::memcpy(raw.data, frame.data, 8);
  const ssize_t n = ::send(fd_, &raw, sizeof(raw), MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(sizeof(raw))) return IoResult::Frame;
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
    last_errno_ = errno;
    return IoResult::Empty;
  }
  last_errno_ = n < 0 ? errno : EIO;
  return IoResult::Failed;
}

IoResult FrameLink::sendErrorFrame(uint32_t error_classes) {
  if (fd_ < 0) return IoResult::Failed;
  can_frame raw{};
  raw.can_id = CAN_ERR_FLAG | (error_classes & CAN_ERR_MASK);
  raw.can_dlc = CAN_ERR_DLC;
  const ssize_t n = ::send(fd_, &raw, sizeof(raw), MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(sizeof(raw))) return IoResult::Frame;
  last_errno_ = n < 0 ? errno : EIO;
  return n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK) ? IoResult::Empty : IoResult::Failed;
}

IoResult FrameLink::receive(CanFrame& frame, uint32_t& error_classes) {
  if (fd_ < 0) return IoResult::Failed;
  can_frame raw{};
  const ssize_t n = ::recv(fd_, &raw, sizeof(raw), MSG_DONTWAIT);
  if (n < 0) {
    last_errno_ = errno;
    return errno == EAGAIN || errno == EWOULDBLOCK ? IoResult::Empty : IoResult::Failed;
  }
  if (n != static_cast<ssize_t>(sizeof(raw))) {
    last_errno_ = n == 0 ? EPIPE : EMSGSIZE;  // peer closed, or not a can_frame record
    return IoResult::Failed;
  }
  if (raw.can_id & CAN_ERR_FLAG) {
    error_classes = raw.can_id & CAN_ERR_MASK;
    return IoResult::ErrorFrame;
  }
  if ((raw.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) || raw.can_dlc > 8) {
    last_errno_ = EPROTO;
    return IoResult::Failed;
  }
  frame.id = raw.can_id & CAN_SFF_MASK;
  frame.dlc = raw.can_dlc;
  std::memcpy(frame.data, raw.data, 8);
  return IoResult::Frame;
}

bool makeFramePair(FrameLink& a, FrameLink& b, const std::string& name, std::string& error) {
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, fds) != 0) {
    error = name + ": socketpair failed (" + errnoText(errno) + ")";
    return false;
  }
  // Room for a few ticks of traffic of a full bus either way (a record costs far more
  // than its 16 bytes in AF_UNIX buffers).
  const int bytes = 1 << 20;
  for (int fd : fds) {
    ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &bytes, sizeof(bytes));
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof(bytes));
  }
  if (!a.adopt(fds[0], name + " (host end)", error)) {
    ::close(fds[1]);
    return false;
  }
  return b.adopt(fds[1], name + " (device end)", error);
}

}  // namespace softwalk::hal::can
