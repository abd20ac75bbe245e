#pragma once
/// @file
/// Which CAN frames velest reads and which it sends. By default both come
/// from velest's own database (drivers/velest.dbc, compiled in). With
/// `[can] dbc = ...` (and optionally `mapping = ...`) in the configuration,
/// the sensors are decoded with the car's own DBC through the drivers'
/// run-time loader; velest's output frames then come from that DBC when it
/// defines all of them (VelestStruct attributes or mapping lines), else from
/// velest.dbc. Either way an input frame whose identifier collides with an
/// output frame is refused at start-up, naming both.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "velest/app/app_config.hpp"
#include "velest/drivers/can_layout.hpp"

namespace velest::drivers {
class CandumpReader;
}  // namespace velest::drivers

namespace velest::app {

struct CanLayouts {
  drivers::CanLayout input;   ///< frames velest decodes (sensors, reference sensors)
  drivers::CanLayout output;  ///< frames velest sends (estimate, diagnostics)
  std::string source;         ///< one line for start-up messages: which databases
};

/// Both layouts from drivers/velest.dbc.
[[nodiscard]] const CanLayouts& builtin_can_layouts() noexcept;

/// Loads the layouts `can` names ([can].dbc, [can].mapping; empty dbc: the
/// built-in ones). Returns the errors, one line each naming the key, the file
/// and the line; `out` is complete only when there are none. Start-up only.
[[nodiscard]] std::vector<std::string> load_can_layouts(const CanConfig& can, const std::string& config_path,
                                                        CanLayouts& out);

/// A candump log against the layout that will decode it (start-up, off the cyclic path). A log
/// recorded in another layout decodes without an error (the CRCs and counters pass) into wrong
/// values; its inverter frames show it: consecutive frames of one inverter (at most
/// kLayoutCheckMaxGapNs apart) whose decoded motor speed changes faster than any motor can
/// (kLayoutCheckMaxRpmPerS). A velest-can-1.0 log read as velest-can-2.0 has the torque's low bits
/// in the speed's top bits: 487 of the first 711 pairs of test/data/can/velest-can-1.0.head.log
/// jump by 65536 rpm or more; velest's own drives, and that log read with its own DBC, none.
inline constexpr double kLayoutCheckMaxRpmPerS = 1e6;  ///< 176 g at the reference car's tyre (gear 14, r 0.231 m)
inline constexpr std::int64_t kLayoutCheckMaxGapNs = 100'000'000;
inline constexpr std::size_t kLayoutCheckPairs = 2000;     ///< pairs read at the most
inline constexpr std::size_t kLayoutCheckFrames = 200000;  ///< frames read at the most (a log without inverters)

struct LogLayoutCheck {
  std::size_t pairs{0};  ///< consecutive frames of one inverter compared
  std::size_t jumps{0};  ///< of them, a motor speed change no motor makes
  /// Ten jumps or more, and at least one pair in ten: not a glitch, the layout.
  [[nodiscard]] bool mismatch() const noexcept { return jumps >= 10 && jumps * 10 >= pairs; }
};

/// Reads the first inverter frames of the log at `path` (a file; "-", stdin, is not read here: no
/// pairs; velest replay checks stdin through the overload below, and reads the checked bytes again)
/// decoded with `input`. A log that cannot be opened has no pairs (the caller's open says why).
[[nodiscard]] LogLayoutCheck check_log_layout(const std::string& path, const drivers::CanLayout& input);
/// The same on the records `log` gives from where it stands (it reads as many as the check needs).
[[nodiscard]] LogLayoutCheck check_log_layout(drivers::CandumpReader& log, const drivers::CanLayout& input);

/// The error line for a mismatch: the log ("-": stdin), the figures, the layout used (`layouts.source`) and how
/// to read a velest-can-1.0 log (drivers/README.md, "Layout versions").
[[nodiscard]] std::string log_layout_error(const std::string& path, const LogLayoutCheck& c, const CanLayouts& layouts);

}  // namespace velest::app
