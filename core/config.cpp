#include "core/config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <set>
#include <sstream>

#include "core/errors.h"

namespace trnsim {

struct ConfigNode::Impl {
  YAML::Node node;
  std::string file;
  std::filesystem::path base_dir;
  std::string path;
  // Keys read from this mapping; shared between copies of the same node so that
  // a copy's reads count (shared ownership is the point here).
  std::shared_ptr<std::set<std::string>> used = std::make_shared<std::set<std::string>>();
};

namespace {
int LineOf(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.is_null() ? 0 : m.line + 1;
}

std::string Describe(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "nothing";
}
}  // namespace

ConfigNode::ConfigNode(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ConfigNode::ConfigNode(const ConfigNode& o) : impl_(std::make_unique<Impl>(*o.impl_)) {}
ConfigNode& ConfigNode::operator=(const ConfigNode& o) {
  impl_ = std::make_unique<Impl>(*o.impl_);
  return *this;
}
ConfigNode::ConfigNode(ConfigNode&&) noexcept = default;
ConfigNode& ConfigNode::operator=(ConfigNode&&) noexcept = default;
ConfigNode::~ConfigNode() = default;

ConfigNode ConfigNode::LoadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path.string(), 0, "", "cannot open file (does it exist?)");
  std::stringstream ss;
  ss << in.rdbuf();
  std::filesystem::path base = path.has_parent_path() ? path.parent_path() : ".";
  return LoadString(ss.str(), path.string(), base);
}

ConfigNode ConfigNode::LoadString(const std::string& text, const std::string& source_name,
                                  const std::filesystem::path& base_dir) {
  auto impl = std::make_unique<Impl>();
  try {
    impl->node = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source_name, e.mark.is_null() ? 0 : e.mark.line + 1, "",
                      "YAML syntax error: " + e.msg);
  }
  if (!impl->node.IsMap() && !impl->node.IsNull()) {
    throw ConfigError(source_name, LineOf(impl->node), "", "expected a mapping at the top level");
  }
  impl->file = source_name;
  impl->base_dir = base_dir.empty() ? std::filesystem::path(".") : base_dir;
  return ConfigNode(std::move(impl));
}

bool ConfigNode::Has(std::string_view key) const {
  return impl_->node.IsMap() && impl_->node[std::string(key)].IsDefined() &&
         !impl_->node[std::string(key)].IsNull();
}
bool ConfigNode::IsMap() const { return impl_->node.IsMap(); }
bool ConfigNode::IsSequence() const { return impl_->node.IsSequence(); }
bool ConfigNode::IsNull() const { return !impl_->node.IsDefined() || impl_->node.IsNull(); }

std::string ConfigNode::KeyPath(std::string_view key) const {
  if (impl_->path.empty()) return std::string(key);
  if (key.empty()) return impl_->path;
  return impl_->path + "." + std::string(key);
}

namespace {
// Line of `key` in mapping `n`; a dotted key ("mesh.half_width_m") names a key
// of a nested mapping. Falls back to the deepest mapping found.
int KeyLineIn(const YAML::Node& n, std::string_view key) {
  if (!n.IsMap()) return LineOf(n);
  const size_t dot = key.find('.');
  const std::string_view head = key.substr(0, dot);
  for (auto it = n.begin(); it != n.end(); ++it) {
    if (it->first.Scalar() != head) continue;
    if (dot != std::string_view::npos && it->second.IsMap()) {
      return KeyLineIn(it->second, key.substr(dot + 1));
    }
    return LineOf(it->first);
  }
  return LineOf(n);
}
}  // namespace

int ConfigNode::KeyLine(std::string_view key) const { return KeyLineIn(impl_->node, key); }

void ConfigNode::Fail(std::string_view key, const std::string& message) const {
  throw ConfigError(impl_->file, KeyLine(key), KeyPath(key), message);
}

void ConfigNode::Require(std::string_view key) const {
  if (!Has(key)) {
    throw ConfigError(impl_->file, LineOf(impl_->node), KeyPath(key), "missing required key");
  }
}

void ConfigNode::MarkUsed(std::string_view key) const { impl_->used->insert(std::string(key)); }

namespace {
template <typename T>
bool ParseScalar(const YAML::Node& n, T* out) {
  if (!n.IsScalar()) return false;
  try {
    *out = n.as<T>();
    return true;
  } catch (const YAML::Exception&) {
    return false;
  }
}
}  // namespace

