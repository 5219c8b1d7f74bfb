// The robot YAML softwalk-robot-setup writes: the keys and comments of
// config/robots/hrp4/robot.yaml, every guessed value marked "# guess:".
#include "robot_setup.hpp"

#include "softwalk/config.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace softwalk::setup {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// A number with at most `decimals` decimals, trailing zeros dropped ("0.035", "0", "-22.1").
std::string num(double v, int decimals = 6) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  std::string s = buf;
  if (s.find('.') != std::string::npos) {
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

std::string sig(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*g", digits, v);
  return buf;
}

/// A YAML scalar for a URDF name: plain when safe, double-quoted otherwise.
std::string key(const std::string& name) {
  bool plain = !name.empty();
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == '/')) plain = false;
  if (plain && (name[0] == '-' || name[0] == '.')) plain = false;
  static const char* reserved[] = {"true", "false", "yes", "no", "on", "off", "null", "y", "n", "~"};
  for (const char* r : reserved)
    if (name.size() == std::strlen(r)) {
      bool eq = true;
      for (size_t i = 0; i < name.size(); ++i)
        if (std::tolower(static_cast<unsigned char>(name[i])) != r[i]) eq = false;
      if (eq) plain = false;
    }
  if (plain) {
    // A name that reads as a number must be quoted.
    char* end = nullptr;
    std::strtod(name.c_str(), &end);
    if (end && *end == '\0') plain = false;
  }
  if (plain) return name;
  std::string q = "\"";
  for (char c : name) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

/// "text" padded to `col` characters, then "  # comment" (no comment: the text alone).
std::string line(const std::string& text, const std::string& comment, size_t col = 27) {
  if (comment.empty()) return text + "\n";
  std::string t = text;
  if (t.size() < col) t.append(col - t.size(), ' ');
  else t += " ";
  return t + "# " + comment + "\n";
}

std::string vec(const Eigen::Vector3d& v) { return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]"; }

std::string frameValue(const FrameProposal& f) {
  if (!f.offset) return key(f.link);
  std::string s = "{link: " + key(f.link);
  if (f.xyz_m.cwiseAbs().maxCoeff() > 5e-7) s += ", xyz_m: " + vec(f.xyz_m);
  if (f.rpy_rad.cwiseAbs().maxCoeff() > 5e-7) s += ", rpy_rad: " + vec(f.rpy_rad);
  return s + "}";
}

/// A guessed frame's comment starts with "guess:" (what to check), then what the key is.
std::string frameComment(const FrameProposal& f, const std::string& what) {
  if (f.guess.empty()) return what + "; " + f.comment;
  return "guess: " + f.guess + ". " + what + "; " + f.comment;
}

std::string servoValue(const ServoModel& s) {
  return "{kp_Nm_per_rad: " + num(s.kp_Nm_per_rad, 3) + ", kd_Nms_per_rad: " + num(s.kd_Nms_per_rad, 3) +
         ", armature_kgm2: " + num(s.armature_kgm2, 5) + ", damping_Nms_per_rad: " + num(s.damping_Nms_per_rad, 3) + "}";
}

}  // namespace

