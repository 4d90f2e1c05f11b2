// host/json.hpp -- a small ordered JSON object writer for summary.json and reports.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace cakeflow {

class JsonObject {
 public:
  JsonObject& set(const std::string& key, double v);
  JsonObject& set(const std::string& key, long v);
  JsonObject& set(const std::string& key, int v) { return set(key, static_cast<long>(v)); }
  JsonObject& set(const std::string& key, bool v);
  JsonObject& set(const std::string& key, const std::string& v);
  JsonObject& set(const std::string& key, const char* v) { return set(key, std::string(v)); }
  JsonObject& set(const std::string& key, const std::vector<double>& v);
  JsonObject& set(const std::string& key, const std::vector<long>& v);
  JsonObject& set(const std::string& key, const JsonObject& v);
  JsonObject& set(const std::string& key, const std::vector<JsonObject>& v);
  JsonObject& set(const std::string& key, const std::vector<std::string>& v);
  // Appends (or replaces) every key of `other`, keeping its order.
  JsonObject& merge(const JsonObject& other);
  std::string dump(int indent = 2) const;
  // The numeric value of `key` (NaN if absent or not a number).
  double number(const std::string& key) const;
  bool has(const std::string& key) const;

 private:
  JsonObject& raw(const std::string& key, std::string text);
  std::vector<std::pair<std::string, std::string>> items_;  // key, serialized value
};

std::string json_quote(const std::string& s);
std::string json_number(double v);

}  // namespace cakeflow
