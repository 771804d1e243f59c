#include "mission/config/config_schema.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace forager::mission {

std::string ConfigIssue::ToString() const {
    std::ostringstream out;
    out << file;
    if (line > 0) out << ":" << line;
    out << ": ";
    if (!key.empty()) out << "key '" << key << "': ";
    out << message;
    return out.str();
}

namespace {
std::string JoinMessages(const std::vector<ConfigIssue>& issues) {
    std::string text;
    for (const auto& i : issues) {
        if (!text.empty()) text += "\n";
        text += i.ToString();
    }
    return text;
}

int LineOf(const YAML::Node& node) {
    const YAML::Mark mark = node.Mark();
    return mark.line >= 0 ? mark.line + 1 : 0;
}

std::string Describe(const YAML::Node& node) {
    if (node.IsScalar()) return "'" + node.Scalar() + "'";
    if (node.IsSequence()) return "a list";
    if (node.IsMap()) return "a mapping";
    return "nothing";
}

template <typename T>
bool ScalarAs(const YAML::Node& node, T* out) {
    if (!node.IsScalar()) return false;
    try {
        *out = node.as<T>();
        return true;
    } catch (const YAML::Exception&) {
        return false;
    }
}

std::string FormatDouble(double v) {
    std::ostringstream out;
    out.precision(12);
    out << v;
    std::string s = out.str();
    if (s.find_first_of(".eE") == std::string::npos && s != "inf" && s != "-inf") s += ".0";
    return s;
}

std::string RangeText(double min, double max) {
    return "[" + FormatDouble(min) + ", " + FormatDouble(max) + "]";
}
}  // namespace

ConfigError::ConfigError(std::vector<ConfigIssue> issues)
    : std::runtime_error(JoinMessages(issues)), issues_(std::move(issues)) {}

void ConfigSchema::Add(const std::string& key, Param param) {
    if (!params_.emplace(key, std::move(param)).second) {
        throw std::logic_error("config schema: key '" + key + "' declared twice");
    }
}

void ConfigSchema::AddBool(const std::string& key, bool* field, std::string doc) {
    Param p;
    p.doc = std::move(doc);
    p.apply = [field](const YAML::Node& n) -> std::string {
        bool v;
        if (!ScalarAs(n, &v)) return "expected true or false, got " + Describe(n);
        *field = v;
        return {};
    };
    p.dump = [field] { return std::string(*field ? "true" : "false"); };
    Add(key, std::move(p));
}

namespace {
// Both integer widths read the value as 64 bits, so that one out of an int's range is
// reported as outside the bounds instead of wrapping.
template <typename Int>
void BindInt(Int* field, Int min, Int max, std::function<std::string(const YAML::Node&)>* apply,
             std::function<std::string()>* dump) {
    *apply = [field, min, max](const YAML::Node& n) -> std::string {
        std::int64_t v;
        if (!ScalarAs(n, &v)) return "expected an integer, got " + Describe(n);
        if (v < min || v > max) {
            return "value " + std::to_string(v) + " is outside [" + std::to_string(min) + ", " +
                   std::to_string(max) + "]";
        }
        *field = static_cast<Int>(v);
        return {};
    };
    *dump = [field] { return std::to_string(*field); };
}
}  // namespace

void ConfigSchema::AddInt(const std::string& key, std::int64_t* field, std::int64_t min,
                          std::int64_t max, std::string doc) {
    Param p;
    p.doc = std::move(doc);
    BindInt(field, min, max, &p.apply, &p.dump);
    Add(key, std::move(p));
}

void ConfigSchema::AddInt(const std::string& key, int* field, int min, int max, std::string doc) {
    Param p;
    p.doc = std::move(doc);
    BindInt(field, min, max, &p.apply, &p.dump);
    Add(key, std::move(p));
}

void ConfigSchema::AddDouble(const std::string& key, double* field, double min, double max,
                             std::string doc) {
    Param p;
    p.doc = std::move(doc);
    p.apply = [field, min, max](const YAML::Node& n) -> std::string {
        double v;
        if (!ScalarAs(n, &v) || !std::isfinite(v)) return "expected a number, got " + Describe(n);
        if (v < min || v > max) {
            return "value " + FormatDouble(v) + " is outside " + RangeText(min, max);
        }
        *field = v;
        return {};
    };
    p.dump = [field] { return FormatDouble(*field); };
    Add(key, std::move(p));
}

void ConfigSchema::AddString(const std::string& key, std::string* field,
                             std::vector<std::string> allowed, std::string doc) {
    Param p;
    p.doc = std::move(doc);
    p.apply = [field, allowed](const YAML::Node& n) -> std::string {
        if (!n.IsScalar()) return "expected a string, got " + Describe(n);
        const std::string v = n.Scalar();
        if (!allowed.empty()) {
            bool ok = false;
            std::string list;
            for (const auto& a : allowed) {
                ok = ok || a == v;
                list += (list.empty() ? "" : ", ") + a;
            }
            if (!ok) return "'" + v + "' is not one of: " + list;
        }
        *field = v;
        return {};
    };
    p.dump = [field] { return "\"" + *field + "\""; };
    Add(key, std::move(p));
}

