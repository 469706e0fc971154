#include "sim/scheduler.h"

#include <algorithm>
#include <cmath>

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

std::set<FlightPhase> ReadModelPhases(const ConfigNode& cfg, std::vector<std::string> defaults) {
  cfg.Read("phases", &defaults);
  std::set<FlightPhase> phases;
  for (const std::string& p : defaults) {
    try {
      phases.insert(StringToFlightPhase(p));
    } catch (const std::invalid_argument& e) {
      cfg.Fail("phases", e.what());
    }
  }
  return phases;
}

void ReadModelRate(const ConfigNode& cfg, double* rate_hz, double max_hz) {
  if (!cfg.Has("rate_hz")) return;
  cfg.Read("rate_hz", rate_hz);
  cfg.CheckRange("rate_hz", *rate_hz, 0.0, max_hz, true);
}

int64_t NextMultiple(int64_t t_us, int64_t period_us) {
  // Floor division (t_us may be negative), then the next multiple.
  int64_t k = t_us / period_us;
  if (t_us % period_us != 0 && t_us < 0) --k;
  return (k + 1) * period_us;
}

void TickSchedule::Restart(double t_s) {
  // Ticks strictly after t_s: from the microsecond at or below it.
  const auto t_us = static_cast<int64_t>(std::floor(t_s * 1e6));
  next_us_.resize(periods_us_.size());
  for (size_t i = 0; i < periods_us_.size(); ++i) next_us_[i] = NextMultiple(t_us, periods_us_[i]);
}

int64_t TickSchedule::NextTick(const std::vector<bool>& active, int64_t bound) const {
  for (size_t i = 0; i < next_us_.size(); ++i) {
    if (active[i]) bound = std::min(bound, next_us_[i]);
  }
  return bound;
}

std::vector<size_t> TickSchedule::TakeDue(int64_t tick) {
  std::vector<size_t> due;
  for (size_t i = 0; i < next_us_.size(); ++i) {
    if (next_us_[i] != tick) continue;
    next_us_[i] += periods_us_[i];
    due.push_back(i);
  }
  return due;
}

}  // namespace trnsim
