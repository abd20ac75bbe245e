#pragma once
/// @file
/// Tuning of the Mixed Kalman Filter. Every field has a documented default;
/// the app maps its configuration file onto this struct. Noises are standard
/// deviations in SI units unless the name says otherwise.

#include <array>
#include <cstdint>

#include "velest/estimation/samples.hpp"
#include "velest/estimation/steering_offset.hpp"
#include "velest/estimation/wheel_radius.hpp"
#include "velest/estimation/zoh.hpp"

namespace velest::estimation {

enum class MkfMode : std::uint8_t {
  kBaseline = 0,   ///< IMUs, wheel speeds, torques, steering only (the paper's "baseline")
  kReference = 1,  ///< also the optical and GNSS velocity sensors (the paper's "reference", target generation)
};

/// The filter's vehicle model (the app's `[mkf] model`).
enum class MkfModel : std::uint8_t {
  /// Srinivasan et al.'s filter, bit for bit: the wheel update assumes each wheel rolls along its
  /// heading (no slip angle), so its lateral component pulls vy to the no-slip kinematic value.
  kPaper = 0,
  /// The wheel update measures only the speed along each wheel's heading; vy and the yaw rate are tied
  /// to the measured lateral acceleration and yaw acceleration through the tyres' lateral forces
  /// (four-wheel single-track model with load transfer and saturating Magic Formula tyres; see
  /// tyre_model.hpp), with a friction-utilisation-dependent model error and a weak vy prior.
  kSingleTrack = 1,
};

/// Process noise of the propagation model v' = a + [vy r, -vx r] + n_v, r' = n_r, a' = n_a,
/// as white-noise spectral densities: the variance added per step is sigma^2 * dt.
struct MkfProcessNoise {
  double vel_m_s2{0.5};        ///< n_v, sqrt((m/s^2)^2 s): model error of v'
  double yaw_acc_rad_s2{1.5};  ///< n_r, sqrt((rad/s^2)^2 s): yaw acceleration
  double jerk_m_s3{20.0};      ///< n_a, sqrt((m/s^3)^2 s): rate of change of acceleration
};

/// Noise of one IMU.
struct MkfImuNoise {
  double accel_m_s2{0.35};  ///< per-sample accelerometer noise (m/s^2), incl. vibration
  double gyro_rad_s{0.01};  ///< per-sample gyro noise (rad/s)
};

/// Noise of the combined wheel-velocity measurement (UKF update).
struct MkfWheelNoise {
  double omega_rad_s{0.3};  ///< wheel-speed noise (rad/s), passed through the UKF
  double delta_rad{0.01};   ///< steering-angle noise (rad), passed through the UKF
  double torque_nm{8.0};    ///< torque noise (N m), passed through SR(T) in the UKF
  double long_m_s{0.15};    ///< additive model error along x (m/s): radius errors
  double lat_m_s{0.15};     ///< additive model error along y (m/s) at zero lateral acceleration
  /// The SR map is uncertain away from zero slip (grip, surface): an extra longitudinal error of
  /// slip_rel_uncertainty * |SR| * wheel speed (1 sigma).
  double slip_rel_uncertainty{0.5};
  /// The wheel's own slip angle is not modelled (it is assumed to roll along its heading): an extra lateral error
  /// of slip_angle_per_ay * |ay| * |vx| (1 sigma), the slip angle growing with the lateral acceleration
  /// (rad per m/s^2; about 6 degrees at 15 m/s^2).
  double slip_angle_per_ay{0.007};
  /// MkfModel::kSingleTrack: additive model error of the speed along the wheel's heading (m/s), in place of
  /// long_m_s: the SR map's error is slow (surface, load), so the filter must not average it away.
  double heading_m_s{0.4};
  /// MkfModel::kSingleTrack: slip_rel_uncertainty of the heading update (the SR map's error beyond the grip's).
  double heading_slip_rel{2.0};
  /// MkfModel::kSingleTrack: the SR map knows only the torque, but a wheel at a large slip angle has little
  /// longitudinal stiffness left (combined slip) and spins up or down with almost no torque: an extra error
  /// of heading_slip_per_rad2 * slip angle^2 * wheel speed (1 sigma), the wheel's slip angle from the state
  /// (0.2 rad: 24 % of its speed). Chosen on the tuning drives: tools/eval/README.md.
  double heading_slip_per_rad2{6.0};
};

/// The torque-to-slip-ratio map SR(T): the inverse of a pure longitudinal Magic
/// Formula F = D Fz sin(C atan(B SR)) (E = 0 in the inverse), with F = T / R and
/// Fz from static load, longitudinal and lateral load transfer (from the
/// estimated accelerations) and aerodynamic downforce (from the estimated vx).
struct SlipMapConfig {
  double mf_b{12.0};               ///< Magic Formula stiffness factor B
  double mf_c{1.65};               ///< Magic Formula shape factor C
  double mf_d{1.5};                ///< Magic Formula peak factor D (friction coefficient)
  double mass_kg{190.0};           ///< vehicle mass
  double cog_height_m{0.262};      ///< CoG height, for load transfer
  double downforce_n_s2_m2{1.90};  ///< downforce F = c vx^2, split evenly over the four wheels
  double min_load_n{80.0};         ///< lower bound of a wheel's normal load (N)
  double max_force_ratio{0.9};     ///< |F / (D Fz)| above this: the wheel is at its grip limit, SR unknown
  double max_abs_slip{0.15};       ///< skip the wheel update when even the best wheel has |SR| above this
};

/// Per-sensor staleness limits: a channel is stale when its held sample is older than this.
struct MkfStaleness {
  std::array<TimeNs, kNumImus> imu_ns{{20'000'000, 30'000'000}};  ///< IMU1 200 Hz, IMU2 125 Hz: 4 periods
  TimeNs wheel_ns{40'000'000};                                    ///< 100 Hz: 4 periods
  TimeNs steering_ns{20'000'000};                                 ///< 200 Hz: 4 periods
  std::array<TimeNs, kNumVelocitySources> velocity_ns{{40'000'000, 200'000'000}};  ///< optical 100 Hz, GNSS 20 Hz
};

/// Standstill bias calibration at start-up (the paper's case study "bias calibration").
struct MkfBiasCalibration {
  bool enabled{true};
  TimeNs window_ns{1'000'000'000};     ///< standstill time averaged for the biases
  double standstill_omega_rad_s{0.5};  ///< every wheel slower than this: standing still
  std::uint32_t moving_steps{10};      ///< a wheel faster than that for this many steps: moved off
  double max_gyro_rad_s{0.2};          ///< a gyro reading above this (raw) is not standstill
  double max_accel_m_s2{2.5};          ///< an accelerometer reading above this (raw) is not standstill
  std::uint32_t min_samples{50};       ///< per IMU; fewer when the car moves off: that IMU stays uncalibrated
};

/// The lateral tyre model of MkfModel::kSingleTrack: per wheel,
///   Fy = mu_scale D(Fz) Fz sin(C atan(B a - E (B a - atan(B a)))),  D(Fz) = D (1 + load_sensitivity (Fz - Fz0) / Fz0),
/// at the wheel's slip angle a (positive a: positive force), reduced by the friction circle for the
/// wheel's longitudinal force T / R. Parameters of the car's tyres on its usual surface; identify them
/// from a team's own logs with tools/tyre_fit (which writes the [tyre] table of the car file).
struct MkfTyreConfig {
  double mf_b{12.56};               ///< stiffness factor B (per rad)
  double mf_c{1.38};                ///< shape factor C
  double mf_d{1.60};                ///< peak friction coefficient D at the nominal load
  double mf_e{-0.58};               ///< curvature factor E
  double nominal_load_n{500.0};     ///< Fz0 of the load sensitivity (N)
  double load_sensitivity{-0.25};   ///< dD/D per dFz/Fz0
  double yaw_inertia_kg_m2{110.0};  ///< I_z, for the yaw-moment balance
  /// The SR map of the single-track model (SlipMapConfig's mf_b, mf_c, mf_d, which the paper's filter
  /// keeps as it was tuned): the longitudinal Magic Formula of the same tyres.
  double long_mf_b{12.0};
  double long_mf_c{1.65};
  double long_mf_d{1.5};
  /// Model error of the lateral-force balance m ay = sum Fy, 1 sigma: force_n + force_rel * |sum Fy| (N),
  /// divided by (1 - u^2) with u the friction utilisation |a| / (mu g) clamped to util_max: near the
  /// grip limit the tyre curve is flat and its peak uncertain (surface), so the forces say little about
  /// the slip angles.
  double force_n{60.0};
  double force_rel{0.4};
  double util_max{0.97};
  /// Model error of the yaw-moment balance I_z rdot = sum (p x F), 1 sigma (N m), plus the same
  /// relative and utilisation terms.
  double moment_nm{60.0};
  /// Weak prior vy ~ N(0, vy_prior_m_s^2) per second (applied as a pseudo-measurement of variance
  /// vy_prior_m_s^2 / dt): bounds vy where the tyres carry no information (standstill, saturation).
  double vy_prior_m_s{0.5};
  /// Below this speed (m/s) slip angles are undefined: the force updates are skipped.
  double min_speed_m_s{3.0};
  /// Surface grip g relative to the car file's tyres, a state of the filter (its last, kGrip): both tyre
  /// maps (the SR map and the lateral Magic Formula) use D g and B sqrt(g), so that the slip stiffness
  /// scales with g^1.5. g starts at grip_init (1 std 0.3), walks at grip_walk per sqrt(s) and stays in
  /// [grip_min, grip_max]. The wheel update measures it: a wheel's speed against the state's vx tells its
  /// slip, which the SR map at g must explain, and the IMUs' integrated accelerations keep vx from taking
  /// all of a slip the map did not expect. The tyre balance uses it but does not estimate it (a consider
  /// update: its model error near the limit is large and slow). Chosen on the tuning drives:
  /// tools/eval/README.md, "The grip as a state".
  double grip_init{1.0};
  double grip_min{0.3};
  double grip_max{1.3};
  double grip_walk{0.05};
};

/// When a state is sent as valid: the sensors it depends on are alive, and its standard deviation is
/// below the bound (same order as the state: vx, vy, r, ax, ay).
struct MkfValidity {
  std::array<double, 5> max_std{{0.5, 0.5, 0.05, 1.0, 1.0}};
  /// Outage handling: while no wheel speed is healthy, vx stays within the last healthy wheel-based vx
  /// plus/minus max_accel_m_s2 times the outage time (and is clamped to it).
  double max_accel_m_s2{20.0};
  /// MkfModel::kSingleTrack: initial standard deviation of vx and vy (m/s). The filter may start (or start
  /// over after a gap in the log) on a moving car: the first wheel update sets vx, and no state is sent as
  /// valid before its uncertainty has come down.
  double init_vel_m_s{30.0};
};

struct MkfConfig {
  MkfMode mode{MkfMode::kBaseline};
  MkfModel model{MkfModel::kSingleTrack};
  MkfTyreConfig tyre{};
  MkfValidity validity{};
  MkfProcessNoise process{};
  /// IMU1 (the finer one) and IMU2 (coarser, +-15 g class); includes vibration and unmodelled roll/pitch.
  std::array<MkfImuNoise, kNumImus> imu{{{0.15, 0.004}, {0.25, 0.008}}};
  /// MkfModel::kSingleTrack: the IMU noises above are floors, not fixed values. Each IMU channel (yaw
  /// rate, ax, ay) estimates its noise variance from the differences of consecutive samples (half their
  /// exponentially weighted mean square, this time constant in s) and its update takes the larger of that
  /// and the configured one: chassis vibration, which grows with the surface and the speed, then widens
  /// the IMU noise and the reported accelerations' std instead of passing through as certain. 0: off (the
  /// configured noises always, as the paper's filter, which never adapts).
  double imu_noise_adapt_s{1.0};
  MkfWheelNoise wheel{};
  /// MkfModel::kSingleTrack: the wheels' relative rolling radii, learnt on near-straight light-torque
  /// driving (wheel_radius.hpp); the paper's filter uses the car file's radii as they are.
  WheelRadiusConfig wheel_radius{};
  /// MkfModel::kSingleTrack, baseline mode: the steering sensor's offset, learnt where the tyres are linear
  /// (steering_offset.hpp); every use of the steering angle subtracts it. The paper's filter and the
  /// reference mode (the training targets' filter, whose velocity sensors measure vy) take the angle as read.
  SteeringOffsetConfig steering_offset{};
  SlipMapConfig slip{};
  std::array<double, kNumVelocitySources> velocity_sensor_m_s{{0.05, 0.10}};  ///< optical, GNSS noise (m/s)
  MkfStaleness staleness{};
  MkfBiasCalibration bias{};

