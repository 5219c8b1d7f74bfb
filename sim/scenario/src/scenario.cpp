// Scenario YAML -> SimScenario: the controller's keys through softwalk::loadScenario(), the
// world's here (schema documented in config/scenarios/README.md).
#include "softwalk/sim/scenario.hpp"

#include <cmath>
#include <limits>

namespace softwalk::sim {

namespace {

class WorldKeys final : public ScenarioExtension {
 public:
  explicit WorldKeys(SimScenario& out) : s_(out) {}

  void readTiming(config::YamlReader& timing, const Scenario& so_far) override {
    s_.world.timestep_s = timing.getDouble("physics_step_s", 0.001, 1e-5, 0.01);
    s_.world.servo_damping =
        timing.getChoice("servo_damping", {"actuator", "joint"}, "actuator") == "joint" ? ServoDamping::Joint
                                                                                        : ServoDamping::Actuator;
    const double control = so_far.timing.control_period_s;
    const double ratio = control / s_.world.timestep_s;
    if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-6) {
      timing.fail("control_period_s", "an integer multiple of timing.physics_step_s",
                  std::to_string(control) + " s with a physics step of " + std::to_string(s_.world.timestep_s) +
                      " s");
    }
  }

  void readSoles(config::YamlReader& soles, const Scenario& so_far) override {
    // The pads model the material the controller also reads (kind, E, nu, thickness).
    // Rigid soles keep the default pad options (unused by a rigid foot).
    const SoleMaterialConfig& m = so_far.soles;
    const SoftSoleOptions defaults;
    const std::string layout =
        soles.getChoice("layout", {"nodes", "cells", "corners_centre"}, toString(defaults.layout));
    const PadLayout pad_layout = layout == "cells"             ? PadLayout::Cells
                                 : layout == "corners_centre" ? PadLayout::CornersCentre
                                                              : PadLayout::Nodes;
    if (pad_layout == PadLayout::CornersCentre)
      for (const char* key : {"pads_x", "pads_y"})
        if (soles.has(key))
          soles.fail(key, "no pad count with layout: corners_centre (five pads: the corners and the centre)",
                     "a count");
    const int pads_x = soles.getInt("pads_x", defaults.pads_x, 2, 41);
    const int pads_y = soles.getInt("pads_y", defaults.pads_y, 2, 41);
    if (pad_layout == PadLayout::Nodes) {
      if (pads_x % 2 == 0)
        soles.fail("pads_x", "an odd count in [3, 41] with layout: nodes (Simpson weights)", std::to_string(pads_x));
      if (pads_y % 2 == 0)
        soles.fail("pads_y", "an odd count in [3, 41] with layout: nodes (Simpson weights)", std::to_string(pads_y));
    } else if (pad_layout == PadLayout::Cells) {
      if (pads_x > 40) soles.fail("pads_x", "a count in [2, 40] with layout: cells", std::to_string(pads_x));
      if (pads_y > 40) soles.fail("pads_y", "a count in [2, 40] with layout: cells", std::to_string(pads_y));
    }
    const double pad_radius = soles.getDouble("pad_radius_m", defaults.pad_radius_m, 0.001, 0.1);
    const double stiction_speed =
        soles.getDouble("friction_stiction_speed_mps", defaults.friction_stiction_speed_mps, 1e-6, 0.1);
    if (m.kind != softwalk::SoleKind::Soft) return;
    if (pad_radius > m.thickness_m)
      soles.fail("pad_radius_m", "a radius no larger than thickness_m", std::to_string(pad_radius));
    s_.world.sole = sim::SoleKind::SoftPads;
    SoftSoleOptions& o = s_.world.soft_sole;
    o.young_modulus_Pa = m.young_modulus_Pa;
    o.poisson_ratio = m.poisson_ratio;
    o.thickness_m = m.thickness_m;
    o.layout = pad_layout;
    o.pads_x = pads_x;
    o.pads_y = pads_y;
    o.pad_radius_m = pad_radius;
    o.friction_stiction_speed_mps = stiction_speed;
  }

  void readTopLevel(config::YamlReader& root, const Scenario& so_far) override {
    readTerrain(root.optionalChild("terrain"));
    readNoise(root.optionalChild("sensor_noise"));
    readCan(root.optionalChild("can"), so_far);
    readPlant(root.optionalChild("plant"));
    readDisturbances(root.optionalChild("disturbances"), so_far);
    auto fall = root.optionalChild("fall_detection");
    s_.fall.max_tilt_deg = fall.getDouble("max_tilt_deg", 30.0, 1.0, 90.0);
    s_.fall.min_com_height_m = fall.getDouble("min_com_height_m", 0.45, 0.0, 5.0);
    fall.finish();
  }

