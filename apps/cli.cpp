#include "apps/cli.h"

#include <CLI/CLI.hpp>

namespace trnsim::apps {

CliOption* CliOption::required() {
  option_->required();
  return this;
}

CliOption* CliOption::capture_default_str() {
  option_->capture_default_str();
  return this;
}

CliOption* CliOption::check_existing_file() {
  option_->check(CLI::ExistingFile);
  return this;
}

CliOption* CliOption::check_member(const std::vector<std::string>& choices) {
  option_->check(CLI::IsMember(choices));
  return this;
}

CliCommand::~CliCommand() = default;

CliCommand* CliCommand::add_subcommand(const std::string& name, const std::string& description) {
  subcommands_.push_back(std::make_unique<CliCommand>(app_->add_subcommand(name, description)));
  return subcommands_.back().get();
}

namespace {
template <typename T>
CLI::Option* AddOption(CLI::App* app, const std::string& name, T& value,
                       const std::string& description) {
  return app->add_option(name, value, description);
}
}  // namespace

CliOption* CliCommand::add_option(const std::string& name, std::string& value,
                                  const std::string& description) {
  options_.push_back(std::make_unique<CliOption>(AddOption(app_, name, value, description)));
  return options_.back().get();
}
CliOption* CliCommand::add_option(const std::string& name, double& value,
                                  const std::string& description) {
  options_.push_back(std::make_unique<CliOption>(AddOption(app_, name, value, description)));
  return options_.back().get();
}
CliOption* CliCommand::add_option(const std::string& name, std::optional<double>& value,
                                  const std::string& description) {
  options_.push_back(std::make_unique<CliOption>(AddOption(app_, name, value, description)));
  return options_.back().get();
}
CliOption* CliCommand::add_option(const std::string& name, int& value,
                                  const std::string& description) {
  options_.push_back(std::make_unique<CliOption>(AddOption(app_, name, value, description)));
  return options_.back().get();
}
CliOption* CliCommand::add_option(const std::string& name, uint64_t& value,
                                  const std::string& description) {
  options_.push_back(std::make_unique<CliOption>(AddOption(app_, name, value, description)));
  return options_.back().get();
}

CliOption* CliCommand::add_option(const std::string& name, std::vector<std::string>& value,
                                  const std::string& description) {
  options_.push_back(std::make_unique<CliOption>(AddOption(app_, name, value, description)));
  return options_.back().get();
}

CliOption* CliCommand::add_flag(const std::string& name, bool& value,
                                const std::string& description) {
  options_.push_back(std::make_unique<CliOption>(app_->add_flag(name, value, description)));
  return options_.back().get();
}

void CliCommand::callback(std::function<void()> fn) { app_->callback(std::move(fn)); }

void CliCommand::require_subcommand(int count) { app_->require_subcommand(count); }

void CliCommand::require_subcommand(int min, int max) {
  app_->require_subcommand(static_cast<std::size_t>(min), static_cast<std::size_t>(max));
}

bool CliCommand::parsed() const { return app_->parsed(); }

void CliCommand::group(const std::string& name) { app_->group(name); }

void CliCommand::footer(const std::string& text) { app_->footer(text); }

}  // namespace trnsim::apps
