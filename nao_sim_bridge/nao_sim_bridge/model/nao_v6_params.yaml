# NAO V6 (H25) physical parameters for the MuJoCo model built by build_model.py.
# Every number cites its row in /work/shared/NAO_FACTS.md ("NAO_FACTS §n <row> (<source key>)").
# Numbers that are NOT published anywhere (NAO_FACTS §7) are marked "ASSUMPTION" with the reason.
# Units: m, kg, kg*m^2, rad, rad/s, N*m. Frames: standard NAO frames (x forward, y left, z up),
# all joint frames parallel to the torso frame at the zero pose (NAO_FACTS §2 preamble).

links:
  NeckOffsetZ: 0.1265        # NAO_FACTS §1 NeckOffsetZ (DOC-L, NT, URDF5/6)
  ShoulderOffsetY: 0.098     # NAO_FACTS §1 ShoulderOffsetY (DOC-L)
  ShoulderOffsetZ: 0.100     # NAO_FACTS §1 ShoulderOffsetZ (DOC-L)
  UpperArmLength: 0.105      # NAO_FACTS §1 UpperArmLength (DOC-L; V3.2 90 mm not used)
  ElbowOffsetY: 0.015        # NAO_FACTS §1 ElbowOffsetY (DOC-L)
  LowerArmLength: 0.05595    # NAO_FACTS §1 LowerArmLength (DOC-L)
  HandOffsetX: 0.05775       # NAO_FACTS §1 HandOffsetX (DOC-L)
  HandOffsetZ: 0.01231       # NAO_FACTS §1 HandOffsetZ (DOC-L, URDF5 LHand; RHand 0.01213 typo not used)
  HipOffsetZ: 0.085          # NAO_FACTS §1 HipOffsetZ (DOC-L)
  HipOffsetY: 0.050          # NAO_FACTS §1 HipOffsetY (DOC-L)
  ThighLength: 0.100         # NAO_FACTS §1 ThighLength (DOC-L)
  TibiaLength: 0.1029        # NAO_FACTS §1 TibiaLength (DOC-L, NT V4-V6)
  # NAO_FACTS §1 FootHeight: 45.19 mm (DOC-L V3.3+, NT V6, BH-RD, HK-RD) against 45.11 mm (URDF5/6).
  # Choice: 45.19 mm, the value of the doc and of the two RoboCup teams that run real V6 robots.
  FootHeight: 0.04519

sole:   # left foot, origin = sole point under the ankle; the right foot mirrors y (NAO_FACTS §1 Foot sole)
  toe_x: 0.10010             # NAO_FACTS §1 Toe tip (HK-RD LEFT_SOLE_OUTLINE)
  heel_x: -0.05466           # NAO_FACTS §1 Heel (HK-RD; BH-FS -50.72 mm DIFFERS: HK-RD taken with the toe for one consistent outline)
  outer_y: 0.05172           # NAO_FACTS §1 Outer edge (HK-RD)
  inner_y: -0.03877          # NAO_FACTS §1 Inner edge (HK-RD, BH-FS)
  # ASSUMPTION: thickness of the collision box (only its bottom face touches the floor; not a robot figure).
  box_half_thickness: 0.005

