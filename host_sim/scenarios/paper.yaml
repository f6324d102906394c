# The paper's reference scenario (section IV): a two-link arm slides its tool along an unknown
# sinusoidal surface, tracking a path seen by an uncalibrated camera while pressing with 20 + 5 sin 2t N.
# Every key is required. Units are in the key names.
name: paper

plant:
  # The plant as it is: l1 +10 %, l2 −10 %, m1 and m2 +20 %, a +10 %, b −10 %, f +15 %, θc −15 %.
  true:
    arm:
      link1_length_m: 0.55
      link2_length_m: 0.405
      link1_mass_kg: 3.0
      link2_mass_kg: 2.4
      gravity_m_s2: 9.81
      viscous_friction_nm_s_rad: [0.0, 0.0]
      coulomb_friction_nm: [0.0, 0.0]
      coulomb_smoothing_rad_s: 0.001
      torque_limit_nm: [0.0, 0.0]        # 0 = no limit
    surface:
      a_1_m: 1.32
      b_rad: 0.225
    camera:
      focal_length_m: 0.0138
      pixel_density_px_m: 100000.0
      depth_m: 1.2
      rotation_rad: 0.255
      principal_point_px: [320.0, 240.0]
      image_size_px: [640.0, 480.0]
      radial_k1: 0.0
  # The plant as the controller is told.
  nominal:
    arm:
      link1_length_m: 0.50
      link2_length_m: 0.45
      link1_mass_kg: 2.5
      link2_mass_kg: 2.0
      gravity_m_s2: 9.81
      viscous_friction_nm_s_rad: [0.0, 0.0]
      coulomb_friction_nm: [0.0, 0.0]
      coulomb_smoothing_rad_s: 0.001
      torque_limit_nm: [0.0, 0.0]
    surface:
      a_1_m: 1.2
      b_rad: 0.25
    camera:
      focal_length_m: 0.012
      pixel_density_px_m: 100000.0
      depth_m: 1.2
      rotation_rad: 0.30
      principal_point_px: [320.0, 240.0]
      image_size_px: [640.0, 480.0]
      radial_k1: 0.0
  contact:
    model: rigid                 # rigid | compliant
    bilateral: false             # false: the tool can leave the surface
    baumgarte_omega_rad_s: 200.0
    stiffness_n_m: 100000.0      # compliant only
    damping_n_s_m: 500.0         # compliant only

sensors:
  camera:
    frame_rate_hz: 1000.0
    latency_s: 0.0
    pixel_noise_std_px: 0.0
    noise_seed: 1
  encoder:
    ideal: true
    counts_per_rev: 524288
    velocity_filter_hz: 200.0
  force_sensor:
    mount_angle_rad: 0.0
    bias_n: [0.0, 0.0]
    noise_std_n: 0.0
    range_n: 200.0
    noise_seed: 2

task:
  duration_s: 10.0
  control_period_s: 0.001
  plant_substeps: 10
  start_r1_m: 0.20
  start_pixel_px: [520.0, 199.0]
  xd_rate_px_s: 5.0              # u_d(t) = start_pixel_u + rate t + lap_amplitude (1 - cos(2 pi t / lap_period))
  xd_lap_amplitude_px: 0.0       # 0: no laps (the paper's ramp)
  xd_lap_period_s: 0.0
  lambda_d_offset_n: 20.0
  lambda_d_amplitude_n: 5.0
  lambda_d_omega_rad_s: 2.0
  image_path_r1_range_m: [0.0, 0.6]
  image_path_spacing_m: 0.001

controller:
  kind: adaptive                 # adaptive (the paper's law) | hold_pd (joint PD holding the start pose)
  scalar: double                 # double | float | fixed (Q23.40): the controller core's scalar type
  initial_weights: nominal       # nominal | true: the model the initial weights are fitted to
  hold_pd:
    kp_nm_rad: [200.0, 200.0]
    kd_nm_s_rad: [20.0, 20.0]
  adaptive:                      # the paper's gains
    alpha: 0.6
    beta: 0.01
    gamma: 15.0
    kappa: 0.5
    kp: [0.0038, 0.0038]
    kv: [200.0, 200.0]
    rbf_grid: [8, 5]
    rbf_q1_range_rad: [-3.141592653589793, 3.141592653589793]
    rbf_q2_range_rad: [0.0, 3.141592653589793]
    rbf_width: 1.1
    k1: 0.001
    k2: 0.001
    k3: 0.001
    k4: 0.001
    l_d: 0.01
    l_m: 0.01
    l_x: 0.01
    l_f: 0.01
    leakage_target: zero         # zero (as printed: -k W) | initial (-k (W - W(0)))
    update_direction: full       # full (s as printed) | motion (s without its normal part)
    km_bar: 0.001
    kf: 0.001
    rotation: printed            # printed | smoothed | identity (R of eqs. 35-36)
    rotation_boundary: 1.0       # smoothed only: |s_xN| below which R blends towards I
    switching: sign              # sign | boundary_layer (eq. 28)
    switching_boundary: 1.0      # boundary_layer only: width of sat(x / width)
    bounds_m: [-1000.0, 1000.0]  # projection (34): every weight of each network stays inside
    bounds_x: [-1000000.0, 1000000.0]
    bounds_f: [-1000.0, 1000.0]
    bounds_d: [-10000.0, 10000.0]
    ddq_r_filter_hz: 50.0        # q̈_r = low-passed backward difference of q̇_r
    feature_max_age_s: 0.05      # an older image feature stops the controller (zero torque)
    torque_limit_nm: [100.0, 100.0]
    singularity_threshold: 0.0001  # relative |det| below which Ĵ or Ĵ_m·Ĵ⁺ counts as singular

supervision:                     # what the firmware stops on besides the controller's own faults
  max_joint_speed_rad_s: 10.0    # the drives' limit: a faster |q̇|, or |Δq| per period, is a sensor fault
  image_error_limit_px: 10.0     # |x − x_d| beyond this …
  force_error_limit_n: 10.0      # … or |λ − λ_d| beyond this: a count up per period beyond, down
  error_limit_periods: 200       # per period within; reaching this stops the rig
