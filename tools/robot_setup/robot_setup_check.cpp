// softwalk-robot-setup --check: the robot file stands (standing.yaml) and walks
// (paper_flat.yaml, 4 steps) in softwalk-sim, and a verdict the user can act on.
#include "robot_setup.hpp"

#include "softwalk/config.hpp"
#include "softwalk/kinematics.hpp"

#include <yaml-cpp/yaml.h>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

extern char** environ;

namespace softwalk::setup {
namespace {

namespace fs = std::filesystem;

std::string sig(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*g", digits, v);
  return buf;
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

/// Runs argv[0] with stdout and stderr to files; the exit code, or -1 if it could not run
/// or died of a signal.
int runProcess(const std::vector<std::string>& args, const std::string& out_file, const std::string& err_file) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// The half-sitting COM height above the soles of a robot file (for the fall threshold).
double comHeightAboveSoles(const RobotDescription& robot, double* total_mass) {
  const KinematicModel m = KinematicModel::fromRobot(robot);
  *total_mass = m.totalMass();
  KinematicData d(m);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.numJoints());
  for (const auto& [name, value] : robot.half_sitting) {
    const int j = m.jointIndex(name);
    if (j >= 0) q[j] = value;
  }
  forwardKinematics(m, d, Eigen::Isometry3d::Identity(), q);
  const int l = m.frameIndex(robot.sole_frames.left), r = m.frameIndex(robot.sole_frames.right);
  if (l < 0 || r < 0) return NAN;
  return centerOfMass(d).z() - 0.5 * (framePose(d, l).translation().z() + framePose(d, r).translation().z());
}

}  // namespace

std::string findSimulatorBeside(const std::string& self_path) {
  std::error_code ec;
  fs::path self = fs::weakly_canonical(fs::path(self_path), ec);
  if (ec) self = fs::path(self_path);
  for (const char* rel : {"../sim/softwalk-sim", "../../sim/softwalk-sim", "softwalk-sim"}) {
    const fs::path p = self.parent_path() / rel;
    if (fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0) return fs::weakly_canonical(p, ec).string();
  }
  return "";
}

CheckRun judgeRun(const std::string& what, bool walk, int expected_steps, int exit_code,
                  const std::string& summary_json) {
  CheckRun r;
  r.what = what;
  r.exit_code = exit_code;
  YAML::Node s;
  try {
    s = YAML::Load(summary_json);
  } catch (const std::exception&) {
    s = YAML::Node();
  }
  if (!s || !s.IsMap()) {
    r.diagnosis = "softwalk-sim wrote no summary (exit " + std::to_string(exit_code) + ")";
    return r;
  }
  auto num = [&](const char* k, double fallback) {
    try {
      return s[k] ? s[k].as<double>() : fallback;
    } catch (const std::exception&) {
      return fallback;
    }
  };
  auto flag = [&](const char* k) {
    try {
      return s[k] ? s[k].as<bool>() : false;
    } catch (const std::exception&) {
      return false;
    }
  };
  r.fell = flag("fell");
  r.completed = flag("completed");
  r.sim_time_s = num("sim_time_s", 0.0);
  r.max_tilt_deg = num("max_tilt_deg", 0.0);
  r.com_error_rms_m = num("com_error_rms_m", 0.0);
  r.steps_completed = static_cast<int>(num("steps_completed", 0.0));
  std::string safety;
  if (s["first_safety_event"]) {
    safety = s["first_safety_event"].as<std::string>();
    if (s["first_safety_event_joint"] && !s["first_safety_event_joint"].as<std::string>().empty())
      safety += " on joint " + s["first_safety_event_joint"].as<std::string>();
    if (s["first_safety_event_t_s"]) safety += " at t = " + sig(s["first_safety_event_t_s"].as<double>(), 4) + " s";
  }
  r.passed = exit_code == 0 && r.completed && !r.fell && (!walk || r.steps_completed == expected_steps);
  std::ostringstream d;
  if (r.passed) {
    d << "ok: max tilt " << sig(r.max_tilt_deg) << " deg";
    if (walk) d << ", " << r.steps_completed << " steps, COM error " << sig(r.com_error_rms_m * 1000.0) << " mm RMS";
    if (walk && r.com_error_rms_m > 0.02)
      d << " (large: look at servo kp/kd and sole.half_length_m, and compare the URDF's masses with the robot)";
    if (r.max_tilt_deg > 5.0) d << " (tilts a lot: look at half_sitting_deg and servo)";
  } else if (r.fell) {
    d << "FAIL: fell at t = " << sig(r.sim_time_s, 4) << " s (tilt " << sig(r.max_tilt_deg) << " deg";
    if (walk) d << ", " << r.steps_completed << " of " << expected_steps << " steps done";
    d << "). ";
    if (r.sim_time_s < 0.5)
      d << "It fell at once: look at frames.left_sole/right_sole (the soles must be the feet's bottom "
           "faces), half_sitting_deg (the COM must be above the soles) and servo (kp must hold the weight "
           "within the URDF's effort limits).";
    else if (walk)
      d << "It stood but fell while walking: look at sole.half_length_m/half_width_m (the support the "
           "controller plans with), servo (stiff enough to track the swing), frames.*_ft_sensor (the "
           "measured ZMP), and the URDF's link masses (the COM the controller models).";
    else
      d << "It drifted over while standing: look at half_sitting_deg (the COM above the middle of the soles), "
           "frames.imu (its axes must be the pelvis's), frames.*_ft_sensor and servo.";
  } else if (exit_code != 0) {
    d << "FAIL: softwalk-sim exited " << exit_code;
    if (!safety.empty())
      d << " after a safety event: " << safety
        << " (look at that joint's limits and effort in the URDF, half_sitting_deg and its servo entry)";
    else
      d << " (the robot did not fall: the HAL or the controller failed; see its messages above)";
  } else {
    d << "FAIL: not completed";
    if (walk) d << " (" << r.steps_completed << " of " << expected_steps << " steps)";
    if (!safety.empty()) d << ", safety event " << safety;
  }
  if (r.passed && !safety.empty()) d << "; safety event " << safety;
  r.diagnosis = d.str();
  return r;
}

int runCheck(const CheckOptions& o, std::ostream& out, std::ostream& err, std::vector<CheckRun>* runs_out) {
  std::error_code ec;
  if (o.robot_yaml.empty()) {
    err << "softwalk-robot-setup: --check: expected a robot YAML\n";
    return 2;
  }
  RobotDescription robot;
  try {
    robot = loadRobotDescription(o.robot_yaml);
  } catch (const std::exception& e) {
    err << "softwalk-robot-setup: " << e.what() << "\n";
    return 2;
  }
  double com_height = NAN;
  double total_mass = NAN;
  try {
    com_height = comHeightAboveSoles(robot, &total_mass);
  } catch (const std::exception& e) {
    err << "softwalk-robot-setup: " << o.robot_yaml << ": " << e.what() << "\n";
    return 2;
  }
  if (o.sim_path.empty() || !fs::is_regular_file(o.sim_path, ec)) {
    err << "softwalk-robot-setup: --check: softwalk-sim not found"
        << (o.sim_path.empty() ? std::string() : " at " + o.sim_path)
        << " (expected ../sim/softwalk-sim beside this tool in the build tree; give --sim PATH or set SOFTWALK_SIM)\n";
    return 2;
  }
  const fs::path scen = fs::path(o.config_dir) / "scenarios";
  for (const char* f : {"standing.yaml", "paper_flat.yaml"})
    if (!fs::is_regular_file(scen / f, ec)) {
      err << "softwalk-robot-setup: --check: " << (scen / f).string()
          << " not found (the repository's config folder; set SOFTWALK_CONFIG_DIR)\n";
      return 2;
    }
  char tmpl[] = "/tmp/softwalk-robot-check-XXXXXX";
  if (!mkdtemp(tmpl)) {
    err << "softwalk-robot-setup: --check: cannot make a temporary folder\n";
    return 2;
  }
  const fs::path tmp(tmpl);
  const std::string robot_abs = fs::absolute(o.robot_yaml, ec).string();
  // The scenarios' fall threshold is HRP-4's (COM below 0.45 m); scale it to this robot.
  std::string fall_set;
  if (std::isfinite(com_height) && com_height > 0.0)
    fall_set = "fall_detection.min_com_height_m=" + sig(0.6 * com_height, 3);

  struct Job {
    std::string what;
    std::string scenario;
    std::vector<std::string> sets;
    bool walk;
  };
  const std::vector<Job> jobs{
      {"standing " + sig(o.standing_s) + " s (standing.yaml, rigid soles)", (scen / "standing.yaml").string(),
       {"duration_s=" + sig(o.standing_s, 6)}, false},
      {"walk " + std::to_string(o.walk_steps) + " steps (paper_flat.yaml, soft soles)", (scen / "paper_flat.yaml").string(),
       {"walk.steps=" + std::to_string(o.walk_steps)}, true},
  };
  out << "softwalk-robot-setup --check " << o.robot_yaml << " (COM " << sig(com_height, 3)
      << " m above the soles; simulator " << o.sim_path << ")\n";
  std::vector<CheckRun> runs;
  int config_error = 0;
  for (size_t i = 0; i < jobs.size(); ++i) {
    const Job& j = jobs[i];
    const std::string summary = (tmp / ("run" + std::to_string(i) + ".json")).string();
    const std::string so = (tmp / ("run" + std::to_string(i) + ".out")).string();
    const std::string se = (tmp / ("run" + std::to_string(i) + ".err")).string();
    std::vector<std::string> args{o.sim_path, "--scenario", j.scenario, "--set", "robot=" + robot_abs, "--seed", "1",
                                  "--quiet", "--summary", summary};
    for (const auto& s : j.sets) args.insert(args.end(), {"--set", s});
    if (!fall_set.empty()) args.insert(args.end(), {"--set", fall_set});
    const int rc = runProcess(args, so, se);
    const std::string errors = slurp(se);
    if (rc == 2 || rc < 0) {
      err << "softwalk-robot-setup: --check: softwalk-sim " << (rc < 0 ? "did not run or crashed" : "refused the robot")
          << " (" << j.what << "):\n" << errors;
      config_error = 2;
      break;
    }
    CheckRun r = judgeRun(j.what, j.walk, o.walk_steps, rc, slurp(summary));
    if (j.walk && !r.passed && std::isfinite(com_height)) {
      // A narrow soft sole: its roll stiffness E l w^3 / (12 t) (the robot's soft_sole) against
      // the robot's m g h in single support says whether the rectangle can carry it.
      const double l = 2.0 * robot.sole.half_length_m, w = 2.0 * robot.sole.half_width_m;
      const SoftSoleMaterial& foam = robot.soft_sole;
      const double roll = foam.young_modulus_Pa * l * w * w * w / (12.0 * foam.thickness_m);
      const double mgh = total_mass * 9.81 * com_height;
      if (roll < 0.4 * mgh)
        r.diagnosis += " First suspect: the sole rectangle, " + sig(l, 3) + " x " + sig(w, 3) +
                       " m: on the robot's soft sole (soft_sole, " + sig(1000.0 * foam.thickness_m, 3) +
                       " mm) its roll stiffness is " + sig(roll, 3) + " Nm/rad against the robot's m g h = " +
                       sig(mgh, 3) + " Nm/rad in single support (HRP-4: 437 against 291); if the real foot is "
                       "wider, widen sole.half_width_m (and half_length_m) to it, else thin soft_sole.thickness_m.";
    }
    out << "  " << j.what << ": " << r.diagnosis << "\n";
    if (!r.passed && !errors.empty()) {
      std::istringstream lines(errors);
      std::string l;
      int shown = 0;
      while (std::getline(lines, l) && shown < 5) {
        out << "    softwalk-sim: " << l << "\n";
        ++shown;
      }
    }
    runs.push_back(r);
  }
  fs::remove_all(tmp, ec);
  if (runs_out) *runs_out = runs;
  if (config_error) return 2;
  bool all = true;
  for (const auto& r : runs) all = all && r.passed;
  out << (all ? "verdict: PASS: the robot stands and walks in the simulator; now check every \"guess:\" in "
              "the file against the real robot\n"
              : "verdict: FAIL: fix the keys named above, then run --check again\n");
  return all ? 0 : 1;
}

}  // namespace softwalk::setup
