// softwalk-log-export: checks a softwalk LCM log event by event (channel, type fingerprint,
// every array and string length, before anything is decoded) and writes one CSV per
// channel. The only tool that reads binary logs; softwalk-plot reads its CSVs.
//
// Exit codes: 0 the log is intact and exported; 2 usage error, or the file is missing, not
// an LCM log, not a softwalk log, truncated or damaged (the valid events are still
// exported, the problem is named on stderr).
#include "softwalk/telemetry/telemetry_csv.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>

namespace {
constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
}  // namespace

int main(int argc, char** argv) {
  std::string log_path;
  std::string csv_dir;
  bool quiet = false;
  CLI::App app{
      "softwalk-log-export: validate a softwalk LCM log and export it as CSV, one file per "
      "channel (header: field[unit]).\n"
      "Exit codes: 0 intact and exported, 2 usage error or a missing, foreign, truncated or "
      "damaged log (valid events are still exported)."};
  app.add_option("LOG", log_path, "softwalk log (.lcmlog) written by softwalk-sim --log")->required();
  app.add_option("--csv", csv_dir, "Directory for the CSV files (created if missing)")->required();
  app.add_flag("--quiet,-q", quiet, "No summary on stderr");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }

  const softwalk::sim::LogReadResult r = softwalk::sim::exportTelemetryCsv(log_path, csv_dir);
  if (!r.ok()) {
    std::fprintf(stderr, "softwalk-log-export: %s\n", r.message.c_str());
    return kExitBadInput;
  }
  if (!quiet) {
    std::fprintf(stderr, "softwalk-log-export: %s: %lld events, %lld exported to %s%s%s\n",
                 log_path.c_str(), static_cast<long long>(r.events),
                 static_cast<long long>(r.decoded), csv_dir.c_str(), r.message.empty() ? "" : "; ",
                 r.message.c_str());
  }
  return kExitOk;
}