#define TRNSIM_CONFIG_LOOKUP(key) \
  if (!Has(key)) {                \
    MarkUsed(key);                \
    return;                       \
  }                               \
  MarkUsed(key);                  \
  const YAML::Node n = impl_->node[std::string(key)]

void ConfigNode::Read(std::string_view key, double* out) const {
  TRNSIM_CONFIG_LOOKUP(key);
  double v = 0;
  if (!ParseScalar(n, &v)) Fail(key, "expected a number, got " + Describe(n));
  if (!std::isfinite(v)) Fail(key, "expected a finite number, got " + Describe(n));
  *out = v;
}

void ConfigNode::Read(std::string_view key, int64_t* out) const {
  TRNSIM_CONFIG_LOOKUP(key);
  int64_t v = 0;
  if (!ParseScalar(n, &v)) Fail(key, "expected an integer, got " + Describe(n));
  *out = v;
}

void ConfigNode::Read(std::string_view key, int* out) const {
  int64_t v = *out;
  Read(key, &v);
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
    Fail(key, "integer out of range");
  }
  *out = static_cast<int>(v);
}

void ConfigNode::Read(std::string_view key, uint64_t* out) const {
  TRNSIM_CONFIG_LOOKUP(key);
  uint64_t v = 0;
  if (!n.IsScalar() || n.Scalar().empty() || n.Scalar()[0] == '-' || !ParseScalar(n, &v)) {
    Fail(key, "expected a non-negative integer, got " + Describe(n));
  }
  *out = v;
}

void ConfigNode::Read(std::string_view key, bool* out) const {
  TRNSIM_CONFIG_LOOKUP(key);
  bool v = false;
  if (!ParseScalar(n, &v)) Fail(key, "expected true or false, got " + Describe(n));
  *out = v;
}

void ConfigNode::Read(std::string_view key, std::string* out) const {
  TRNSIM_CONFIG_LOOKUP(key);
  if (!n.IsScalar()) Fail(key, "expected a string, got " + Describe(n));
  *out = n.Scalar();
}

void ConfigNode::Read(std::string_view key, std::vector<double>* out) const {
  TRNSIM_CONFIG_LOOKUP(key);
  if (!n.IsSequence()) Fail(key, "expected a list of numbers, got " + Describe(n));
  std::vector<double> v;
  for (const auto& e : n) {
    double x = 0;
    if (!ParseScalar(e, &x) || !std::isfinite(x)) {
      throw ConfigError(impl_->file, LineOf(e), KeyPath(key),
                        "expected a number in the list, got " + Describe(e));
    }
    v.push_back(x);
  }
  *out = std::move(v);
}

void ConfigNode::Read(std::string_view key, std::vector<std::string>* out) const {
  TRNSIM_CONFIG_LOOKUP(key);
  if (!n.IsSequence()) Fail(key, "expected a list of strings, got " + Describe(n));
  std::vector<std::string> v;
  for (const auto& e : n) {
    if (!e.IsScalar()) {
      throw ConfigError(impl_->file, LineOf(e), KeyPath(key), "expected a string in the list");
    }
    v.push_back(e.Scalar());
  }
  *out = std::move(v);
}

void ConfigNode::Read(std::string_view key, Eigen::Vector3d* out) const {
  if (!Has(key)) {
    MarkUsed(key);
    return;
  }
  std::vector<double> v;
  Read(key, &v);
  if (v.size() != 3) Fail(key, "expected a list of 3 numbers, got " + std::to_string(v.size()));
  *out = Eigen::Vector3d(v[0], v[1], v[2]);
}

void ConfigNode::Read(std::string_view key, Eigen::Vector2d* out) const {
  if (!Has(key)) {
    MarkUsed(key);
    return;
  }
  std::vector<double> v;
  Read(key, &v);
  if (v.size() != 2) Fail(key, "expected a list of 2 numbers, got " + std::to_string(v.size()));
  *out = Eigen::Vector2d(v[0], v[1]);
}

void ConfigNode::ReadDegrees(std::string_view key, double* out_rad) const {
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  double deg = *out_rad / kDeg;
  Read(key, &deg);
  *out_rad = deg * kDeg;
}

void ConfigNode::ReadPath(std::string_view key, std::filesystem::path* out) const {
  std::string s;
  if (!Has(key)) {
    MarkUsed(key);
    return;
  }
  Read(key, &s);
  if (s.empty()) Fail(key, "expected a path, got an empty string");
  std::filesystem::path p(s);
  // Absolute, so that a resolved config written elsewhere reads the same files.
  *out = p.is_absolute() ? p : std::filesystem::absolute(impl_->base_dir / p).lexically_normal();
}

