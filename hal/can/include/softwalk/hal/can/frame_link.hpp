// One CAN bus endpoint: a non-blocking file descriptor that carries `struct can_frame`
// records, one record per read()/write().
//
// On the robot it is a PF_CAN raw socket bound to an interface (can0...), with error
// frames enabled so that bus-off, controller problems and restarts reach the HAL. In tests
// and in simulation it is one end of an AF_UNIX SOCK_SEQPACKET socketpair, which keeps
// record boundaries like a CAN socket does. The same code path serves both: the HAL only
// ever sees this class.
//
// send() and receive() never block and never allocate: they are called from the tick.
#pragma once

#include "softwalk/hal/can/protocol.hpp"

#include <cstdint>
#include <string>

namespace softwalk::hal::can {

enum class IoResult : uint8_t {
  Frame = 0,       ///< a data frame was sent / received
  ErrorFrame = 1,  ///< received a SocketCAN error frame (error_class says which)
  Empty = 2,       ///< nothing to receive, or the send buffer is full (EAGAIN)
  Failed = 3,      ///< the call failed (lastErrno()), or a malformed record was read
};

/// SocketCAN error classes (linux/can/error.h) the HAL acts on, mirrored here so that
/// callers need not include kernel headers.
namespace error_class {
constexpr uint32_t kTxTimeout = 0x00000001U;
constexpr uint32_t kController = 0x00000004U;  ///< data[1]: warning / passive levels
constexpr uint32_t kBusOff = 0x00000040U;
constexpr uint32_t kRestarted = 0x00000100U;
}  // namespace error_class

class FrameLink {
 public:
  FrameLink() = default;
  ~FrameLink();
  FrameLink(const FrameLink&) = delete;
  FrameLink& operator=(const FrameLink&) = delete;
  FrameLink(FrameLink&& other) noexcept;
  FrameLink& operator=(FrameLink&& other) noexcept;

  /// Opens a raw SocketCAN socket on `interface`, non-blocking, receiving error frames
  /// (TX timeout, controller, bus-off, restarted). False with a one-line reason in
  /// `error` (no PF_CAN in the kernel, no such interface, not permitted...).
  bool openSocketCan(const std::string& interface, std::string& error);
  /// Takes ownership of `fd` (any descriptor carrying struct can_frame records) and makes
  /// it non-blocking.
  bool adopt(int fd, const std::string& name, std::string& error);
  void close();

  IoResult send(const CanFrame& frame);
  /// Sends a SocketCAN error frame (the servo emulator's bus-off; tests).
  IoResult sendErrorFrame(uint32_t error_classes);
  /// Receives one record. Data frames go to `frame`; error frames set `error_classes`.
  /// Extended, remote and over-long frames are Failed (the protocol never uses them).
  IoResult receive(CanFrame& frame, uint32_t& error_classes);

  bool isOpen() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  int lastErrno() const { return last_errno_; }
  const std::string& name() const { return name_; }

 private:
  int fd_ = -1;
  int last_errno_ = 0;
  std::string name_;
};

/// Two connected endpoints (socketpair AF_UNIX SOCK_SEQPACKET): what one writes the other
/// reads, frame by frame. False with a reason in `error`.
bool makeFramePair(FrameLink& a, FrameLink& b, const std::string& name, std::string& error);

}  // namespace softwalk::hal::can
