#include "slowfeat/host/config_files.h"

#include "slowfeat/host/files.h"

namespace sf {
namespace host {

void save_configs(const std::string& path, sim::Task task, const std::vector<sim::Config>& configs) {
  write_text_atomic(path, sim::configs_to_json(task, configs));
}

std::vector<sim::Config> load_configs(const std::string& path, sim::Task* task) {
  const std::vector<uint8_t> bytes = read_file(path);
  return sim::configs_from_json(std::string(bytes.begin(), bytes.end()), path, task);
}

}  // namespace host
}  // namespace sf
