#include "core/log.h"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include <memory>

#include "core/errors.h"

namespace trnsim {
namespace {
// spdlog sinks are shared_ptr by spdlog's own design.
std::shared_ptr<spdlog::sinks::sink> g_file_sink;
std::shared_ptr<spdlog::sinks::sink> g_console_sink;

void Rebuild() {
  std::vector<spdlog::sink_ptr> sinks;
  sinks.push_back(g_console_sink);
  if (g_file_sink) sinks.push_back(g_file_sink);
  auto logger = std::make_shared<spdlog::logger>("trnsim", sinks.begin(), sinks.end());
  logger->set_level(spdlog::level::trace);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}
}  // namespace

void InitLogging(std::string_view level, const std::filesystem::path& log_file) {
  const auto lvl = spdlog::level::from_str(std::string(level));
  if (lvl == spdlog::level::off && level != "off") {
    throw ConfigError(
        "", 0, "log-level",
        "unknown level '" + std::string(level) + "' (trace, debug, info, warn, error, off)");
  }
  g_console_sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  g_console_sink->set_level(lvl);
  g_console_sink->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  g_file_sink.reset();
  Rebuild();
  if (!log_file.empty()) SetLogFile(log_file);
}

void SetLogFile(const std::filesystem::path& log_file) {
  if (!g_console_sink) InitLogging("info");
  g_file_sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(log_file.string(), true);
  g_file_sink->set_level(spdlog::level::debug);
  g_file_sink->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%l] %v");
  Rebuild();
}

void CloseLogFile() {
  if (!g_file_sink) return;
  g_file_sink->flush();
  g_file_sink.reset();
  Rebuild();
}

}  // namespace trnsim
