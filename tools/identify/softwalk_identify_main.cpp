// softwalk-identify: identifies the ZMP lag T_p (paper eq. 3) and the sole stiffness
// (paper eq. 14) from a softwalk log, and writes the YAML fragment the controller takes
// (docs/identification.md).
//
// Exit codes: 0 every value the controller needs is determined; 1 some are not (the YAML
// has the others and lists the refused ones with their reasons); 2 usage error, a bad log
// (missing, empty, truncated, corrupt, foreign, without the needed channels) or data that
// determine nothing (no excitation).
#include "identification.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>

namespace {
constexpr int kExitComplete = 0;
constexpr int kExitPartial = 1;
constexpr int kExitBadInput = 2;
}  // namespace

int main(int argc, char** argv) {
  std::string log_path;
  std::string out_path;
  softwalk::identify::LoadOptions load;
  softwalk::identify::FitOptions fit;
  bool no_delay = false;
  bool quiet = false;
  CLI::App app{
      "softwalk-identify: identify the ZMP lag T_p and the sole stiffness from a softwalk log "
      "and write them as YAML for the controller (controller: {identified: FILE}).\n"
      "Exit codes: 0 all determined, 1 some values not determined (listed in the YAML), 2 usage "
      "error, bad log, or nothing determined."};
  app.add_option("--log", log_path, "softwalk log (.lcmlog) written by softwalk-sim --log")->required();
  app.add_option("--out", out_path, "Output YAML (default: stdout)");
  app.add_option("--displacement", load.displacement,
                 "Foot displacement for the stiffness: auto, sim_truth (sole compression and tilt from "
                 "the simulator), commanded_offsets (admittance offsets)")
      ->capture_default_str();
  app.add_flag("--no-delay", no_delay, "Fit the lag without a pure delay");
  app.add_option("--max-relative-std", fit.max_relative_std, "Refuse values less certain than this")
      ->capture_default_str();
  app.add_flag("--quiet,-q", quiet, "No summary on stderr");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }
  fit.fit_delay = !no_delay;

  const auto t0 = std::chrono::steady_clock::now();
  softwalk::identify::IdentificationData data;
  double half_length = 0.0, half_width = 0.0;
  std::string error;
  if (!softwalk::identify::loadIdentificationData(log_path, data, half_length, half_width, error, load)) {
    std::fprintf(stderr, "softwalk-identify: %s\n", error.c_str());
    return kExitBadInput;
  }
  const auto t1 = std::chrono::steady_clock::now();
  const softwalk::identify::IdentificationResult result =
      softwalk::identify::identify(data, half_length, half_width, fit);
  const auto t2 = std::chrono::steady_clock::now();
  const std::string yaml = softwalk::identify::toYaml(result, log_path, data);

  bool anything = result.zmp_lag.lag_s[0].determined || result.zmp_lag.lag_s[1].determined;
  for (const auto& s : result.soles) {
    anything = anything || s.vertical.stiffness.determined || s.roll.stiffness.determined ||
               s.pitch.stiffness.determined;
  }
  if (!anything) {
    std::fprintf(stderr, "softwalk-identify: %s: the data determine nothing:\n%s", log_path.c_str(),
                 yaml.substr(yaml.find("not_determined:")).c_str());
    return kExitBadInput;
  }
  if (out_path.empty()) {
    std::fputs(yaml.c_str(), stdout);
  } else {
    std::ofstream out(out_path);
    out << yaml;
    out.close();
    if (!out) {
      std::fprintf(stderr, "softwalk-identify: cannot write %s\n", out_path.c_str());
      return kExitBadInput;
    }
  }
  if (!quiet) {
    const auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
    const auto& z = result.zmp_lag;
    std::fprintf(stderr,
                 "softwalk-identify: %s: %zu ticks (%.1f s); read %.0f ms, fit %.0f ms (%d lag evaluations)\n"
                 "  T_p x %.4f +- %.4f s, y %.4f +- %.4f s, delay %.4f +- %.4f s (R^2 %.3f, %.3f)\n",
                 log_path.c_str(), data.time_s.size(), static_cast<double>(data.time_s.size()) * data.dt_s,
                 ms(t0, t1), ms(t1, t2), z.evaluations, z.lag_s[0].value, z.lag_s[0].std, z.lag_s[1].value,
                 z.lag_s[1].std, z.delay_s.value, z.delay_s.std, z.r2[0], z.r2[1]);
    const char* sides[2] = {"left", "right"};
    for (int i = 0; i < 2; ++i) {
      const auto& s = result.soles[static_cast<size_t>(i)];
      std::fprintf(stderr,
                   "  %-5s sole (%s): vertical %.4g +- %.2g N/m, roll %.4g +- %.2g Nm/rad, pitch %.4g +- %.2g "
                   "Nm/rad (R^2 %.3f %.3f %.3f)\n",
                   sides[i], data.displacement_source.c_str(), s.vertical.stiffness.value, s.vertical.stiffness.std,
                   s.roll.stiffness.value, s.roll.stiffness.std, s.pitch.stiffness.value, s.pitch.stiffness.std,
                   s.vertical.r2, s.roll.r2, s.pitch.r2);
    }
    if (!result.complete()) std::fprintf(stderr, "  some values are not determined: see not_determined\n");
  }
  return result.complete() ? kExitComplete : kExitPartial;
}
