// host/json.hpp -- summary.json and report.json: an ordered JSON object over nlohmann::ordered_json.
//
// The text layout is the project's (consumers such as tests/validate_support.hpp and the shell
// scripts in tests/ read it line by line): a top-level object one key per line, `"key": value`;
// nested objects on one line; a list of objects one object per line. Doubles print with 17
// significant digits (they round-trip exactly), integers as integers, NaN and inf as null (JSON has
// neither; run_case refuses to write a summary.json that has one, see non_finite_key). Setting an
// existing key replaces its value in place.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace cakeflow {

using Json = nlohmann::ordered_json;

inline std::string json_quote(const std::string& s)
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

inline std::string json_number(double v)
{
  if (!std::isfinite(v)) return "null";  // JSON has no inf/nan
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

class JsonObject {
 public:
  JsonObject& set(const std::string& key, double v) { return put(key, Json(v)); }
  JsonObject& set(const std::string& key, long v)
  {
    return put(key, Json(static_cast<std::int64_t>(v)));
  }
  JsonObject& set(const std::string& key, int v) { return set(key, static_cast<long>(v)); }
  JsonObject& set(const std::string& key, bool v) { return put(key, Json(v)); }
  JsonObject& set(const std::string& key, const std::string& v) { return put(key, Json(v)); }
  JsonObject& set(const std::string& key, const char* v) { return set(key, std::string(v)); }
  JsonObject& set(const std::string& key, const std::vector<double>& v)
  {
    return put(key, Json(v));
  }
  JsonObject& set(const std::string& key, const std::vector<long>& v) { return put(key, Json(v)); }
  JsonObject& set(const std::string& key, const JsonObject& v) { return put(key, v.j_); }
  JsonObject& set(const std::string& key, const std::vector<JsonObject>& v)
  {
    Json a = Json::array();
    for (const auto& o : v) a.push_back(o.j_);
    return put(key, std::move(a));
  }
  JsonObject& set(const std::string& key, const std::vector<std::string>& v)
  {
    return put(key, Json(v));
  }
  // Appends (or replaces) every key of `other`, keeping its order.
  JsonObject& merge(const JsonObject& other)
  {
    for (const auto& kv : other.j_.items()) put(kv.key(), kv.value());
    return *this;
  }
  std::string dump(int indent = 2) const
  {
    std::string s;
    write_object(s, j_, indent);
    return s;
  }
  // The numeric value of `key` (NaN if absent, not a number, or not finite).
  double number(const std::string& key) const
  {
    const auto it = j_.find(key);
    if (it == j_.end() || !it->is_number()) return std::nan("");
    const double v = it->get<double>();
    return std::isfinite(v) ? v : std::nan("");
  }
  bool has(const std::string& key) const { return j_.contains(key); }
  // The first key (a nested one as "outer.inner", a list element as "key[i]") whose value is a
  // non-finite number, or "" if none (dump() would write it as null).
  std::string non_finite_key() const { return non_finite(j_, ""); }
  const Json& json() const { return j_; }

 private:
  JsonObject& put(const std::string& key, Json v)
  {
    j_[key] = std::move(v);  // ordered_json: an existing key keeps its place
    return *this;
  }

  static std::string non_finite(const Json& v, const std::string& where)
  {
    if (v.is_number_float()) return std::isfinite(v.get<double>()) ? "" : where;
    if (v.is_object())
      for (const auto& kv : v.items()) {
        const std::string s =
            non_finite(kv.value(), where.empty() ? kv.key() : where + "." + kv.key());
        if (!s.empty()) return s;
      }
    if (v.is_array())
      for (std::size_t i = 0; i < v.size(); ++i) {
        const std::string s = non_finite(v[i], where + "[" + std::to_string(i) + "]");
        if (!s.empty()) return s;
      }
    return "";
  }

  // Objects: `{"a": 1, "b": 2}` at indent 0, one key per line otherwise.
  static void write_object(std::string& s, const Json& o, int indent)
  {
    const std::string pad(indent, ' ');
    const char* nl = indent ? "\n" : "";
    s += "{";
    s += nl;
    std::size_t i = 0;
    for (const auto& kv : o.items()) {
      const bool more = ++i < o.size();
      s += pad + json_quote(kv.key()) + ": ";
      write_value(s, kv.value());
      s += more ? "," : "";
      s += indent ? nl : (more ? " " : "");
    }
    s += "}";
    s += nl;
  }

  // Lists of objects one object per line (as a value of the top-level object), others inline.
  static void write_value(std::string& s, const Json& v)
  {
    switch (v.type()) {
      case Json::value_t::object: write_object(s, v, 0); return;
      case Json::value_t::array: {
        const bool objects = !v.empty() && v.front().is_object();
        s += "[";
        for (std::size_t i = 0; i < v.size(); ++i) {
          s += objects ? (i ? ",\n    " : "\n    ") : (i ? ", " : "");
          write_value(s, v[i]);
        }
        s += objects ? "\n  ]" : "]";
        return;
      }
      case Json::value_t::string: s += json_quote(v.get_ref<const std::string&>()); return;
      case Json::value_t::boolean: s += v.get<bool>() ? "true" : "false"; return;
      case Json::value_t::number_integer: s += std::to_string(v.get<std::int64_t>()); return;
      case Json::value_t::number_unsigned: s += std::to_string(v.get<std::uint64_t>()); return;
      case Json::value_t::number_float: s += json_number(v.get<double>()); return;
      default: s += "null"; return;
    }
  }

  Json j_ = Json::object();
};

}  // namespace cakeflow
