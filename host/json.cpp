// host/json.cpp -- JSON serialization (numbers round-trip with 17 significant digits).
#include "json.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace cakeflow {

std::string json_quote(const std::string& s)
{
  std::string o = "\"";
  for (char ch : s) {
    switch (ch) {
      case '"': o += "\\\""; break;
      case '\\': o += "\\\\"; break;
      case '\n': o += "\\n"; break;
      case '\t': o += "\\t"; break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", ch);
          o += buf;
        } else {
          o += ch;
        }
    }
  }
  return o + "\"";
}

std::string json_number(double v)
{
  if (!std::isfinite(v)) return "null";  // JSON has no inf/nan
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

JsonObject& JsonObject::raw(const std::string& key, std::string text)
{
  for (auto& kv : items_)
    if (kv.first == key) {
      kv.second = std::move(text);
      return *this;
    }
  items_.emplace_back(key, std::move(text));
  return *this;
}

JsonObject& JsonObject::set(const std::string& key, double v) { return raw(key, json_number(v)); }
JsonObject& JsonObject::set(const std::string& key, long v) { return raw(key, std::to_string(v)); }
JsonObject& JsonObject::set(const std::string& key, bool v) { return raw(key, v ? "true" : "false"); }
JsonObject& JsonObject::set(const std::string& key, const std::string& v) { return raw(key, json_quote(v)); }
JsonObject& JsonObject::set(const std::string& key, const std::vector<double>& v)
{
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + json_number(v[i]);
  return raw(key, s + "]");
}
JsonObject& JsonObject::set(const std::string& key, const std::vector<long>& v)
{
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  return raw(key, s + "]");
}
JsonObject& JsonObject::set(const std::string& key, const JsonObject& v) { return raw(key, v.dump(0)); }
JsonObject& JsonObject::set(const std::string& key, const std::vector<JsonObject>& v)
{
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ",\n    " : "\n    ") + v[i].dump(0);
  return raw(key, s + (v.empty() ? "]" : "\n  ]"));
}
JsonObject& JsonObject::set(const std::string& key, const std::vector<std::string>& v)
{
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + json_quote(v[i]);
  return raw(key, s + "]");
}

double JsonObject::number(const std::string& key) const
{
  for (const auto& kv : items_)
    if (kv.first == key) {
      char* end = nullptr;
      const double v = std::strtod(kv.second.c_str(), &end);
      return end != kv.second.c_str() ? v : std::nan("");
    }
  return std::nan("");
}

bool JsonObject::has(const std::string& key) const
{
  for (const auto& kv : items_)
    if (kv.first == key) return true;
  return false;
}

JsonObject& JsonObject::merge(const JsonObject& other)
{
  for (const auto& kv : other.items_) raw(kv.first, kv.second);
  return *this;
}

std::string JsonObject::dump(int indent) const
{
  const std::string pad(indent, ' ');
  const std::string nl = indent ? "\n" : "";
  std::string s = "{" + nl;
  for (std::size_t i = 0; i < items_.size(); ++i) {
    s += pad + json_quote(items_[i].first) + ": " + items_[i].second;
    s += (i + 1 < items_.size() ? "," : "") + (indent ? nl : std::string(i + 1 < items_.size() ? " " : ""));
  }
  return s + "}" + nl;
}

}  // namespace cakeflow