# Hinge joints. axis in the joint frame; range = URDF5 = URDF6 limit (NAO_FACTS §2 table, column
# "URDF5 = URDF6 limit"); vmax = URDF5/6 velocity limit; effort = URDF5/6 effort (NAO_FACTS §2).
# Torque limits: two servo models, selected by servo.motor_model below (and per run by sim.yaml
# motor_model): "urdf" = these effort/vmax columns (V3-era figures, NAO_FACTS §2 note), "ds6" = the V6
# motors of the `motors:` section (stall torque at the joint x gear efficiency, no-load speed).
# RKneePitch: the doc gives -5.90..121.47 deg, URDF5/6 use the left range for both; URDF taken (§2 DIFFERS).
# L/RHipPitch: URDF -1.53589 (= doc -88 deg); BH-JL -93 deg and V3.3 -101.6 deg not used (§2 DIFFERS).
# Hand: "normalised 0..1" (NAO_FACTS §2 LHand row) is simulated as a 0..1 rad hinge about x.
joints:
  HeadYaw:        {axis: z, range: [-2.08567, 2.08567],    vmax: 8.26797, effort: 1.547}   # NAO_FACTS §2 HeadYaw (URDF5/6)
  HeadPitch:      {axis: y, range: [-0.671952, 0.514872],  vmax: 7.19407, effort: 1.532}   # NAO_FACTS §2 HeadPitch (URDF5/6)
  LShoulderPitch: {axis: y, range: [-2.08567, 2.08567],    vmax: 8.26797, effort: 1.329}   # NAO_FACTS §2 LShoulderPitch
  LShoulderRoll:  {axis: z, range: [-0.314159, 1.32645],   vmax: 7.19407, effort: 1.7835}  # NAO_FACTS §2 LShoulderRoll
  LElbowYaw:      {axis: x, range: [-2.08567, 2.08567],    vmax: 8.26797, effort: 1.547}   # NAO_FACTS §2 LElbowYaw
  LElbowRoll:     {axis: z, range: [-1.54462, -0.0349066], vmax: 7.19407, effort: 1.532}   # NAO_FACTS §2 LElbowRoll
  LWristYaw:      {axis: x, range: [-1.82387, 1.82387],    vmax: 24.6229, effort: 0.4075}  # NAO_FACTS §2 LWristYaw
  LHand:          {axis: x, range: [0.0, 1.0],             vmax: 8.33,    effort: 0.292}   # NAO_FACTS §2 LHand (URDF5)
  RShoulderPitch: {axis: y, range: [-2.08567, 2.08567],    vmax: 8.26797, effort: 1.329}   # NAO_FACTS §2 RShoulderPitch
  RShoulderRoll:  {axis: z, range: [-1.32645, 0.314159],   vmax: 7.19407, effort: 1.783}   # NAO_FACTS §2 RShoulderRoll
  RElbowYaw:      {axis: x, range: [-2.08567, 2.08567],    vmax: 8.26797, effort: 1.547}   # NAO_FACTS §2 RElbowYaw
  RElbowRoll:     {axis: z, range: [0.0349066, 1.54462],   vmax: 7.19407, effort: 1.532}   # NAO_FACTS §2 RElbowRoll
  RWristYaw:      {axis: x, range: [-1.82387, 1.82387],    vmax: 24.6229, effort: 0.4075}  # NAO_FACTS §2 RWristYaw
  RHand:          {axis: x, range: [0.0, 1.0],             vmax: 8.33,    effort: 0.292}   # NAO_FACTS §2 RHand (URDF5)
  # NAO_FACTS §2 L/RHipYawPitch (shared motor) and §1 HipYawPitch axis: (0, 1/sqrt2, -1/sqrt2) left, (0, 1/sqrt2, +1/sqrt2) right
  LHipYawPitch:   {axis: [0.0, 0.70710678, -0.70710678], range: [-1.14529, 0.740718], vmax: 4.16174, effort: 3.348}
  RHipYawPitch:   {axis: [0.0, 0.70710678, 0.70710678],  range: [-1.14529, 0.740718], vmax: 4.16174, effort: 3.348}
  LHipRoll:       {axis: x, range: [-0.379435, 0.79046],   vmax: 4.16174, effort: 3.348}   # NAO_FACTS §2 LHipRoll
  LHipPitch:      {axis: y, range: [-1.53589, 0.48398],    vmax: 6.40239, effort: 3.023}   # NAO_FACTS §2 LHipPitch
  LKneePitch:     {axis: y, range: [-0.0923279, 2.11255],  vmax: 6.40239, effort: 3.023}   # NAO_FACTS §2 LKneePitch
  LAnklePitch:    {axis: y, range: [-1.18944, 0.922581],   vmax: 6.40239, effort: 3.023}   # NAO_FACTS §2 LAnklePitch
  LAnkleRoll:     {axis: x, range: [-0.397761, 0.768992],  vmax: 4.16174, effort: 3.348}   # NAO_FACTS §2 LAnkleRoll
  RHipRoll:       {axis: x, range: [-0.79046, 0.379435],   vmax: 4.16174, effort: 3.348}   # NAO_FACTS §2 RHipRoll
  RHipPitch:      {axis: y, range: [-1.53589, 0.48398],    vmax: 6.40239, effort: 3.0226}  # NAO_FACTS §2 RHipPitch
  RKneePitch:     {axis: y, range: [-0.0923279, 2.11255],  vmax: 6.40239, effort: 3.0226}  # NAO_FACTS §2 RKneePitch (URDF range)
  RAnklePitch:    {axis: y, range: [-1.1863, 0.932006],    vmax: 6.40239, effort: 3.0226}  # NAO_FACTS §2 RAnklePitch
  RAnkleRoll:     {axis: x, range: [-0.768992, 0.397761],  vmax: 4.16174, effort: 3.348}   # NAO_FACTS §2 RAnkleRoll

