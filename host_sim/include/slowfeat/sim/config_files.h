// Configuration files (the JSON text of sim/config.h's configs_to_json) read and written:
// atomic writes, errors that name the path.
#pragma once

#include <string>
#include <vector>

#include "slowfeat/sim/config.h"

namespace sf {
namespace sim {

void save_configs(const std::string& path, Task task, const std::vector<Config>& configs);
// Parses and validates; `task` (optional) receives the file's task.
std::vector<Config> load_configs(const std::string& path, Task* task);

}  // namespace sim
}  // namespace sf