#undef TRNSIM_CONFIG_LOOKUP

ConfigNode ConfigNode::Child(std::string_view key) const {
  auto impl = std::make_unique<Impl>();
  impl->file = impl_->file;
  impl->base_dir = impl_->base_dir;
  impl->path = KeyPath(key);
  MarkUsed(key);
  if (Has(key)) {
    impl->node = impl_->node[std::string(key)];
    if (!impl->node.IsMap()) Fail(key, "expected a mapping, got " + Describe(impl->node));
  }
  return ConfigNode(std::move(impl));
}

std::vector<ConfigNode> ConfigNode::Sequence(std::string_view key) const {
  MarkUsed(key);
  std::vector<ConfigNode> out;
  if (!Has(key)) return out;
  const YAML::Node n = impl_->node[std::string(key)];
  if (!n.IsSequence()) Fail(key, "expected a list, got " + Describe(n));
  int i = 0;
  for (const auto& e : n) {
    auto impl = std::make_unique<Impl>();
    impl->file = impl_->file;
    impl->base_dir = impl_->base_dir;
    impl->path = KeyPath(key) + "[" + std::to_string(i++) + "]";
    impl->node.reset(static_cast<const YAML::Node&>(e));
    out.push_back(ConfigNode(std::move(impl)));
  }
  return out;
}

std::vector<std::string> ConfigNode::Keys() const {
  std::vector<std::string> keys;
  if (!impl_->node.IsMap()) return keys;
  for (auto it = impl_->node.begin(); it != impl_->node.end(); ++it) {
    keys.push_back(it->first.Scalar());
  }
  return keys;
}

void ConfigNode::Finish() const {
  if (!impl_->node.IsMap()) return;
  for (auto it = impl_->node.begin(); it != impl_->node.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (!impl_->used->count(key)) {
      throw ConfigError(impl_->file, LineOf(it->first), KeyPath(key),
                        "unknown key (check its spelling)");
    }
  }
}

void ConfigNode::CheckRange(std::string_view key, double value, double lo, double hi, bool lo_open,
                            bool hi_open) const {
  const bool ok = (lo_open ? value > lo : value >= lo) && (hi_open ? value < hi : value <= hi);
  if (!ok) {
    std::ostringstream ss;
    ss << "value " << value << " is out of range; expected " << (lo_open ? "(" : "[") << lo << ", ";
    if (hi >= 1e300) {
      ss << "inf)";
    } else {
      ss << hi << (hi_open ? ")" : "]");
    }
    Fail(key, ss.str());
  }
}

const std::string& ConfigNode::file() const { return impl_->file; }
const std::filesystem::path& ConfigNode::base_dir() const { return impl_->base_dir; }
const std::string& ConfigNode::path() const { return impl_->path; }
int ConfigNode::line() const { return LineOf(impl_->node); }

ConfigNode ConfigNode::DeepCopy() const {
  auto impl = std::make_unique<Impl>();
  impl->node = YAML::Clone(impl_->node);
  impl->file = impl_->file;
  impl->base_dir = impl_->base_dir;
  impl->path = impl_->path;
  return ConfigNode(std::move(impl));
}

bool ConfigNode::HasMap(std::string_view key) const {
  return Has(key) && impl_->node[std::string(key)].IsMap();
}

namespace {
std::vector<std::string> SplitPath(std::string_view dotted) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (start <= dotted.size()) {
    const size_t dot = dotted.find('.', start);
    const size_t end = dot == std::string_view::npos ? dotted.size() : dot;
    parts.emplace_back(dotted.substr(start, end - start));
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  return parts;
}

bool ParseIndex(const std::string& s, size_t* out) {
  if (s.empty() || s.size() > 9) return false;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
  }
  *out = static_cast<size_t>(std::stoul(s));
  return true;
}

// The child of a mapping or list by one path component (undefined when absent).
YAML::Node Step(const YAML::Node& n, const std::string& part) {
  if (n.IsMap()) {
    for (auto it = n.begin(); it != n.end(); ++it) {
      if (it->first.Scalar() == part) return it->second;
    }
    return YAML::Node(YAML::NodeType::Undefined);
  }
  size_t index = 0;
  if (n.IsSequence() && ParseIndex(part, &index) && index < n.size()) return n[index];
  return YAML::Node(YAML::NodeType::Undefined);
}