# Per-link inertial data: mass [kg], com [m] in the link (joint) frame, inertia [kg m^2] about the CoM as
# [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (URDF tensor elements = MuJoCo fullinertia order). NAO_FACTS §3 table.
# Right-side links mirror the left (y -> -y, so Ixy and Iyz change sign) except RBicep, which §3 lists.
# (The slight right-side inertia differences of URDF5 listed in §3 prose are not used: mirrored instead.)
inertia:
  torso:     {mass: 1.04956, com: [-0.00413, 0.0, 0.04342],     I: [3.08361e-3, 2.88350e-3, 1.59240e-3, 1.43116e-5, -3.30211e-5, -2.70793e-5]}  # NAO_FACTS §3 Torso
  neck:      {mass: 0.07842, com: [-0.00001, 0.0, -0.02742],    I: [1.60324e-5, 1.70394e-5, 5.53372e-6, 1.57e-9, 3.16276e-9, -5.295e-8]}         # NAO_FACTS §3 Neck
  head:      {mass: 0.65973, com: [0.00109, 0.00146, 0.05719],  I: [7.7097e-4, 6.80374e-4, 7.14702e-4, 4.76784e-6, 9.62477e-6, -1.85791e-5]}     # NAO_FACTS §3 Head V6 (URDF6)
  l_shoulder: {mass: 0.09304, com: [-0.00165, -0.02663, 0.00014], I: [1.83025e-5, 1.39005e-5, 2.01862e-5, 2.06011e-6, 1.88776e-9, -3.66592e-7]}  # NAO_FACTS §3 LShoulder
  l_bicep:   {mass: 0.15777, com: [0.02455, 0.00563, 0.00330],  I: [8.7181e-5, 2.74712e-4, 2.41812e-4, -2.53381e-5, -1.4213e-5, 4.71439e-7]}      # NAO_FACTS §3 LBicep
  r_bicep:   {mass: 0.15777, com: [0.02455, -0.00563, 0.00330], I: [1.03401e-4, 2.70770e-4, 2.54529e-4, 5.48849e-5, -1.32643e-5, 9.16707e-6]}     # NAO_FACTS §3 RBicep
  l_elbow:   {mass: 0.06483, com: [-0.02744, 0.0, -0.00014],    I: [5.59588e-6, 2.66179e-5, 2.76294e-5, 4.21e-9, 2.92241e-7, -1.84e-9]}           # NAO_FACTS §3 LElbow
  l_forearm: {mass: 0.07761, com: [0.02556, 0.00281, 0.00076],  I: [2.46746e-5, 3.83837e-5, 3.59708e-5, 3.23152e-6, 1.58221e-6, 1.39194e-7]}     # NAO_FACTS §3 LForeArm
  l_wrist:   {mass: 0.18533, com: [0.03434, -0.00088, 0.00308], I: [6.86477e-5, 1.35756e-4, 1.33228e-4, 1.15465e-7, -2.87254e-6, 2.67539e-6]}    # NAO_FACTS §3 LWrist + hand
  l_pelvis:  {mass: 0.06981, com: [-0.00781, -0.01114, 0.02661], I: [2.3407e-5, 4.76355e-5, 4.97021e-5, 1.07922e-6, -1.76003e-6, 2.76058e-6]}    # NAO_FACTS §3 LPelvis
  l_hip:     {mass: 0.14053, com: [-0.01549, 0.00029, -0.00515], I: [2.38445e-5, 6.08246e-5, 5.43691e-5, -6.53605e-7, 7.12893e-6, -2.14072e-7]}  # NAO_FACTS §3 LHip
  l_thigh:   {mass: 0.38968, com: [0.00138, 0.00221, -0.05373], I: [5.09844e-4, 4.65358e-4, 3.01098e-4, 2.11296e-6, 5.64129e-5, -7.91029e-6]}    # NAO_FACTS §3 LThigh
  l_tibia:   {mass: 0.30142, com: [0.00453, 0.00225, -0.04936], I: [4.46171e-4, 3.88084e-4, 1.85516e-4, 3.70584e-6, -3.09008e-5, 6.01953e-6]}    # NAO_FACTS §3 LTibia
  l_ankle:   {mass: 0.13416, com: [0.00045, 0.00029, 0.00685],  I: [3.22034e-5, 6.7943e-5, 5.48269e-5, -8.83212e-9, 4.27549e-6, 2.84849e-7]}     # NAO_FACTS §3 LAnklePitch link
  l_foot:    {mass: 0.17184, com: [0.02542, 0.00330, -0.03239], I: [8.72911e-5, 3.53024e-4, 4.12846e-4, 8.71925e-6, -2.10563e-6, 3.73459e-7]}    # NAO_FACTS §3 LFoot

