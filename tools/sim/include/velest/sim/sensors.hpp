#pragma once
/// @file
/// The sensors as the car sees them, and the internal sensor event stream.
///
/// Every stream samples the true state at its own clock's instants (nominal
/// period, a per-drive frequency error in ppm, sampling jitter), adds its
/// errors (white noise, turn-on bias, bias random walk, temperature drift,
/// scale error, misalignment, surface vibration, quantisation, range), and its
/// frame reaches the receiver after a processing latency and the bus: frames are
/// serialised on one 1 Mbit/s bus and stamped by the receiver with a small jitter.
/// Faults (freeze, dropout, frame loss, checksum bursts) are applied per stream.
///
/// A SensorEvent is one frame's content in physical units, exactly what the CAN
/// adapter (can_log.hpp) encodes through the drivers' codecs.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "velest/sim/car.hpp"
#include "velest/sim/rng.hpp"
#include "velest/sim/surface.hpp"

namespace velest::sim {

enum class Stream : std::uint8_t {
  kImu1 = 0,
  kImu2,
  kInverterFL,
  kInverterFR,
  kInverterRL,
  kInverterRR,
  kSteering,
  kOptical,
  kGnss,
};
inline constexpr std::size_t kStreams = 9;
inline constexpr std::array<std::string_view, kStreams> kStreamNames{
    "imu1", "imu2", "inverter_fl", "inverter_fr", "inverter_rl", "inverter_rr", "steering", "optical", "gnss"};
constexpr std::string_view stream_name(Stream s) { return kStreamNames.at(static_cast<std::size_t>(s)); }

/// One frame's content. value[] by stream:
///   IMU1/IMU2: ax [m/s^2], ay [m/s^2], yaw rate [rad/s] (specific force at the mounting point)
///   inverters: motor speed [rpm], motor torque [Nm] (motor shaft)
///   steering:  mean front road-wheel angle [rad]
///   optical:   vx [m/s], vy [m/s] at the mounting point, quality [%]
///   GNSS:      vx [m/s], vy [m/s] (vehicle frame, at the antenna), speed std [m/s], fix type, satellites
struct SensorEvent {
  double t_rx_s = 0.0;      ///< receiver time stamp, seconds since the drive's t0
  double t_sample_s = 0.0;  ///< true sampling instant
  Stream stream = Stream::kImu1;
  bool bad_checksum = false;  ///< fault injection: the CAN writer corrupts the CRC
  std::uint32_t seq = 0;      ///< per-stream frame number (the alive counter is seq mod 16)
  std::array<double, 5> value{};
};

/// The true state the sensors sample (interpolated between simulation steps).
struct TruthSnapshot {
  double t_s = 0.0;
  double vx = 0.0, vy = 0.0, r = 0.0, r_dot = 0.0, ax = 0.0, ay = 0.0;
  double psi = 0.0;
  double steer = 0.0;
  std::array<double, kWheels> omega{};
  std::array<double, kWheels> motor_torque{};
};
TruthSnapshot lerp(const TruthSnapshot& a, const TruthSnapshot& b, double t_s);

struct ImuSpec {
  double rate_hz;
  double accel_noise_m_s2;  ///< white noise per sample, 1 sigma
  double gyro_noise_rad_s;
  double accel_bias_m_s2;  ///< turn-on bias, 1 sigma
  double gyro_bias_rad_s;
  double accel_bias_walk;        ///< bias random walk [m/s^2 /sqrt(s)]
  double gyro_bias_walk;         ///< [rad/s /sqrt(s)]
  double accel_temp_m_s2_per_C;  ///< temperature coefficient of the bias, 1 sigma [per degC from 25 C]
  double gyro_temp_rad_s_per_C;
  double scale_error;       ///< scale factor error, 1 sigma [-]
  double misalignment_rad;  ///< yaw misalignment of the mounting, 1 sigma
  double accel_lsb_m_s2;    ///< sensor's own resolution
  double gyro_lsb_rad_s;
  double accel_range_m_s2;
  double gyro_range_rad_s;
  double latency_s;            ///< sampling to frame ready
  double mount_yaw_rad = 0.0;  ///< a known mounting yaw error on top of the random one (a varied car, variation.hpp)
};

struct ClockSpec {
  double ppm_sigma;  ///< oscillator frequency error, 1 sigma [ppm]
  double jitter_s;   ///< sampling instant jitter, 1 sigma [s]
};

/// Sensor parameters [calib: datasheet classes named per entry].
struct SensorSpecs {
  ImuSpec imu1;  ///< tactical-grade MEMS IMU (Xsens MTi-class), 200 Hz
  ImuSpec imu2;  ///< automotive ECU-grade IMU (+-15 g class), 125 Hz
  double inverter_rate_hz;
  double encoder_speed_noise_rpm;  ///< speed estimation noise of the resolver, 1 sigma
  double torque_noise_Nm;          ///< current-derived torque noise, 1 sigma
  double torque_scale_error;       ///< 1 sigma [-]
  double torque_offset_Nm;         ///< 1 sigma
  double torque_lag_s;             ///< current measurement / filter lag
  double inverter_latency_s;
  double steering_rate_hz;
  double steering_noise_rad;
  double steering_offset_rad;  ///< calibration offset, 1 sigma
  double steering_lsb_rad;
  double steering_latency_s;
  double optical_rate_hz;
  double optical_noise_m_s;
  double optical_scale_noise;  ///< per-sample relative noise
  double optical_latency_s;
  double gnss_rate_hz;
  double gnss_noise_m_s;
  double gnss_latency_s;  ///< receiver latency (velocity solution age)
  ClockSpec clock;
  double bus_frame_s;                     ///< one 8-byte frame on a 1 Mbit/s bus (with stuffing)
  double rx_jitter_s;                     ///< receiver time-stamping jitter, 1 sigma
  double steering_offset_mean_rad = 0.0;  ///< a known offset on top of the random one (a varied car)
};

inline constexpr SensorSpecs kDefaultSensors{
    .imu1 = {.rate_hz = 200.0,
             .accel_noise_m_s2 = 0.012,
             .gyro_noise_rad_s = 0.0015,
             .accel_bias_m_s2 = 0.05,
             .gyro_bias_rad_s = 0.003,
             .accel_bias_walk = 0.0004,
             .gyro_bias_walk = 0.00005,
             .accel_temp_m_s2_per_C = 0.0015,
             .gyro_temp_rad_s_per_C = 0.00008,
             .scale_error = 0.003,
             .misalignment_rad = 0.005,
             .accel_lsb_m_s2 = 0.001,
             .gyro_lsb_rad_s = 0.0001,
             .accel_range_m_s2 = 58.0,
             .gyro_range_rad_s = 5.0,
             .latency_s = 0.0008},
    .imu2 = {.rate_hz = 125.0,
             .accel_noise_m_s2 = 0.04,
             .gyro_noise_rad_s = 0.004,
             .accel_bias_m_s2 = 0.15,
             .gyro_bias_rad_s = 0.008,
             .accel_bias_walk = 0.0015,
             .gyro_bias_walk = 0.0002,
             .accel_temp_m_s2_per_C = 0.004,
             .gyro_temp_rad_s_per_C = 0.0003,
             .scale_error = 0.01,
             .misalignment_rad = 0.01,
             .accel_lsb_m_s2 = 0.0048,
             .gyro_lsb_rad_s = 0.0005,
             .accel_range_m_s2 = 147.0,
             .gyro_range_rad_s = 8.7,
             .latency_s = 0.0015},
    .inverter_rate_hz = 100.0,
    .encoder_speed_noise_rpm = 2.0,
    .torque_noise_Nm = 0.15,
    .torque_scale_error = 0.02,
    .torque_offset_Nm = 0.1,
    .torque_lag_s = 0.004,
    .inverter_latency_s = 0.0005,
    .steering_rate_hz = 200.0,
    .steering_noise_rad = 0.0004,
    .steering_offset_rad = 0.003,
    .steering_lsb_rad = 0.0001,
    .steering_latency_s = 0.0003,
    .optical_rate_hz = 100.0,
    .optical_noise_m_s = 0.02,
    .optical_scale_noise = 0.002,
    .optical_latency_s = 0.002,
    .gnss_rate_hz = 20.0,
    .gnss_noise_m_s = 0.03,
    .gnss_latency_s = 0.06,
    .clock = {.ppm_sigma = 30.0, .jitter_s = 20e-6},
    .bus_frame_s = 130e-6,
    .rx_jitter_s = 15e-6,
};

/// Fault injection.
enum class FaultKind : std::uint8_t {
  kFreeze,         ///< frames keep coming, values stuck at the last sample before t_start (the paper's IMU2)
  kDropout,        ///< no frames of the stream in [t_start, t_end)
  kFrameLoss,      ///< each frame lost with `probability`
  kChecksumBurst,  ///< frames with a corrupted CRC, each with `probability`
};
struct Fault {
  FaultKind kind = FaultKind::kFreeze;
  int stream = -1;  ///< a Stream, or -1 for every stream
  double t_start_s = 0.0;
  double t_end_s = 1e9;
  double probability = 1.0;
};
std::string_view fault_name(FaultKind k);
/// "freeze:imu2@149.0-end", "dropout:inverter_rl@20.0-21.5", "frame_loss:all@0.0-end(p=0.002)"...
std::string fault_label(const Fault& f);

/// All sensor streams of one drive.
class SensorSuite {
 public:
  SensorSuite(const CarParams& car, const SensorSpecs& specs, const Surface& surface, double ambient_C,
              std::uint64_t seed, std::vector<Fault> faults);

