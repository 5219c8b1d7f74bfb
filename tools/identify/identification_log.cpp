// Loading a softwalk log for identification, and reading identified parameters back.
#include "identification.hpp"
#include "softwalk/telemetry/telemetry_reader.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace softwalk::identify {

namespace {

struct StabilizerSample {
  int64_t tick = 0;
  double time_s = 0.0;
  bool zmp_ok = false;
  double zmp_control[2] = {0, 0};
  double zmp_measured[2] = {0, 0};
  bool foot_ok[2] = {false, false};  ///< in a support phase, contact detected, CoP valid
  double force_z[2] = {0, 0};
  double cop[2][2] = {{0, 0}, {0, 0}};
  double offset_z[2] = {0, 0};
  double offset_roll[2] = {0, 0};
  double offset_pitch[2] = {0, 0};
};

struct TruthSample {
  double compression[2] = {0, 0};
  double roll[2] = {0, 0};
  double pitch[2] = {0, 0};
  int pads[2] = {0, 0};
};

/// Roll and pitch of a sole relative to the ground plane, removing its yaw: with
/// R = Rz(psi) Ry(pitch) Rx(roll), Rz(psi)^T R = Ry Rx.
void tiltOf(const double q_wxyz[4], double& roll, double& pitch) {
  const double w = q_wxyz[0], x = q_wxyz[1], y = q_wxyz[2], z = q_wxyz[3];
  const double r20 = 2 * (x * z - w * y);
  const double r21 = 2 * (y * z + w * x);
  const double r22 = 1 - 2 * (x * x + y * y);
  pitch = -std::asin(std::clamp(r20, -1.0, 1.0));
  roll = std::atan2(r21, r22);
}

class Collector : public sim::TelemetryLogVisitor {
 public:
  std::vector<StabilizerSample> stab;
  std::unordered_map<int64_t, TruthSample> truth;
  bool have_metadata = false;
  softwalk_lcm::log_metadata_t meta;

  void onMetadata(int64_t, const softwalk_lcm::log_metadata_t& m) override {
    if (!have_metadata) meta = m;
    have_metadata = true;
  }
  void onStabilizer(int64_t, const softwalk_lcm::stabilizer_t& s) override {
    StabilizerSample o;
    o.tick = s.tick;
    o.time_s = static_cast<double>(s.utime) * 1e-6;
    o.zmp_ok = s.active && s.zmp_measured_valid && s.zmp_com_status == softwalk_lcm::stabilizer_t::ZMP_COM_OK;
    for (int a = 0; a < 2; ++a) {
      o.zmp_control[a] = s.zmp_control_world[a];
      o.zmp_measured[a] = s.zmp_measured_world[a];
    }
    for (int f = 0; f < 2; ++f) {
      o.foot_ok[f] = s.contact_phase[f] != softwalk_lcm::stabilizer_t::SOLE_SWING && s.contact_detected[f] &&
                     s.cop_measured_valid[f];
      o.force_z[f] = s.wrench_measured_sole[f][softwalk_lcm::stabilizer_t::WRENCH_FORCE_Z];
      o.cop[f][0] = s.wrench_measured_sole[f][softwalk_lcm::stabilizer_t::WRENCH_COP_X];
      o.cop[f][1] = s.wrench_measured_sole[f][softwalk_lcm::stabilizer_t::WRENCH_COP_Y];
      o.offset_z[f] = s.offset_sole[f][softwalk_lcm::stabilizer_t::OFFSET_POS_Z];
      o.offset_roll[f] = s.offset_sole[f][softwalk_lcm::stabilizer_t::OFFSET_ROT_X];
      o.offset_pitch[f] = s.offset_sole[f][softwalk_lcm::stabilizer_t::OFFSET_ROT_Y];
    }
    stab.push_back(o);
  }
  void onSimTruth(int64_t, const softwalk_lcm::sim_truth_t& t) override {
    TruthSample o;
    for (int f = 0; f < 2; ++f) {
      o.compression[f] = t.sole_mean_compression_m[f];
      tiltOf(t.sole_orientation_wxyz[f], o.roll[f], o.pitch[f]);
      o.pads[f] = t.pads_in_contact[f];
    }
    truth[t.tick] = o;
  }
};

/// The terrain kind named in the run's configuration text ("" if it cannot be found).
std::string terrainKind(const std::string& config_text) {
  try {
    const YAML::Node root = YAML::Load(config_text);
    // The scenario may sit at the top or one level down.
    auto find = [](const YAML::Node& n) -> std::string {
      if (n.IsMap() && n["terrain"] && n["terrain"].IsMap() && n["terrain"]["kind"])
        return n["terrain"]["kind"].as<std::string>();
      return "";
    };
    std::string k = find(root);
    if (!k.empty() || !root.IsMap()) return k;
    for (const auto& kv : root) {
      k = find(kv.second);
      if (!k.empty()) return k;
    }
  } catch (const std::exception&) {
  }
  return "";
}

}  // namespace

