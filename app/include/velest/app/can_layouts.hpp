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

#include <string>
#include <vector>

#include "velest/app/app_config.hpp"
#include "velest/drivers/can_layout.hpp"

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

}  // namespace velest::app
