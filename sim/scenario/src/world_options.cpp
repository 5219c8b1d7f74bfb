#include "softwalk/sim/world_options.hpp"

namespace softwalk::sim {

const char* toString(TerrainKind kind) {
  switch (kind) {
    case TerrainKind::Flat: return "flat";
    case TerrainKind::Plank: return "plank";
    case TerrainKind::Gravel: return "gravel";
    case TerrainKind::PlankToGravel: return "plank_to_gravel";
  }
  return "unknown";
}

const char* toString(Integrator integrator) {
  switch (integrator) {
    case Integrator::Euler: return "euler";
    case Integrator::Implicit: return "implicit";
  }
  return "unknown";
}

const char* toString(SoleKind kind) {
  switch (kind) {
    case SoleKind::RigidFootBox: return "rigid_foot_box";
    case SoleKind::SoftPads: return "soft_pads";
  }
  return "unknown";
}

const char* toString(ServoDamping damping) {
  switch (damping) {
    case ServoDamping::Actuator: return "actuator";
    case ServoDamping::Joint: return "joint";
  }
  return "unknown";
}

const char* toString(PadLayout layout) {
  switch (layout) {
    case PadLayout::Cells: return "cells";
    case PadLayout::Nodes: return "nodes";
    case PadLayout::CornersCentre: return "corners_centre";
  }
  return "unknown";
}

}  // namespace softwalk::sim