bool loadIdentificationData(const std::string& log_path, IdentificationData& data, double& sole_half_length_m,
                            double& sole_half_width_m, std::string& error, const LoadOptions& options) {
  data = IdentificationData{};
  if (options.displacement != "auto" && options.displacement != "sim_truth" &&
      options.displacement != "commanded_offsets") {
    error = "unknown displacement source \"" + options.displacement +
            "\" (expected auto, sim_truth or commanded_offsets)";
    return false;
  }
  Collector c;
  const sim::LogReadResult r = sim::readTelemetryLog(log_path, c);
  if (!r.ok()) {
    error = r.message.empty() ? std::string("cannot read ") + log_path + ": " + sim::toString(r.status) : r.message;
    return false;
  }
  if (!c.have_metadata) {
    error = log_path + ": no SOFTWALK_METADATA event";
    return false;
  }
  if (c.stab.size() < 3) {
    error = log_path + ": the log has " + std::to_string(c.stab.size()) +
            " SOFTWALK_STABILIZER events; identification needs the stabilizer's control and measured ZMP "
            "and the sole wrenches of every tick";
    return false;
  }
  const bool have_truth = !c.truth.empty();
  std::string source = options.displacement;
  if (source == "auto") source = have_truth ? "sim_truth" : "commanded_offsets";
  if (source == "sim_truth" && !have_truth) {
    error = log_path + ": no SOFTWALK_SIM_TRUTH events, so no measured sole compression (use "
                       "--displacement commanded_offsets)";
    return false;
  }
  data.displacement_source = source;
  data.scenario_name = c.meta.scenario_name;
  data.seed = c.meta.seed;
  data.events = r.events;
  data.dt_s = c.meta.control_period_s;
  if (!(data.dt_s > 0.0 && data.dt_s < 1.0)) {
    error = log_path + ": metadata control_period_s " + std::to_string(data.dt_s) + " is not in (0, 1) s";
    return false;
  }
  sole_half_length_m = c.meta.sole_half_length_m;
  sole_half_width_m = c.meta.sole_half_width_m;
  if (!(sole_half_length_m > 0.0 && sole_half_width_m > 0.0)) {
    error = log_path + ": metadata has no sole size";
    return false;
  }
  if (source == "sim_truth") {
    const std::string terrain = terrainKind(c.meta.config_text);
    if (!terrain.empty() && terrain != "flat") {
      data.sole_refusal = "the sole tilt in the simulator's truth is relative to a flat ground, and this run's "
                          "terrain is " + terrain;
    }
  }

  // Ticks must be consecutive for the lag model; a gap ends the valid runs there.
  const size_t n = c.stab.size();
  data.time_s.resize(n);
  data.zmp_valid.assign(n, 0);
  for (auto& v : data.zmp_control_m) v.resize(n);
  for (auto& v : data.zmp_measured_m) v.resize(n);
  for (auto& f : data.feet) {
    f.force_z_N.resize(n);
    f.moment_x_Nm.resize(n);
    f.moment_y_Nm.resize(n);
    f.compression_m.assign(n, std::nan(""));
    f.roll_rad.assign(n, std::nan(""));
    f.pitch_rad.assign(n, std::nan(""));
    f.valid.assign(n, 0);
  }
  // Full contact: all pads that the sole ever had on the ground.
  std::array<int, 2> max_pads{0, 0};
  for (const auto& kv : c.truth) {
    for (int f = 0; f < 2; ++f) max_pads[static_cast<size_t>(f)] = std::max(max_pads[static_cast<size_t>(f)], kv.second.pads[f]);
  }
  for (size_t k = 0; k < n; ++k) {
    const StabilizerSample& s = c.stab[k];
    const bool consecutive = k == 0 || s.tick == c.stab[k - 1].tick + 1;
    data.time_s[k] = s.time_s;
    data.zmp_valid[k] = s.zmp_ok && consecutive && std::isfinite(s.zmp_control[0]) &&
                        std::isfinite(s.zmp_control[1]) && std::isfinite(s.zmp_measured[0]) &&
                        std::isfinite(s.zmp_measured[1]);
    for (int a = 0; a < 2; ++a) {
      data.zmp_control_m[static_cast<size_t>(a)][k] = s.zmp_control[a];
      data.zmp_measured_m[static_cast<size_t>(a)][k] = s.zmp_measured[a];
    }
    // The truth of tick k-1 is the state after its physics step, i.e. what the sensors of
    // tick k read.
    const auto t = c.truth.find(s.tick - 1);
    for (int f = 0; f < 2; ++f) {
      FootSeries& foot = data.feet[static_cast<size_t>(f)];
      foot.force_z_N[k] = s.force_z[f];
      foot.moment_x_Nm[k] = s.cop[f][1] * s.force_z[f];
      foot.moment_y_Nm[k] = -s.cop[f][0] * s.force_z[f];
      bool ok = s.foot_ok[f] && consecutive;
      if (source == "sim_truth") {
        ok = ok && t != c.truth.end() && t->second.pads[f] == max_pads[static_cast<size_t>(f)] &&
             max_pads[static_cast<size_t>(f)] > 0;
        if (t != c.truth.end()) {
          foot.compression_m[k] = t->second.compression[f];
          foot.roll_rad[k] = t->second.roll[f];
          foot.pitch_rad[k] = t->second.pitch[f];
        }
      } else {
        // Raising the foot (P_z > 0) unloads the sole: compression -P_z.
        foot.compression_m[k] = -s.offset_z[f];
        foot.roll_rad[k] = s.offset_roll[f];
        foot.pitch_rad[k] = s.offset_pitch[f];
      }
      foot.valid[k] = ok && std::isfinite(foot.force_z_N[k]) && std::isfinite(foot.moment_x_Nm[k]) &&
                      std::isfinite(foot.moment_y_Nm[k]);
    }
  }
  return true;
}

