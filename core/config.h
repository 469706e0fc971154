#pragma once
// YAML configuration, read into plain structs with in-class defaults.
//
// A ConfigNode is a view of one YAML mapping (or value) that remembers its
// file, its dotted key path and which keys were read. A struct's loader reads
// the keys it knows and then calls Finish(), which throws a ConfigError for any
// key it did not read, naming the file, the line and the key, so that a typo
// never passes silently. Every read checks the type; range checks name the key.
//
//   ConfigNode root = ConfigNode::LoadFile("scenario.yaml");
//   ConfigNode alt = root.Child("altimeter");
//   alt.Read("rate_hz", &cfg.rate_hz);              // optional: keeps the default
//   alt.ReadRequired("bias_sigma_m", &cfg.bias_sigma_m);
//   alt.CheckRange("rate_hz", cfg.rate_hz, 0.0, 1000.0, /*lo_open=*/true);
//   alt.Finish();
//
// yaml-cpp stays inside core: this header exposes only std and Eigen types.

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace trnsim {

class ConfigNode {
 public:
  /// Parses a YAML file; throws ConfigError (missing file, syntax error with line).
  static ConfigNode LoadFile(const std::filesystem::path& path);
  /// Parses YAML text; `source_name` stands for the file in messages, and
  /// relative paths resolve against `base_dir`.
  static ConfigNode LoadString(const std::string& text, const std::string& source_name,
                               const std::filesystem::path& base_dir = {});

  ConfigNode(const ConfigNode&);
  ConfigNode& operator=(const ConfigNode&);
  ConfigNode(ConfigNode&&) noexcept;
  ConfigNode& operator=(ConfigNode&&) noexcept;
  ~ConfigNode();

  bool Has(std::string_view key) const;
  bool IsMap() const;
  bool IsSequence() const;
  bool IsNull() const;

  // Optional reads: leave *out unchanged when the key is absent; throw
  // ConfigError when present with the wrong type.
  void Read(std::string_view key, double* out) const;
  void Read(std::string_view key, int* out) const;
  void Read(std::string_view key, int64_t* out) const;
  void Read(std::string_view key, uint64_t* out) const;
  void Read(std::string_view key, bool* out) const;
  void Read(std::string_view key, std::string* out) const;
  void Read(std::string_view key, std::vector<double>* out) const;
  void Read(std::string_view key, std::vector<std::string>* out) const;
  void Read(std::string_view key, Eigen::Vector3d* out) const;
  void Read(std::string_view key, Eigen::Vector2d* out) const;
  /// Reads a "*_deg" key and stores radians.
  void ReadDegrees(std::string_view key, double* out_rad) const;

  /// Required reads: throw ConfigError "missing required key" when absent.
  template <typename T>
  void ReadRequired(std::string_view key, T* out) const {
    Require(key);
    Read(key, out);
  }
  void ReadDegreesRequired(std::string_view key, double* out_rad) const {
    Require(key);
    ReadDegrees(key, out_rad);
  }

  /// A path value resolved against the folder of the file it came from.
  void ReadPath(std::string_view key, std::filesystem::path* out) const;

  /// Throws when the key is absent.
  void Require(std::string_view key) const;

  /// A child mapping. When absent, returns an empty node (reads keep defaults).
  ConfigNode Child(std::string_view key) const;
  /// Elements of a sequence-valued key (empty when absent).
  std::vector<ConfigNode> Sequence(std::string_view key) const;
  /// Keys of this mapping in file order.
  std::vector<std::string> Keys() const;
  /// Marks a key as read without reading it (for keys handled elsewhere).
  void MarkUsed(std::string_view key) const;

  /// Throws ConfigError for the first key of this mapping that was never read.
  void Finish() const;

  /// Range check: lo <= value <= hi (open ends when the flags say so).
  void CheckRange(std::string_view key, double value, double lo, double hi, bool lo_open = false,
                  bool hi_open = false) const;
  void CheckPositive(std::string_view key, double value) const {
    CheckRange(key, value, 0.0, 1e300, true, false);
  }
  /// Throws a ConfigError for `key` (its line when present, else this node's).
  [[noreturn]] void Fail(std::string_view key, const std::string& message) const;

  const std::string& file() const;
  const std::filesystem::path& base_dir() const;
  /// Dotted path of this node ("" at the root).
  const std::string& path() const;
  /// 1-based line of this node (0 when unknown).
  int line() const;
  /// The YAML text of this node (for writing resolved configs).
  std::string Dump() const;
  /// Dump() with every string value that names an existing file relative to
  /// this node's folder replaced by its absolute path, so that the text reads
  /// the same files from any folder (config.resolved.yaml).
  std::string DumpResolvingFilePaths() const;

  /// A deep copy of this node's tree with no keys marked read (edits of the
  /// copy leave this node unchanged).
  ConfigNode DeepCopy() const;
  /// True when `key` holds a mapping (false when absent or of another type).
  bool HasMap(std::string_view key) const;
  /// The scalar text at a dotted path ("vehicle.mass_kg",
  /// "terrain.layers.0.procedural.seed": integer components index lists), or
  /// false when the path does not lead to a scalar.
  bool FindScalar(std::string_view dotted_path, std::string* out) const;
  /// Sets the scalar at a dotted path. Every component but the last must
  /// exist; the last may be new in an existing mapping (the loader then
  /// decides whether it knows it). A component that holds the path of a YAML
  /// file ("vehicle: ../vehicles/lsam.yaml") with more components after it is
  /// replaced by that file's mapping, so that keys inside it can be set (the
  /// loaders accept the mapping inline). Throws ConfigError naming `error_key`
  /// when the path does not exist. Returns the previous value ("" when new).
  std::string SetScalar(std::string_view dotted_path, const std::string& text,
                        std::string_view error_key);

 private:
  struct Impl;
  explicit ConfigNode(std::unique_ptr<Impl> impl);
  std::string KeyPath(std::string_view key) const;
  int KeyLine(std::string_view key) const;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trnsim
