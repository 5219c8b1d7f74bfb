// softwalk-robot-setup: onboard a robot from its URDF (docs/robot_setup.md).
//
//   softwalk-robot-setup URDF --out robot.yaml [--name NAME] [--knee-deg 40 | --com-height-m H]
//                        [--stance-width-m W] [--force]
//   softwalk-robot-setup --check robot.yaml [--sim PATH]
//
// Exit codes: 0 done (--check: it stands and walks), 1 --check: a run failed, 2 usage or
// configuration error (one line naming the file, the key or link, and what was expected).
#include "robot_setup.hpp"

#include <CLI/CLI.hpp>

#include <cstdlib>
#include <iostream>
#include <optional>

#ifndef SOFTWALK_SOURCE_CONFIG_DIR
#define SOFTWALK_SOURCE_CONFIG_DIR ""
#endif

int main(int argc, char** argv) {
  using namespace softwalk::setup;
  CLI::App app{
      "softwalk-robot-setup: a URDF -> a documented robot.yaml for softwalk (legs, soles, F/T, IMU and torso "
      "frames, half-sitting by inverse kinematics, servo gains, inertia checks); --check runs it in "
      "softwalk-sim (standing 10 s, a 4-step walk) and says what to fix.\n"
      "Every guessed value in the file is marked \"# guess:\". docs/robot_setup.md explains the rules.\n"
      "Exit codes: 0 ok, 1 --check failed, 2 usage or configuration error.",
      "softwalk-robot-setup"};
  std::string urdf, out, name, check, sim;
  double knee_deg = 40.0;
  double com_height = 0.0;
  double friction = 0.7;
  bool force = false;
  app.add_option("urdf", urdf, "the robot's URDF");
  app.add_option("--out,-o", out, "robot YAML to write (its urdf: key is relative to its folder)");
  app.add_option("--name", name, "robot name (default: the URDF's robot name)");
  auto* knee = app.add_option("--knee-deg", knee_deg, "half-sitting knee bend [deg] (default 40)");
  auto* com = app.add_option("--com-height-m", com_height, "half-sitting COM height above the soles [m], instead of --knee-deg");
  knee->excludes(com);
  double stance_width = 0.0;
  auto* stance = app.add_option("--stance-width-m", stance_width,
                                "half-sitting distance between the sole centres [m] (default: as the legs hang at q = 0)")
                     ->check(CLI::Range(0.02, 2.0));
  app.add_option("--friction", friction, "sole friction coefficient (default 0.7)")->check(CLI::Range(0.05, 5.0));
  app.add_flag("--force,-f", force, "overwrite --out if it exists");
  app.add_option("--check", check, "robot YAML to check in softwalk-sim (standing and a 4-step walk)");
  app.add_option("--sim", sim, "softwalk-sim for --check (default: ../sim/softwalk-sim beside this tool, or $SOFTWALK_SIM)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }

  if (!check.empty()) {
    if (!urdf.empty() || !out.empty()) {
      std::cerr << "softwalk-robot-setup: --check takes a robot YAML only (no URDF, no --out)\n";
      return 2;
    }
    CheckOptions o;
    o.robot_yaml = check;
    o.sim_path = sim;
    if (o.sim_path.empty() && std::getenv("SOFTWALK_SIM")) o.sim_path = std::getenv("SOFTWALK_SIM");
    if (o.sim_path.empty()) o.sim_path = findSimulatorBeside("/proc/self/exe");
    const char* cfg = std::getenv("SOFTWALK_CONFIG_DIR");
    o.config_dir = cfg ? cfg : SOFTWALK_SOURCE_CONFIG_DIR;
    return runCheck(o, std::cout, std::cerr);
  }
  if (urdf.empty()) {
    std::cerr << "softwalk-robot-setup: expected a URDF (or --check robot.yaml); --help for usage\n";
    return 2;
  }
  if (out.empty()) {
    std::cerr << "softwalk-robot-setup: --out: expected the robot YAML to write\n";
    return 2;
  }
  SetupOptions o;
  o.urdf_path = urdf;
  o.name = name;
  o.knee_deg = knee_deg;
  o.friction = friction;
  if (com->count() > 0) o.com_height_m = com_height;
  if (stance->count() > 0) o.stance_width_m = stance_width;
  try {
    writeRobotSetup(o, out, force, std::cout);
  } catch (const SetupError& e) {
    std::cerr << "softwalk-robot-setup: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "softwalk-robot-setup: " << urdf << ": " << e.what() << "\n";
    return 2;
  }
  std::cout << "next: softwalk-robot-setup --check " << out << "\n";
  return 0;
}