std::string robotYaml(const RobotProposal& p, const std::string& out_path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path out_dir = fs::absolute(fs::path(out_path), ec).parent_path();
  const fs::path urdf_abs = fs::weakly_canonical(fs::absolute(fs::path(p.urdf_path), ec), ec);
  std::string urdf_rel = fs::relative(urdf_abs, fs::weakly_canonical(out_dir, ec), ec).generic_string();
  // A relative path that climbs to the root is no easier to move than the absolute one.
  size_t ups = 0;
  for (size_t i = 0; urdf_rel.compare(i, 3, "../") == 0; i += 3) ++ups;
  size_t depth = 0;
  for (const auto& part : fs::weakly_canonical(out_dir, ec).relative_path()) depth += part.empty() ? 0 : 1;
  if (ec || urdf_rel.empty() || ups >= depth) urdf_rel = urdf_abs.generic_string();

  std::ostringstream y;
  y << "# " << p.name << " robot description for softwalk (what the controller needs beyond the URDF),\n"
    << "# written by softwalk-robot-setup from " << fs::path(p.urdf_path).filename().generic_string() << ".\n"
    << "# Every value marked \"guess:\" comes from the URDF alone: check it on the real robot\n"
    << "# (docs/robot_setup.md says what the tool found, what it guessed and what to check), then\n"
    << "# run softwalk-robot-setup --check on this file.\n"
    << "# Units are in the key names or the comments; angles in degrees only in half_sitting_deg.\n";
  y << line("name: " + key(p.name), "robot name (string)");
  y << line("urdf: " + key(urdf_rel), "URDF path, relative to this file");
  y << line("base_link: " + key(p.base_link), "floating-base link (pelvis): the URDF's root");
  y << "frames:                    # URDF link names of the frames the controller uses; each may instead be\n"
       "                           # {link: L, xyz_m: [x, y, z], rpy_rad: [r, p, y]}: a frame fixed on link L at\n"
       "                           # that offset (URDF convention; both default to zero), for URDFs without sole,\n"
       "                           # F/T or IMU links. The controller and the simulator add it as the massless\n"
       "                           # link \"softwalk_<key>\".\n";
  const char* sole_what[2] = {"centre of the left sole's contact rectangle, on the contact surface, z up, x forward",
                              "same, right foot"};
  const char* ft_what[2] = {"left ankle 6-axis F/T sensor frame (wrench from the foot onto the ankle)",
                            "right ankle 6-axis F/T sensor frame"};
  for (int s = 0; s < 2; ++s) {
    const auto k = static_cast<size_t>(s);
    y << line(std::string("  ") + (s == 0 ? "left_sole: " : "right_sole: ") + frameValue(p.sole[k]),
              frameComment(p.sole[k], sole_what[s]));
  }
  for (int s = 0; s < 2; ++s) {
    const auto k = static_cast<size_t>(s);
    y << line(std::string("  ") + (s == 0 ? "left_ft_sensor: " : "right_ft_sensor: ") + frameValue(p.ft_sensor[k]),
              frameComment(p.ft_sensor[k], ft_what[s]));
  }
  y << line("  imu: " + frameValue(p.imu), frameComment(p.imu, "IMU frame, fixed to the pelvis"));
  y << line("  torso: " + frameValue(p.torso),
            frameComment(p.torso, "torso link, kept upright by the whole-body kinematics"));
  y << "leg_joints:                # hip to ankle, in kinematic order (URDF joint names): the 6 actuated joints\n"
       "                           # from the base to each of the two lowest links at q = 0 (left: y > 0)\n";
  for (int s = 0; s < 2; ++s) {
    std::string l = std::string("  ") + (s == 0 ? "left" : "right") + ": [";
    const auto& joints = p.leg_joints[static_cast<size_t>(s)];
    for (size_t i = 0; i < joints.size(); ++i) l += (i ? ", " : "") + key(joints[i]);
    y << l << "]\n";
  }
  y << "half_sitting_deg:          # joint name -> angle [deg]; joints not listed are at 0\n";
  y << "  # guess: found by inverse kinematics on the URDF: soles level (z up, no yaw) at one height and at\n"
    << "  # their q = 0 lateral spacing (" << num(p.stance_width_m, 4) << " m apart), knee " << num(p.knee_rad * 180.0 / kPi, 2)
    << " deg, the whole-body COM " << num(p.com_height_m, 4) << " m\n"
    << "  # above the soles and above their middle in x (" << num(p.com_minus_soles_x_m * 1000.0, 3)
    << " mm), upper body at 0. Compare with the real robot's\n"
    << "  # half-sitting (and its joint calibration) before running on it.\n";
  for (const auto& [joint, rad] : p.half_sitting_rad) {
    bool is_leg = false;
    for (const auto& l : p.leg_joints)
      for (const auto& j : l) is_leg = is_leg || j == joint;
    if (!is_leg && std::abs(rad) < 1e-12) continue;
    std::string comment;
    for (const auto& c : p.upper_body_clamped)
      if (c == joint) comment = "its limits exclude 0: the nearest limit";
    y << line("  " + key(joint) + ": " + num(rad * 180.0 / kPi, 6), comment);
  }
  y << "sole:                      # contact rectangle centred on the sole frame\n";
  const std::string rect = "guess: from " + p.sole_source + "; measure the real sole";
  y << line("  half_length_m: " + num(p.sole_half_length_m, 5), rect + ". Half extent along the sole frame's x [m]");
  y << line("  half_width_m: " + num(p.sole_half_width_m, 5), "guess: as half_length_m. Half extent along the sole frame's y [m]");
  y << line("  friction: " + num(p.friction, 3),
            "guess: HRP-4's rubber soles; measure on the lab's floor. Coulomb friction coefficient [-]");
  y << "soft_sole:                 # the soft sole this robot wears when a scenario says soles.kind: soft\n"
       "                           # (a scenario's soles.young_modulus_MPa / poisson_ratio / thickness_m override it)\n";
  y << line("  young_modulus_MPa: 0.32", "guess: the paper's foam (section VI), as HRP-4; the lab's foam if it has one [MPa]");
  y << line("  poisson_ratio: 0.31", "[-]");
  y << line("  thickness_m: " + num(p.soft_sole_thickness_m, 3),
            p.soft_sole_thickness_m < 0.03
                ? "guess: the paper's 30 mm thinned for this narrow sole: roll stiffness " +
                      num(p.soft_sole_roll_Nm_per_rad, 3) + " Nm/rad, at least 0.4 m g h (docs/robot_setup.md) [m]"
                : std::string("[m]"));
  y << "servo:                     # position-servo model used by the simulator\n"
       "  # tau = kp (q_ref - q) - kd qdot - damping qdot, saturated at the URDF effort limit;\n"
       "  # armature = rotor inertia reflected through the gear, added to the joint's inertia.\n"
       "  # kp [Nm/rad], kd [Nms/rad], armature [kg m^2], damping (viscous friction) [Nms/rad].\n"
       "  # guess: proposed from each joint's URDF effort and the inertia it moves at half-sitting\n";
  {
    // The rule, wrapped at about 95 columns.
    std::istringstream words(servoRuleText() + ". Put the real servos' gains and rotor inertias here when known.");
    std::string w, l = "  #";
    while (words >> w) {
      if (l.size() + 1 + w.size() > 97) {
        y << l << "\n";
        l = "  #";
      }
      l += " " + w;
    }
    y << l << "\n";
  }
  std::string stab = "  # Simulator's Euler bound 2 b + a <= 3 (docs/simulation.md, \"Stepping\"):";
  for (const auto& st : p.stability)
    stab += " " + sig(st.two_b_plus_a, 3) + " at " + sig(st.step_s * 1000.0, 2) + " ms" +
            (st.kd_in_actuator ? "" : " (kd as joint damping)") + ",";
  stab.back() = '.';
  y << stab << "\n";
  std::string default_joints;
  int n_default = 0;
  for (const auto& sd : p.servo_details) {
    bool overridden = false;
    for (const auto& [j, s] : p.servo_overrides) overridden = overridden || j == sd.joint;
    if (!overridden) {
      if (n_default < 4) default_joints += (n_default ? ", " : "") + sd.joint;
      ++n_default;
    }
  }
  if (n_default > 4) default_joints += " and " + std::to_string(n_default - 4) + " more";
  y << line("  default: " + servoValue(p.servo_default), default_joints, 0);
  if (!p.servo_overrides.empty()) {
    y << "  overrides:               # per joint; each entry gives all four keys\n";
    for (const auto& [joint, s] : p.servo_overrides) {
      std::string why;
      for (const auto& sd : p.servo_details)
        if (sd.joint == joint)
          why = "effort " + sig(sd.effort_Nm, 4) + " Nm, I " +
                (sd.stance_inertia_kgm2 > sd.reflected_inertia_kgm2
                     ? sig(sd.stance_inertia_kgm2, 3) + " kg m^2 on a planted foot, swinging " +
                           sig(sd.reflected_inertia_kgm2, 3)
                     : sig(sd.reflected_inertia_kgm2, 3) + " kg m^2") +
                (sd.load_torque_Nm != 0.0 ? ", single support " + sig(std::abs(sd.load_torque_Nm), 3) + " Nm" : std::string());
      y << line("    " + key(joint) + ": " + servoValue(s), why, 0);
    }
  }
  if (!p.inertia_issues.empty() || !p.warnings.empty()) {
    y << "\n# Warnings of softwalk-robot-setup. The inertial data are the URDF's: this file cannot fix them\n"
         "# (the controller and the simulator both read the URDF); correct the URDF, or give COM corrections\n"
         "# as a scenario's robot_com_offset_m.\n";
    for (const auto& i : p.inertia_issues)
      y << "#   link " << i.link << ": " << i.problem << "; plausible: " << i.suggestion << "\n";
    for (const auto& w : p.warnings) y << "#   " << w << "\n";
  }
  return y.str();
}