# The Hand joint needs a moving body; the URDFs put the hand mass inside "wrist" and give the fingers
# 2 g placeholders (NAO_FACTS §3 note). The hand body takes those 2 g OUT of the wrist mass, at the wrist
# CoM, so the total mass and CoM stay the URDF6 figures.
hand_mass: 0.002             # NAO_FACTS §3 "the fingers carry 2 g placeholders" (URDF5)
hand_inertia: 1.0e-7         # ASSUMPTION: tiny point-like inertia of that 2 g placeholder [kg m^2]

# FSR cells in the ankle (AnkleRoll) frame, NAO_FACTS §4, in contract.FSR_CELLS order
# (front_left, front_right, back_left, back_right per foot). z = the sole plane (-FootHeight, see links).
fsr:
  l_foot_front_left:  [0.07025, 0.0299]    # NAO_FACTS §4 LFsrFL (DOC-FSR, URDF5/6)
  l_foot_front_right: [0.07025, -0.0231]   # NAO_FACTS §4 LFsrFR
  l_foot_back_left:   [-0.03025, 0.0299]   # NAO_FACTS §4 LFsrRL
  l_foot_back_right:  [-0.02965, -0.0191]  # NAO_FACTS §4 LFsrRR
  r_foot_front_left:  [0.07025, 0.0231]    # NAO_FACTS §4 RFsrFL
  r_foot_front_right: [0.07025, -0.0299]   # NAO_FACTS §4 RFsrFR
  r_foot_back_left:   [-0.03025, 0.0191]   # NAO_FACTS §4 RFsrRL
  r_foot_back_right:  [-0.02965, -0.0299]  # NAO_FACTS §4 RFsrRR
fsr_max_N: 25.0              # NAO_FACTS §4 Working range 0-25 N per sensor (DOC-FSR, DS6)

imu:
  accelerometer: [-0.008, 0.00606, 0.027]  # NAO_FACTS §5 Accelerometer position (DOC-IMU, URDF5/6)
  gyrometer: [-0.008, 0.006, 0.029]        # NAO_FACTS §5 Gyrometer position (DOC-IMU, URDF5/6)

# Servos. NAO's position-loop gains, rotor inertia, joint friction are NOT published (NAO_FACTS §7).
servo:
  # ASSUMPTION: kp_j = effort_j / e_sat, i.e. at stiffness 1 a joint reaches its effort limit at a
  # position error of e_sat (a stiff servo, like NAO at stiffness 1.0 which holds postures to ~1 deg).
  e_sat_rad: 0.05
  # ASSUMPTION: kv_j = kp_j * t_d (derivative time of the servo's PD loop).
  t_d_s: 0.004
  # ASSUMPTION: reflected rotor inertia (rotor ~1e-7 kg m^2 times gear ratio^2 ~ 150^2..200^2, gear
  # ratios NAO_FACTS §2 DS6 table); one value for every joint, it also keeps the light hand stable.
  armature: 0.002
  # ASSUMPTION: viscous joint damping (gear friction; not published, NAO_FACTS §7).
  damping: 0.01
  # Which servo model the MJCF gets (NaoSim can switch per run, sim.yaml motor_model):
  # "ds6" (V6 motors, section `motors`) or "urdf" (effort / vmax columns of `joints`).
  motor_model: ds6

