#include "sim/scheduler.h"

#include "core/errors.h"

namespace trnsim {

void ScheduledModelRegistry::Register(const std::string& type, ScheduledModelFactory factory) {
  factories_[type] = std::move(factory);
}

std::vector<std::string> ScheduledModelRegistry::types() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : factories_) out.push_back(k);
  return out;
}

std::vector<std::unique_ptr<ScheduledModel>> ScheduledModelRegistry::MakeModels(
    const ConfigNode& sensors, const ModelBuildContext& context) const {
  std::vector<std::unique_ptr<ScheduledModel>> models;
  for (const std::string& name : sensors.Keys()) {
    const ConfigNode node = sensors.Child(name);
    std::string type = name;
    node.Read("type", &type);
    auto it = factories_.find(type);
    if (it == factories_.end()) {
      std::string known;
      for (const auto& [k, v] : factories_) known += (known.empty() ? "" : ", ") + k;
      sensors.Fail(name, "unknown sensor type '" + type + "' (known: " + known + ")");
    }
    models.push_back(it->second(name, node, context));
  }
  sensors.Finish();
  return models;
}

}  // namespace trnsim
