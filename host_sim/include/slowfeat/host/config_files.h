// Configuration files (the JSON text of sim/config.h's configs_to_json) read and written:
// atomic writes, errors that name the path.
#pragma once

#include <string>
#include <vector>

#include "slowfeat/sim/config.h"

namespace sf {
namespace host {

void save_configs(const std::string& path, sim::Task task, const std::vector<sim::Config>& configs);
// Parses and validates; `task` (optional) receives the file's task.
std::vector<sim::Config> load_configs(const std::string& path, sim::Task* task);

}  // namespace host
}  // namespace sf