 private:
  void readPlant(config::YamlReader plant) {
    PlantOptions& p = s_.world.plant;
    p.mass_scale = plant.getDouble("mass_scale", 1.0, 0.1, 10.0);
    auto links = plant.optionalChild("link_mass_scale");
    for (const std::string& link : links.keys())
      p.link_mass_scale.emplace_back(link, links.getDouble(link, 0.0, 100.0));
    links.finish();
    auto com = plant.optionalChild("com_offset_m");
    for (const std::string& link : com.keys()) p.com_offset_m.emplace_back(link, com.getVector3(link, 1.0));
    com.finish();
    p.sole_stiffness_scale = plant.getDouble("sole_stiffness_scale", 1.0, 0.01, 100.0);
    p.servo_stiffness_scale = plant.getDouble("servo_stiffness_scale", 1.0, 0.01, 100.0);
    p.servo_damping_scale = plant.getDouble("servo_damping_scale", 1.0, 0.0, 100.0);
    p.friction_scale = plant.getDouble("friction_scale", 1.0, 0.01, 10.0);
    if (plant.has("servo_changes")) {
      for (auto& r : plant.getMappingList("servo_changes")) {
        PlantOptions::ServoChange c;
        c.at_s = r.getDouble("at_s", 0.0, 3600.0);
        c.stiffness_scale = r.getDouble("stiffness_scale", p.servo_stiffness_scale, 0.01, p.servo_stiffness_scale);
        c.damping_scale = r.getDouble("damping_scale", p.servo_damping_scale, 0.0, p.servo_damping_scale);
        if (!p.servo_changes.empty() && c.at_s < p.servo_changes.back().at_s)
          r.fail("at_s", "times in increasing order", std::to_string(c.at_s));
        r.finish();
        p.servo_changes.push_back(c);
      }
    }
    plant.finish();
  }

  void readDisturbances(config::YamlReader disturbances, const Scenario& so_far) {
    if (disturbances.has("pushes")) {
      for (auto& r : disturbances.getMappingList("pushes")) {
        PushConfig push;
        const bool timed = r.has("at_s");
        if (timed == r.has("at")) r.fail("at_s", "either at_s or at: {step, phase, fraction}", timed ? "both" : "neither");
        if (timed) {
          push.at_s = r.getDouble("at_s", 0.0, 3600.0);
        } else {
          auto at = r.child("at");
          push.step = at.getInt("step", 0, 0, 1000);
          push.trigger = at.getChoice("phase", {"ssp", "dsp"}, "ssp") == "dsp" ? PushTrigger::DoubleSupport
                                                                             : PushTrigger::SingleSupport;
          push.fraction = at.getDouble("fraction", 0.5, 0.0, 0.999);
          at.finish();
          if (!so_far.controller.walk.enabled)
            r.fail("at", "at_s (a scenario with task.kind walk for at: {step, phase})", "a standing task");
        }
        push.body = r.getString("body", "");
        push.impulse_Ns = r.getVector3("impulse_Ns", 1000.0);
        push.duration_s = r.getDouble("duration_s", 0.1, 1e-4, 10.0);
        r.finish();
        s_.pushes.push_back(push);
      }
    }
    disturbances.finish();
  }

  void readTerrain(config::YamlReader terrain) {
    WorldOptions& w = s_.world;
    const std::string kind = terrain.getChoice("kind", {"flat", "plank", "gravel", "plank_to_gravel"}, "flat");
    w.terrain = kind == "plank"             ? TerrainKind::Plank
                : kind == "gravel"          ? TerrainKind::Gravel
                : kind == "plank_to_gravel" ? TerrainKind::PlankToGravel
                                            : TerrainKind::Flat;
    auto plank = terrain.optionalChild("plank");
    w.plank.thickness_m = plank.getDouble("thickness_m", w.plank.thickness_m, 0.0, 0.2);
    w.plank.x_min_m = plank.getDouble("x_min_m", w.plank.x_min_m, -100.0, 100.0);
    w.plank.x_max_m = plank.getDouble("x_max_m", w.plank.x_max_m, -100.0, 100.0);
    plank.finish();
    auto gravel = terrain.optionalChild("gravel");
    GravelOptions& g = w.gravel;
    g.x_min_m = gravel.getDouble("x_min_m", g.x_min_m, -100.0, 100.0);
    g.x_max_m = gravel.getDouble("x_max_m", g.x_max_m, -100.0, 100.0);
    g.y_min_m = gravel.getDouble("y_min_m", g.y_min_m, -100.0, 100.0);
    g.y_max_m = gravel.getDouble("y_max_m", g.y_max_m, -100.0, 100.0);
    g.stone_diameter_min_m = gravel.getDouble("stone_diameter_min_m", g.stone_diameter_min_m, 0.002, 0.1);
    g.stone_diameter_max_m = gravel.getDouble("stone_diameter_max_m", g.stone_diameter_max_m, 0.002, 0.1);
    if (g.stone_diameter_max_m < g.stone_diameter_min_m) {
      gravel.fail("stone_diameter_max_m", "a value >= stone_diameter_min_m", std::to_string(g.stone_diameter_max_m));
    }
    g.mean_height_m = gravel.getDouble("mean_height_m", g.mean_height_m, 0.0, 0.2);
    g.top_spread_m = gravel.getDouble("top_spread_m", g.top_spread_m, 0.0, 0.05);
    gravel.finish();
    terrain.finish();
  }

