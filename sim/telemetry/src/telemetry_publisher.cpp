// TelemetryPublisher is header-only (telemetry_publisher.hpp explains why: the test and
// benchmark binaries use it without linking softwalk_telemetry). Compiling this file in
// the library checks that the header stands on its own, with the library's warnings, and
// that its compile-time checks of the real-time hand-off hold.
#include "softwalk/telemetry/telemetry_publisher.hpp"
