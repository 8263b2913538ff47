// nlohmann::json form of Config, for code that embeds configurations in larger JSON
// documents (run directories). config.h offers the same as plain strings and files.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "slowfeat/sim/config.h"

namespace sf {
namespace sim {

nlohmann::json config_to_json_value(const Config& config);
// Validates; errors (std::invalid_argument) name `what` and the field.
Config config_from_json_value(const nlohmann::json& value, const std::string& what);

}  // namespace sim
}  // namespace sf
