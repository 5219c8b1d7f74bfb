// A softwalk log as CSV files, one per channel (softwalk-log-export).
#pragma once

#include "softwalk/telemetry/telemetry_reader.hpp"

#include <string>

namespace softwalk::sim {

/// Writes one CSV per channel into `dir` (created if missing): robot_state.csv,
/// command_desired.csv, command_applied.csv, stabilizer.csv, controller_status.csv,
/// loop_timing.csv, sim_truth.csv, and metadata.txt. Header row: "field[unit]" names,
/// joint arrays as "position.<joint>[rad]", per-foot arrays as "force_ref_world.left.z[N]".
/// The result is the reading's; a CSV that cannot be written gives CannotOpen.
LogReadResult exportTelemetryCsv(const std::string& log_path, const std::string& dir);

}  // namespace softwalk::sim
