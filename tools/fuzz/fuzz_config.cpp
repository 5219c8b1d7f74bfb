// libFuzzer target over softwalk's YAML configuration: scenarios (with --set overrides),
// robot descriptions and CAN bus maps, read by the loaders every executable uses.
//
// Input layout: byte 0 % 3 selects the file, the rest is its text.
//   0  a scenario (loadSimScenario, the loader of softwalk-sim, softwalk-robot and the
//      campaigns). Lines after a line "#%overrides" are overrides, one "key.path=value" per
//      line, as softwalk-sim --set gives them. The scenario sits in <scratch>/scenarios/,
//      beside <scratch>/robots/hrp4 (the repository's HRP-4), so "../robots/hrp4/robot.yaml"
//      resolves as it does in config/.
//   1  a robot description (robot.yaml beside HRP-4's URDF and bus map), loaded through a
//      fixed scenario (paper_flat's text pointing at it).
//   2  a CAN bus map (loadBusMap).
// Oracle: a loader returns, or throws softwalk::ConfigError with a non-empty one-line message
// of printable characters (executables print it and exit 2). Any other exception is a crash
// in the programs (they catch ConfigError only); any crash, sanitizer report or leak is a bug.
#include "fuzz_support.hpp"

#include "softwalk/hal/can/bus_map.hpp"
#include "softwalk/sim/scenario.hpp"
#include "softwalk/yaml_reader.hpp"

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using softwalk::fuzz::oracleFailed;
constexpr const char* kTarget = "fuzz_config";

struct Scratch {
  fs::path scenarios, robot_dir, robot_scenario;
};

const Scratch& scratch() {
  static const Scratch s = [] {
    const fs::path root = softwalk::fuzz::scratchDir("config");
    const fs::path config = softwalk::fuzz::configDir();
    Scratch out;
    out.scenarios = root / "scenarios";
    out.robot_dir = root / "robots" / "fuzz";
    fs::create_directories(out.scenarios);
    fs::create_directories(out.robot_dir);
    fs::create_directory_symlink(config / "robots" / "hrp4", root / "robots" / "hrp4");
    for (const char* f : {"hrp4.urdf", "can_bus.yaml"})
      fs::create_symlink(config / "robots" / "hrp4" / f, out.robot_dir / f);
    // paper_flat with its robot line pointing at the fuzzed description.
    std::ifstream in(config / "scenarios" / "paper_flat.yaml");
    std::stringstream text;
    text << in.rdbuf();
    std::string body = text.str();
    const std::string from = "robot: ../robots/hrp4/robot.yaml";
    const size_t at = body.find(from);
    if (at == std::string::npos) oracleFailed(kTarget, "paper_flat.yaml has no robot line to redirect");
    body.replace(at, from.size(), "robot: ../robots/fuzz/robot.yaml");
    out.robot_scenario = out.scenarios / "fuzz_robot.yaml";
    softwalk::fuzz::writeFile(out.robot_scenario, body.data(), body.size());
    return out;
  }();
  return s;
}

void checkMessage(const softwalk::ConfigError& e) {
  const std::string what = e.what();
  softwalk::fuzz::note(kTarget, e.what());
  if (what.empty()) oracleFailed(kTarget, "a ConfigError without a message");
  for (const char c : what)
    if (static_cast<unsigned char>(c) < 0x20) oracleFailed(kTarget, "a ConfigError with a control character", what.c_str());
}

template <class Load>
void expectConfigErrorOnly(Load&& load) {
  try {
    load();
  } catch (const softwalk::ConfigError& e) {
    checkMessage(e);
  } catch (const std::exception& e) {
    oracleFailed(kTarget, "an exception other than ConfigError escaped the loader", e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const Scratch& s = scratch();
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 3) {
    case 0: {
      std::string body = text;
      std::vector<std::string> overrides;
      const std::string marker = "#%overrides\n";
      const size_t at = text.find(marker);
      if (at != std::string::npos) {
        body = text.substr(0, at);
        std::istringstream lines(text.substr(at + marker.size()));
        for (std::string line; std::getline(lines, line);) overrides.push_back(line);
      }
      const fs::path path = s.scenarios / "fuzz.yaml";
      softwalk::fuzz::writeFile(path, body.data(), body.size());
      expectConfigErrorOnly([&] { (void)softwalk::sim::loadSimScenario(path.string(), overrides); });
      break;
    }
    case 1: {
      softwalk::fuzz::writeFile(s.robot_dir / "robot.yaml", text.data(), text.size());
      expectConfigErrorOnly([&] { (void)softwalk::sim::loadSimScenario(s.robot_scenario.string()); });
      break;
    }
    default: {
      const fs::path path = s.robot_dir / "bus_map.yaml";
      softwalk::fuzz::writeFile(path, text.data(), text.size());
      expectConfigErrorOnly([&] { (void)softwalk::hal::can::loadBusMap(path.string()); });
      break;
    }
  }
  return 0;
}
