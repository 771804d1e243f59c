#pragma once
// Configuration loading with a schema: every parameter is declared once with
// its key ("lidar.data_port"), type, allowed range and the field it fills.
// Loading a YAML file checks every key against the schema; an unknown key, a
// wrong type or an out-of-range value is reported with file, line and key,
// all problems at once, before any device is touched.

#include <cstdint>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace forager::mission {

struct ConfigIssue {
    std::string file;   // path as given, or "command line"
    int line = 0;       // 1-based; 0 when unknown
    std::string key;    // dotted key path
    std::string message;
    std::string ToString() const;  // "config/rover.yaml:12: key 'lidar.data_port': ..."
};

class ConfigError : public std::runtime_error {
public:
    explicit ConfigError(std::vector<ConfigIssue> issues);
    const std::vector<ConfigIssue>& issues() const { return issues_; }

private:
    std::vector<ConfigIssue> issues_;
};

class ConfigSchema {
public:
    void AddBool(const std::string& key, bool* field, std::string doc);
    void AddInt(const std::string& key, std::int64_t* field, std::int64_t min, std::int64_t max,
                std::string doc);
    void AddInt(const std::string& key, int* field, int min, int max, std::string doc);
    void AddDouble(const std::string& key, double* field, double min, double max, std::string doc);
    // `allowed` empty = any string.
    void AddString(const std::string& key, std::string* field, std::vector<std::string> allowed,
                   std::string doc);
    void AddIntList(const std::string& key, std::vector<int>* field, std::size_t min_size,
                    std::size_t max_size, int min, int max, std::string doc);

    bool Has(const std::string& key) const { return params_.count(key) != 0; }
    std::vector<std::string> Keys() const;
    const std::string& Doc(const std::string& key) const { return params_.at(key).doc; }

    // Applies a YAML document (text) to the bound fields. Keys absent from the
    // document keep their current value. Throws ConfigError.
    void ApplyYaml(const std::string& yaml_text, const std::string& source_name) const;
    // Reads and applies a file. Throws ConfigError (also for a missing file).
    void ApplyFile(const std::string& path) const;
    // Applies "key=value" overrides (value parsed as YAML). Throws ConfigError.
    void ApplyOverrides(const std::vector<std::string>& assignments) const;
    // The current values of every key as a YAML document (for the run folder).
    std::string DumpYaml() const;

private:
    struct Param {
        std::string doc;
        bool is_sequence = false;
        // Returns an empty string on success, else what is wrong with `node`.
        std::function<std::string(const YAML::Node& node)> apply;
        std::function<std::string()> dump;
    };
    void Add(const std::string& key, Param param);
    void Walk(const YAML::Node& node, const std::string& prefix, const std::string& source,
              std::vector<ConfigIssue>* issues) const;

    std::map<std::string, Param> params_;
};

}  // namespace forager::mission