IdentifiedParameters parseIdentifiedYaml(const std::string& yaml_text) {
  IdentifiedParameters p;
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(std::string("identification YAML: ") + e.what());
  }
  auto number = [](const YAML::Node& n, const std::string& key) -> std::optional<double> {
    if (!n || !n.IsMap() || !n[key]) return std::nullopt;
    double v = 0.0;
    try {
      v = n[key].as<double>();
    } catch (const YAML::Exception&) {
      throw std::runtime_error("identification YAML: " + key + " must be a number");
    }
    if (!std::isfinite(v) || v < 0.0) throw std::runtime_error("identification YAML: " + key + " must be >= 0");
    return v;
  };
  const YAML::Node lag = root["zmp_lag"];
  p.zmp_lag_x_s = number(lag, "x_s");
  p.zmp_lag_y_s = number(lag, "y_s");
  p.zmp_delay_s = number(lag, "delay_s");
  const YAML::Node soles = root["sole_stiffness"];
  const char* const sides[2] = {"left", "right"};
  for (int i = 0; i < 2; ++i) {
    const YAML::Node s = soles && soles.IsMap() ? soles[sides[i]] : YAML::Node();
    auto& o = p.soles[static_cast<size_t>(i)];
    o.vertical_N_per_m = number(s, "vertical_N_per_m");
    o.roll_Nm_per_rad = number(s, "roll_Nm_per_rad");
    o.pitch_Nm_per_rad = number(s, "pitch_Nm_per_rad");
    for (auto* v : {&o.vertical_N_per_m, &o.roll_Nm_per_rad, &o.pitch_Nm_per_rad}) {
      if (*v && !(**v > 0.0))
        throw std::runtime_error(std::string("identification YAML: sole_stiffness.") + sides[i] + " values must be > 0");
    }
  }
  return p;
}

}  // namespace softwalk::identify