  /// Chi-square gates on the NIS (probability 0.999); <= 0 disables gating.
  double gate_1dof{10.828};
  double gate_2dof{13.816};
  /// After this many consecutive gated wheel updates, the next one is applied ungated (re-acquisition:
  /// in the baseline the wheels are the only velocity information). 0: never.
  std::uint32_t wheel_reacquire_after{50};
  /// The same for the optical and GNSS velocity updates in reference mode.
  std::uint32_t velocity_reacquire_after{20};
  /// An IMU whose fresh samples repeat the identical (ax, ay, r) this many times in a row is frozen.
  std::uint32_t imu_freeze_repeats{4};
  /// MkfModel::kSingleTrack, baseline mode: a steering sensor whose fresh samples repeat the identical angle
  /// while the angle the yaw rate asks for ((lf + lr) r / vx + K ay + the learnt offset, steering_offset.hpp,
  /// taken above the offset's least speed and below steering_freeze_max_ay_m_s2) spans more than this (rad)
  /// is frozen: a held wheel repeats its reading too (an encoder without noise on a straight), but the car
  /// then goes where it points. 0: off. Frozen, the angle is not used and vy is not valid until the reading
  /// changes. The repeats and the span start over at a new angle and after a stale spell.
  double steering_freeze_span_rad{0.02};
  /// ... the lateral acceleration up to which that angle is taken (m/s^2): the tyres near enough linear. The
  /// offset's own bound (3) is left within 0.1 s when a corner starts off a straight, which made a freeze on
  /// the straight wait for the corner's exit.
  double steering_freeze_max_ay_m_s2{6.0};
  /// ... and only after at least this many repeats (0.1 s at 200 Hz).
  std::uint32_t steering_freeze_min_repeats{20};
  /// Time constant of the yaw-acceleration estimate (the yaw-rate state differenced and low-passed),
  /// used for the IMU lever-arm correction and the delay compensation below (s).
  double yaw_acc_filter_s{0.02};
  /// Each IMU's latency from sampling to its frame's receive stamp (s): its datasheet's output delay (the
  /// frame's own time on a 1 Mbit/s bus, about 0.1 ms, may be added).
  std::array<double, kNumImus> imu_latency_s{{0.0, 0.0}};
  /// MkfModel::kSingleTrack: an IMU sample measured the car its held age plus its latency before the
  /// grid instant it enters (at 200 Hz and unsynchronised, 3-5 ms), so the yaw-rate state lags the car by
  /// that much. The filter keeps the state's delay (each yaw update moves it towards its sample's delay
  /// by its gain; each prediction adds its dt) and sends the yaw rate moved forward by it with the
  /// yaw-acceleration estimate (false: the state as it is, as the paper's filter). The state itself and
  /// the accelerations are not moved: the state propagates vy with the accelerations, which lag as much,
  /// and a jerk estimate from their differences is noisier than their lag (tools/eval/README.md).
  bool imu_delay_compensation{true};

  /// Initial state standard deviations.
  double init_vel_m_s{0.5};
  double init_yaw_rate_rad_s{0.1};
  double init_accel_m_s2{1.0};
  /// Bounds of the covariance diagonal (variances); a variance outside is clamped.
  double min_variance{1e-10};
  std::array<double, 5> max_variance{{400.0, 400.0, 25.0, 400.0, 400.0}};
  /// Largest propagation step (s); a longer gap between steps is propagated over this and counted.
  double max_dt_s{0.05};
};

}  // namespace velest::estimation
