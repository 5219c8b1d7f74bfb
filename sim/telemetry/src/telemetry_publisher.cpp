// TelemetryPublisher is written in its header (push() is inlined into the control loop that
// calls it). Compiling this file in the library checks that the header stands on its own,
// with the library's warnings, and that its compile-time checks of the real-time hand-off
// hold.
#include "softwalk/telemetry/telemetry_publisher.hpp"
