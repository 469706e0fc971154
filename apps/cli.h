#pragma once
// A narrow facade over CLI11 for the subcommands: they register their options
// through CliCommand, whose methods keep CLI11's names, so that CLI11's heavy
// header is compiled in apps/cli.cpp and apps/main.cpp only, not in every
// command. Options bind to the caller's variables, which must outlive parsing.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace trnsim::apps {

class CliOption {
 public:
  explicit CliOption(CLI::Option* option) : option_(option) {}
  CliOption* required();
  /// Shows the variable's value at registration as the default in --help.
  CliOption* capture_default_str();
  /// The value must name an existing file.
  CliOption* check_existing_file();
  /// The value must be one of `choices`.
  CliOption* check_member(const std::vector<std::string>& choices);

 private:
  CLI::Option* option_;
};

class CliCommand {
 public:
  explicit CliCommand(CLI::App* app) : app_(app) {}
  CliCommand(const CliCommand&) = delete;
  CliCommand& operator=(const CliCommand&) = delete;
  ~CliCommand();

  CliCommand* add_subcommand(const std::string& name, const std::string& description);
  CliOption* add_option(const std::string& name, std::string& value,
                        const std::string& description = "");
  CliOption* add_option(const std::string& name, double& value,
                        const std::string& description = "");
  CliOption* add_option(const std::string& name, std::optional<double>& value,
                        const std::string& description = "");
  CliOption* add_option(const std::string& name, int& value, const std::string& description = "");
  CliOption* add_option(const std::string& name, uint64_t& value,
                        const std::string& description = "");
  CliOption* add_option(const std::string& name, std::vector<std::string>& value,
                        const std::string& description = "");
  CliOption* add_flag(const std::string& name, bool& value, const std::string& description = "");
  void callback(std::function<void()> fn);
  void require_subcommand(int count);
  void require_subcommand(int min, int max);
  /// Whether this (sub)command was given on the command line.
  bool parsed() const;
  /// The help group; "" hides the command from --help.
  void group(const std::string& name);
  void footer(const std::string& text);

 private:
  CLI::App* app_;
  std::vector<std::unique_ptr<CliCommand>> subcommands_;
  std::vector<std::unique_ptr<CliOption>> options_;
};

}  // namespace trnsim::apps