bool IsYamlPath(const std::string& s) {
  const auto ends = [&](const char* suffix) {
    const std::string x(suffix);
    return s.size() > x.size() && s.compare(s.size() - x.size(), x.size(), x) == 0;
  };
  return ends(".yaml") || ends(".yml");
}
}  // namespace

bool ConfigNode::FindScalar(std::string_view dotted_path, std::string* out) const {
  YAML::Node n = impl_->node;
  for (const std::string& part : SplitPath(dotted_path)) {
    n.reset(Step(n, part));  // rebind (operator= would overwrite the tree)
    if (!n.IsDefined()) return false;
  }
  if (!n.IsScalar()) return false;
  *out = n.Scalar();
  return true;
}

std::string ConfigNode::SetScalar(std::string_view dotted_path, const std::string& text,
                                  std::string_view error_key) {
  const std::vector<std::string> parts = SplitPath(dotted_path);
  YAML::Node n = impl_->node;
  const auto fail = [&](const std::string& why) {
    throw ConfigError(impl_->file, 0, std::string(error_key), why);
  };
  for (size_t k = 0; k + 1 < parts.size(); ++k) {
    YAML::Node child = Step(n, parts[k]);
    if (!child.IsDefined() || child.IsNull()) {
      fail("no parameter '" + std::string(dotted_path) + "' in the scenario ('" + parts[k] +
           "' is absent)");
    }
    if (child.IsScalar() && IsYamlPath(child.Scalar())) {
      std::filesystem::path p(child.Scalar());
      if (!p.is_absolute()) p = (impl_->base_dir / p).lexically_normal();
      YAML::Node loaded;
      try {
        loaded = YAML::LoadFile(p.string());
      } catch (const YAML::Exception& e) {
        fail("cannot read " + p.string() + " to set '" + std::string(dotted_path) + "': " + e.msg);
      }
      if (!loaded.IsMap()) fail(p.string() + " does not hold a mapping");
      if (n.IsMap()) {
        n[parts[k]] = loaded;
      } else {
        n[std::stoul(parts[k])] = loaded;
      }
      child.reset(loaded);
    }
    if (!child.IsMap() && !child.IsSequence()) {
      fail("no parameter '" + std::string(dotted_path) + "' in the scenario ('" + parts[k] +
           "' holds a value, not a mapping)");
    }
    n.reset(child);  // rebind (operator= would overwrite the tree)
  }
  const std::string& last = parts.back();
  size_t index = 0;
  if (n.IsMap()) {
    const YAML::Node existing = Step(n, last);
    if (existing.IsDefined() && !existing.IsNull() && !existing.IsScalar()) {
      fail("'" + std::string(dotted_path) + "' holds " + Describe(existing) + ", not a value");
    }
    std::string previous = existing.IsScalar() ? existing.Scalar() : std::string();
    n[last] = text;
    return previous;
  }
  if (n.IsSequence() && ParseIndex(last, &index) && index < n.size() && n[index].IsScalar()) {
    std::string previous = n[index].Scalar();
    n[index] = text;
    return previous;
  }
  fail("no parameter '" + std::string(dotted_path) + "' in the scenario");
  return {};
}

std::string ConfigNode::Dump() const {
  YAML::Emitter out;
  out << impl_->node;
  return out.c_str();
}

namespace {
void ResolveFilePaths(YAML::Node n, const std::filesystem::path& base_dir) {
  if (n.IsMap()) {
    for (auto it = n.begin(); it != n.end(); ++it) ResolveFilePaths(it->second, base_dir);
  } else if (n.IsSequence()) {
    for (auto e : n) ResolveFilePaths(e, base_dir);
  } else if (n.IsScalar()) {
    const std::filesystem::path p(n.Scalar());
    std::error_code ec;
    if (!p.empty() && p.is_relative() && std::filesystem::is_regular_file(base_dir / p, ec)) {
      n = std::filesystem::absolute(base_dir / p).lexically_normal().string();
    }
  }
}
}  // namespace

std::string ConfigNode::DumpResolvingFilePaths() const {
  YAML::Node copy = YAML::Clone(impl_->node);
  ResolveFilePaths(copy, impl_->base_dir);
  YAML::Emitter out;
  out << copy;
  return out.c_str();
}

}  // namespace trnsim