# V6 motors (NAO_FACTS §2 "Motors and gear ratios — V6 (DS6)"). Per motor type: no-load speed [rpm],
# stall torque [mN·m], continuous torque [mN·m] of the DC motor; per joint: motor type and gear ratio.
# The DS6 model of a joint: stall torque tau_s = stall * ratio * eta, no-load speed w_0 = rpm * 2 pi / 60 / ratio,
# available torque along the DC motor's line tau(w) = tau_s * (1 - w / w_0) (sim.py).
motors:
  # ASSUMPTION (not published for NAO, NAO_FACTS §7): gear efficiency eta of the whole train.
  # NAO's reductions are multi-stage gear trains (Gouaillier et al. 2009, "Mechatronic design of NAO
  # humanoid", ICRA); the stage count is not published. maxon's catalogue convention for its small
  # gearheads is a maximum efficiency of about 90 % per stage (0.9^n: 81 / 73 / 66 % for 2 / 3 / 4
  # stages); a ratio of 130-201 needs about 4 stages of ~3.4-3.8 each, so eta = 0.9^4 = 0.656 for the
  # legs. A planetary stage can lose as little as 3 % (maxon GPX, Design World 2020), which would give
  # 0.885: eta is the number to vary when a figure depends on the torque ceiling.
  gear_efficiency: 0.656
  types:                     # NAO_FACTS §2 DS6 motor table
    1: {model: 22NT82213P, no_load_rpm: 8700.0,  stall_mNm: 65.0, continuous_mNm: 17.8}
    2: {model: 17N88208E,  no_load_rpm: 8400.0,  stall_mNm: 9.4,  continuous_mNm: 4.9}
    3: {model: 16GT83210E, no_load_rpm: 10700.0, stall_mNm: 14.3, continuous_mNm: 6.2}
    4: {model: DCX 16S,    no_load_rpm: 11400.0, stall_mNm: 22.4, continuous_mNm: 2.6}
    5: {model: 22NT Z20,   no_load_rpm: 8700.0,  stall_mNm: 65.0, continuous_mNm: 17.8}
  joints:                    # NAO_FACTS §2 DS6 joint table: [motor type, gear ratio]; L/R share the row
    HeadYaw: [3, 150.27]
    HeadPitch: [3, 173.22]
    ShoulderPitch: [4, 150.27]
    ShoulderRoll: [3, 173.22]
    ElbowYaw: [3, 150.27]
    ElbowRoll: [3, 173.22]
    WristYaw: [2, 50.61]
    Hand: [2, 36.24]
    HipYawPitch: [1, 201.3]
    HipRoll: [1, 201.3]
    HipPitch: [5, 130.85]
    KneePitch: [5, 130.85]
    AnklePitch: [5, 130.85]
    AnkleRoll: [1, 201.3]

# Keyframes: posture choices (not robot facts). Hip height above the sole per NAO_FACTS §6.
keyframes:
  standing:
    hip_height: 0.225        # NAO_FACTS §6 HULKs walk height 0.225 m (B-Human walkHipHeight 0.230)
    arms: {ShoulderPitch: 1.5708, ShoulderRoll: 0.1, ElbowYaw: -1.2, ElbowRoll: -0.5}  # left side; right mirrors roll/yaw signs
  crouching:
    hip_height: 0.18         # posture choice: deeper knee bend; inside the "200-235 mm works" band minus margin (NAO_FACTS §6)
    arms: {ShoulderPitch: 1.5708, ShoulderRoll: 0.1, ElbowYaw: -1.2, ElbowRoll: -0.5}

# Visual-only geoms (massless, collision-free, group 1) for the viewer: sizes are cosmetic, not robot data.
visual:
  torso_box_half: [0.04, 0.05, 0.06]
  torso_box_pos: [-0.01, 0.0, 0.045]
  head_radius: 0.06
  head_pos_z: 0.055
  upper_arm_radius: 0.025
  lower_arm_radius: 0.02
  hand_radius: 0.02
  thigh_radius: 0.03
  tibia_radius: 0.028
  site_size: 0.005
# Initial torso height before a keyframe is applied (any height clear of the floor) [m]
initial_torso_z: 0.4
# Bracket [m] of the keyframe solver's search for the hip's fore-aft offset over the ankle
keyframe_search_dx: 0.08