void ConfigSchema::AddIntList(const std::string& key, std::vector<int>* field,
                              std::size_t min_size, std::size_t max_size, int min, int max,
                              std::string doc) {
    Param p;
    p.doc = std::move(doc);
    p.is_sequence = true;
    p.apply = [field, min_size, max_size, min, max](const YAML::Node& n) -> std::string {
        if (!n.IsSequence()) return "expected a list of integers, got " + Describe(n);
        if (n.size() < min_size || n.size() > max_size) {
            return "expected " + std::to_string(min_size) +
                   (max_size != min_size ? " to " + std::to_string(max_size) : std::string()) +
                   " integers, got " + std::to_string(n.size());
        }
        std::vector<int> values;
        for (std::size_t i = 0; i < n.size(); ++i) {
            std::int64_t v;
            if (!ScalarAs(n[i], &v)) {
                return "element " + std::to_string(i) + ": expected an integer, got " +
                       Describe(n[i]);
            }
            if (v < min || v > max) {
                return "element " + std::to_string(i) + ": value " + std::to_string(v) +
                       " is outside [" + std::to_string(min) + ", " + std::to_string(max) + "]";
            }
            values.push_back(static_cast<int>(v));
        }
        *field = std::move(values);
        return {};
    };
    p.dump = [field] {
        std::string s = "[";
        for (std::size_t i = 0; i < field->size(); ++i) {
            s += (i ? ", " : "") + std::to_string((*field)[i]);
        }
        return s + "]";
    };
    Add(key, std::move(p));
}

std::vector<std::string> ConfigSchema::Keys() const {
    std::vector<std::string> keys;
    for (const auto& [k, p] : params_) keys.push_back(k);
    return keys;
}

void ConfigSchema::Walk(const YAML::Node& node, const std::string& prefix,
                        const std::string& source, std::vector<ConfigIssue>* issues) const {
    for (const auto& item : node) {
        const YAML::Node& key_node = item.first;
        const YAML::Node& value = item.second;
        if (!key_node.IsScalar()) {
            issues->push_back({source, LineOf(key_node), prefix, "a key must be a plain name"});
            continue;
        }
        const std::string key = prefix.empty() ? key_node.Scalar() : prefix + "." + key_node.Scalar();
        const auto found = params_.find(key);
        if (found != params_.end()) {
            const std::string problem = found->second.apply(value);
            if (!problem.empty()) issues->push_back({source, LineOf(value), key, problem});
            continue;
        }
        if (value.IsMap()) {
            // A section: it must be the prefix of at least one declared key.
            const std::string section = key + ".";
            const auto next = params_.lower_bound(section);
            if (next != params_.end() && next->first.compare(0, section.size(), section) == 0) {
                Walk(value, key, source, issues);
                continue;
            }
        }
        issues->push_back({source, LineOf(key_node), key, "unknown key"});
    }
}

void ConfigSchema::ApplyYaml(const std::string& yaml_text, const std::string& source_name) const {
    YAML::Node root;
    try {
        root = YAML::Load(yaml_text);
    } catch (const YAML::ParserException& e) {
        throw ConfigError({{source_name, e.mark.line + 1, "", "YAML syntax error: " + e.msg}});
    }
    if (root.IsNull()) return;  // an empty document changes nothing
    if (!root.IsMap()) {
        throw ConfigError({{source_name, LineOf(root), "", "the top level must be a mapping"}});
    }
    std::vector<ConfigIssue> issues;
    Walk(root, "", source_name, &issues);
    if (!issues.empty()) throw ConfigError(std::move(issues));
}

void ConfigSchema::ApplyFile(const std::string& path) const {
    std::ifstream in(path);
    if (!in) throw ConfigError({{path, 0, "", "cannot open the configuration file"}});
    std::stringstream text;
    text << in.rdbuf();
    ApplyYaml(text.str(), path);
}

void ConfigSchema::ApplyOverrides(const std::vector<std::string>& assignments) const {
    std::vector<ConfigIssue> issues;
    for (const auto& a : assignments) {
        const auto eq = a.find('=');
        if (eq == std::string::npos || eq == 0) {
            issues.push_back({"command line", 0, a, "expected key=value"});
            continue;
        }
        const std::string key = a.substr(0, eq);
        const auto found = params_.find(key);
        if (found == params_.end()) {
            issues.push_back({"command line", 0, key, "unknown key"});
            continue;
        }
        YAML::Node value;
        try {
            value = YAML::Load(a.substr(eq + 1));
        } catch (const YAML::ParserException& e) {
            issues.push_back({"command line", 0, key, "cannot parse value: " + e.msg});
            continue;
        }
        const std::string problem = found->second.apply(value);
        if (!problem.empty()) issues.push_back({"command line", 0, key, problem});
    }
    if (!issues.empty()) throw ConfigError(std::move(issues));
}

std::string ConfigSchema::DumpYaml() const {
    // Keys are sorted, so members of a section are contiguous: emit nested
    // mappings by comparing each key's path with the previous one.
    std::ostringstream out;
    std::vector<std::string> open;
    for (const auto& [key, param] : params_) {
        std::vector<std::string> parts;
        std::stringstream ss(key);
        for (std::string part; std::getline(ss, part, '.');) parts.push_back(part);
        std::size_t common = 0;
        while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common]) {
            ++common;
        }
        open.resize(common);
        for (std::size_t i = common; i + 1 < parts.size(); ++i) {
            out << std::string(2 * i, ' ') << parts[i] << ":\n";
            open.push_back(parts[i]);
        }
        out << std::string(2 * (parts.size() - 1), ' ') << parts.back() << ": " << param.dump()
            << "\n";
    }
    return out.str();
}

}  // namespace forager::mission