  void readNoise(config::YamlReader noise) {
    SensorNoiseOptions& n = s_.sensor_noise;
    n.joint_position_std_rad = noise.getDouble("joint_position_std_rad", 0.0, 0.0, 0.1);
    n.joint_velocity_std_radps = noise.getDouble("joint_velocity_std_radps", 0.0, 0.0, 1.0);
    n.ft_force_std_N = noise.getDouble("ft_force_std_N", 0.0, 0.0, 100.0);
    n.ft_torque_std_Nm = noise.getDouble("ft_torque_std_Nm", 0.0, 0.0, 10.0);
    n.ft_force_bias_std_N = noise.getDouble("ft_force_bias_std_N", 0.0, 0.0, 100.0);
    n.ft_torque_bias_std_Nm = noise.getDouble("ft_torque_bias_std_Nm", 0.0, 0.0, 10.0);
    n.imu_gyro_std_radps = noise.getDouble("imu_gyro_std_radps", 0.0, 0.0, 1.0);
    n.imu_gyro_bias_std_radps = noise.getDouble("imu_gyro_bias_std_radps", 0.0, 0.0, 1.0);
    n.imu_orientation_std_rad = noise.getDouble("imu_orientation_std_rad", 0.0, 0.0, 0.1);
    n.imu_accel_std_mps2 = noise.getDouble("imu_accel_std_mps2", 0.0, 0.0, 10.0);
    noise.finish();
  }

  void readCan(config::YamlReader can, const Scenario& so_far) {
    CanSimConfig& c = s_.can;
    const std::string default_map = config::resolvePath(config::directoryOf(so_far.robot_path), "can_bus.yaml");
    const std::string map = can.getString("bus_map", "");
    c.bus_map_path = map.empty() ? default_map : config::resolvePath(config::directoryOf(so_far.path), map);
    if (!map.empty() && !config::fileExists(c.bus_map_path))
      can.fail("bus_map", "an existing bus map YAML (relative to the scenario file)", "\"" + map + "\"");
    auto link = can.optionalChild("noise");
    c.noise.drop_probability = link.getDouble("drop_probability", 0.0, 0.0, 1.0);
    c.noise.corrupt_probability = link.getDouble("corrupt_probability", 0.0, 0.0, 1.0);
    link.finish();
    c.episode_after_s = can.getDouble("episode_after_s", 1.5, 0.1, 60.0);
    if (can.has("faults")) {
      for (auto& f : can.getMappingList("faults")) {
        CanFaultConfig fc;
        fc.kind = f.getChoice("kind", {"drop", "duplicate", "delay", "corrupt_crc", "stuck", "servo_fault",
                                       "bus_off"}, "");
        const bool link_fault = fc.kind == "drop" || fc.kind == "duplicate" || fc.kind == "delay" ||
                                fc.kind == "corrupt_crc";
        if (link_fault) fc.direction = f.getChoice("direction", {"command", "feedback", "both"}, "feedback");
        if (fc.kind == "bus_off") {
          fc.bus = f.getString("bus");
        } else {
          fc.joint = f.getString("joint");
        }
        fc.at_s = f.getDouble("at_s", 0.0, 3600.0);
        if (link_fault || fc.kind == "bus_off") fc.duration_s = f.getDouble("duration_s", 0.0, 0.0, 3600.0);
        if (fc.kind == "delay") fc.delay_ticks = f.getInt("delay_ticks", 2, 1, 100);
        if (fc.kind == "servo_fault")
          fc.servo_fault = f.getChoice("fault", {"over_temperature", "driver", "encoder", "supply_voltage"},
                                       "over_temperature");
        fc.expect_event = f.getString("expect_event", "");
        fc.expect_safe_state = f.getChoice("expect_safe_state",
                                           {"", "normal", "damped_hold", "zero_torque_damping", "servo_off"}, "");
        f.finish();
        c.faults.push_back(fc);
      }
    }
    can.finish();
  }

  SimScenario& s_;
};

}  // namespace

SimScenario loadSimScenario(const std::string& path, const std::vector<std::string>& overrides) {
  SimScenario s;
  WorldKeys world(s);
  static_cast<Scenario&>(s) = loadScenario(path, &world, overrides);
  return s;
}

}  // namespace softwalk::sim
