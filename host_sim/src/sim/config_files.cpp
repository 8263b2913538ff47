#include "slowfeat/sim/config_files.h"

#include "slowfeat/host/files.h"

namespace sf {
namespace sim {

void save_configs(const std::string& path, Task task, const std::vector<Config>& configs) {
  host::write_text_atomic(path, configs_to_json(task, configs));
}

std::vector<Config> load_configs(const std::string& path, Task* task) {
  const std::vector<uint8_t> bytes = host::read_file(path);
  return configs_from_json(std::string(bytes.begin(), bytes.end()), path, task);
}

}  // namespace sim
}  // namespace sf