  /// Emits the events whose sampling instants fall in (a.t_s, b.t_s], the truth
  /// linearly interpolated between the two snapshots.
  void sample(const TruthSnapshot& a, const TruthSnapshot& b, std::vector<SensorEvent>& out);

  /// Serialises the frames on one bus with CAN arbitration (lowest ID first among the frames
  /// ready when the bus frees) and stamps the receiver time (call once at the end).
  void finish(std::vector<SensorEvent>& events);

  /// Sensor (electronics) temperature at time t [degC].
  [[nodiscard]] double sensor_temp_C(double t_s) const;
  [[nodiscard]] const std::vector<Fault>& faults() const { return faults_; }
  /// The IMU's current total bias (turn-on + random walk + temperature): ax, ay, gyro.
  [[nodiscard]] std::array<double, 3> imu_bias(int imu, double t_s) const;
  /// The steering sensor's calibration offset: its reading less the road-wheel angle, noise aside [rad].
  [[nodiscard]] double steering_offset_rad() const { return steer_offset_; }

 private:
  struct ImuState {
    ImuSpec spec;
    Point2 pos;
    std::array<double, 3> bias0{};
    std::array<double, 3> walk{};
    std::array<double, 3> temp_coeff{};
    std::array<double, 3> scale{};
    double misalign = 0.0;
  };
  struct Clock {
    double period_s = 0.0;
    double next_s = 0.0;
    std::uint64_t k = 0;
    double phase_s = 0.0;
  };
  void emit(Stream st, const TruthSnapshot& x, double t_sample, std::vector<SensorEvent>& out);
  void imu_values(ImuState& imu, Rng& rng, const TruthSnapshot& x, double dt, std::array<double, 5>& v);

  CarParams car_;
  SensorSpecs spec_;
  Surface surface_;
  double ambient_C_;
  std::vector<Fault> faults_;
  std::array<Rng, kStreams> rng_;
  std::array<Clock, kStreams> clock_{};
  std::array<double, kStreams> latency_s_{};
  std::array<std::uint32_t, kStreams> seq_{};
  std::array<ImuState, 2> imu_{};
  std::array<double, kWheels> torque_scale_{}, torque_offset_{}, torque_lagged_{};
  double steer_offset_ = 0.0;
  double last_t_ = 0.0;
  std::array<std::array<double, 5>, kStreams> frozen_{};
  std::array<bool, kStreams> frozen_valid_{};
  Rng fault_rng_;
};

}  // namespace velest::sim
