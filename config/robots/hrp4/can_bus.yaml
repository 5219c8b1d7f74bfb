# HRP-4 servo and sensor buses for the softwalk servo protocol (hal/can/PROTOCOL.md).
# Classic CAN 2.0A, 1 Mbit/s, 8-byte frames. Each joint name (URDF joint) maps to a bus
# and a node ID (1..127, unique on its bus); F/T sensors and the IMU are nodes too.
# The bus budget behind this map (PROTOCOL.md section 6): at 200 Hz with slow feedback at
# 100 Hz and heartbeats at 10 Hz, at most 9 joints fit on one bus at <= 70 % load, so the
# 30 joints take 4 buses; each leg owns a bus (with its ankle F/T sensor), so a fault on
# an arm bus cannot take a leg down.
protocol_version: 1
bitrate_bps: 1000000
control_rate_hz: 200            # one SYNC, one command and one feedback per joint per tick
slow_feedback_divider: 2        # slow feedback every 2nd SYNC per node (100 Hz), staggered by node
heartbeat_period_s: 0.1         # 10 Hz per node
watchdog_timeout_s: 0.015       # servo watchdog: 3 ticks without a valid command
max_bus_load: 0.70              # design limit, worst-case bit stuffing
buses:                          # bus name -> SocketCAN interface on the control PC
  can0: {interface: can0}       # right leg, right ankle F/T, pelvis IMU
  can1: {interface: can1}       # left leg, left ankle F/T
  can2: {interface: can2}       # chest, right arm
  can3: {interface: can3}       # neck, left arm
joints:                         # URDF joint name -> {bus, node}
  R_HIP_Y: {bus: can0, node: 1}
  R_HIP_R: {bus: can0, node: 2}
  R_HIP_P: {bus: can0, node: 3}
  R_KNEE_P: {bus: can0, node: 4}
  R_ANKLE_P: {bus: can0, node: 5}
  R_ANKLE_R: {bus: can0, node: 6}
  L_HIP_Y: {bus: can1, node: 1}
  L_HIP_R: {bus: can1, node: 2}
  L_HIP_P: {bus: can1, node: 3}
  L_KNEE_P: {bus: can1, node: 4}
  L_ANKLE_P: {bus: can1, node: 5}
  L_ANKLE_R: {bus: can1, node: 6}
  CHEST_P: {bus: can2, node: 1}
  CHEST_Y: {bus: can2, node: 2}
  R_SHOULDER_P: {bus: can2, node: 3}
  R_SHOULDER_R: {bus: can2, node: 4}
  R_SHOULDER_Y: {bus: can2, node: 5}
  R_ELBOW_P: {bus: can2, node: 6}
  R_WRIST_Y: {bus: can2, node: 7}
  R_WRIST_P: {bus: can2, node: 8}
  R_WRIST_R: {bus: can2, node: 9}
  NECK_Y: {bus: can3, node: 1}
  NECK_P: {bus: can3, node: 2}
  L_SHOULDER_P: {bus: can3, node: 3}
  L_SHOULDER_R: {bus: can3, node: 4}
  L_SHOULDER_Y: {bus: can3, node: 5}
  L_ELBOW_P: {bus: can3, node: 6}
  L_WRIST_Y: {bus: can3, node: 7}
  L_WRIST_P: {bus: can3, node: 8}
  L_WRIST_R: {bus: can3, node: 9}
sensors:                        # sensor name -> {kind, URDF frame, bus, node}
  # force_torque: force frame 0x200+node and torque frame 0x300+node every tick.
  # imu: orientation 0x200+node, gyro 0x300+node, accelerometer 0x380+node every tick.
  right_ft: {kind: force_torque, frame: r_ankle_ft, bus: can0, node: 32}
  left_ft: {kind: force_torque, frame: l_ankle_ft, bus: can1, node: 32}
  imu: {kind: imu, frame: imu, bus: can0, node: 48}
