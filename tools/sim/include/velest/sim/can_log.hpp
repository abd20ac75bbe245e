#pragma once
/// @file
/// The thin adapter from the simulator's sensor events to CAN: every event is
/// encoded through the drivers' codecs (drivers/velest.dbc is the only source of
/// IDs and scalings) and written with the drivers' candump writer.

#include <cstddef>
#include <string>
#include <vector>

#include "velest/drivers/can_frame.hpp"
#include "velest/sim/sensors.hpp"

namespace velest::sim {

/// The CAN frame of one event: alive counter = seq mod 16; a bad_checksum event
/// gets its CRC byte inverted.
drivers::CanFrame to_can_frame(const SensorEvent& e);

/// Writes the events as a candump -L log, time stamps t0_unix_s + t_rx_s
/// (microseconds), interface `iface`. Returns the number of frames written;
/// throws std::runtime_error if the file cannot be written.
std::size_t write_candump(const std::vector<SensorEvent>& events, double t0_unix_s, const std::string& path,
                          const char* iface = "can0");

}  // namespace velest::sim