RobotProposal writeRobotSetup(const SetupOptions& options, const std::string& out_path, bool force,
                              std::ostream& log) {
  namespace fs = std::filesystem;
  if (out_path.empty()) throw SetupError("--out: expected the robot YAML to write");
  std::error_code ec;
  if (fs::exists(out_path, ec) && !force)
    throw SetupError(out_path + ": exists; give --force to overwrite it");
  const fs::path dir = fs::absolute(fs::path(out_path), ec).parent_path();
  if (!fs::is_directory(dir, ec)) throw SetupError(out_path + ": folder " + dir.string() + " does not exist");

  RobotProposal p = proposeRobot(options);
  const std::string text = robotYaml(p, out_path);
  {
    std::ofstream f(out_path);
    if (!f) throw SetupError(out_path + ": cannot write");
    f << text;
    f.close();
    if (!f) throw SetupError(out_path + ": cannot write");
  }
  // The written file must load as any robot file does.
  try {
    (void)loadRobotDescription(out_path);
  } catch (const std::exception& e) {
    throw SetupError(out_path + ": written, but the robot loader rejects it: " + std::string(e.what()));
  }

  log << "softwalk-robot-setup: " << options.urdf_path << " -> " << out_path << "\n";
  log << "  robot " << p.name << ", " << sig(p.total_mass_kg, 4) << " kg, base " << p.base_link << "\n";
  for (int s = 0; s < 2; ++s) {
    log << "  " << (s == 0 ? "left " : "right") << " leg: ";
    for (size_t i = 0; i < 6; ++i) log << (i ? ", " : "") << p.leg_joints[static_cast<size_t>(s)][i];
    log << "; foot " << p.foot_link[static_cast<size_t>(s)] << "\n";
  }
  log << "  sole " << num(2 * p.sole_half_length_m, 4) << " x " << num(2 * p.sole_half_width_m, 4) << " m ("
      << p.sole_source << ")\n";
  log << "  half-sitting: knee " << num(p.knee_rad * 180.0 / kPi, 2) << " deg, COM " << num(p.com_height_m, 4)
      << " m above the soles, stance " << num(p.stance_width_m, 4) << " m\n";
  log << "  servo: Euler 2 b + a";
  for (const auto& st : p.stability)
    log << " " << sig(st.two_b_plus_a, 3) << " at " << sig(st.step_s * 1000.0, 2) << " ms"
        << (st.kd_in_actuator ? "" : " (kd as joint damping)");
  log << " (limit 3)\n";
  int guesses = 0;
  for (const auto* f : {&p.sole[0], &p.sole[1], &p.ft_sensor[0], &p.ft_sensor[1], &p.imu, &p.torso})
    if (!f->guess.empty()) ++guesses;
  log << "  " << guesses << " frame(s) guessed; half_sitting_deg, sole and servo are proposals: check every "
      << "\"guess:\" in the file\n";
  for (const auto& i : p.inertia_issues)
    log << "warning: link " << i.link << ": " << i.problem << "; plausible: " << i.suggestion
        << " (fix the URDF: the YAML cannot)\n";
  for (const auto& w : p.warnings) log << "warning: " << w << "\n";
  return p;
}

}  // namespace softwalk::setup
