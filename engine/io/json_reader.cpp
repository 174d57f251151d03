// Strict JSON reading (see json_reader.hpp).
#include "io/json_reader.hpp"

#include "core/error.hpp"

#include <algorithm>
#include <cmath>

namespace amrvr::io {

Json parse_json(const std::string& text, const std::string& origin) {
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {
    // parse_error, and out_of_range for a number beyond double's range (1e400).
    throw DataError(origin + ": not valid JSON: " + e.what());
  }
}

JsonReader::JsonReader(const Json& j, std::string origin, std::string path)
    : j_(j), origin_(std::move(origin)), path_(std::move(path)) {}

void JsonReader::fail(const std::string& key, const std::string& what) const {
  const std::string p = key_path(key);
  throw DataError(origin_ + ": " + (p.empty() ? "" : p + ": ") + what);
}

std::string JsonReader::key_path(const std::string& key) const {
  return path_.empty() ? key : key.empty() ? path_ : path_ + "." + key;
}

void JsonReader::only(std::initializer_list<const char*> allowed) const {
  if (!j_.is_object()) fail("", "expected an object, got " + j_.dump());
  for (const auto& [key, value] : j_.items()) {
    if (std::any_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; }))
      continue;
    std::string list;
    for (const char* a : allowed)
      list += std::string(list.empty() ? "" : ", ") + a;
    fail(key, "unknown key (expected one of: " + list + ")");
  }
}

bool JsonReader::has(const char* key) const {
  return j_.contains(key) && !j_.at(key).is_null();
}

const Json& JsonReader::at(const char* key) const {
  if (!has(key)) fail(key, "missing");
  return j_.at(key);
}

std::string JsonReader::string(const char* key) const {
  const Json& v = at(key);
  if (!v.is_string()) fail(key, "expected a string, got " + v.dump());
  return v.get<std::string>();
}

double JsonReader::number(const char* key) const {
  const Json& v = at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    fail(key, "expected a finite number, got " + v.dump());
  return v.get<double>();
}

int JsonReader::integer(const char* key, long lo, long hi) const {
  const Json& v = at(key);
  const bool integral =
      v.is_number_integer() || (v.is_number_float() && std::isfinite(v.get<double>()) &&
                                std::floor(v.get<double>()) == v.get<double>());
  if (!integral || v.get<double>() < static_cast<double>(lo) ||
      v.get<double>() > static_cast<double>(hi))
    fail(key, "expected an integer in " + std::to_string(lo) + ".." + std::to_string(hi) +
                  ", got " + v.dump());
  return static_cast<int>(v.get<double>());
}

std::vector<double> JsonReader::numbers(const char* key, std::size_t n) const {
  const Json& v = at(key);
  if (!v.is_array() || v.size() != n)
    fail(key, "expected " + std::to_string(n) + " numbers, got " + v.dump());
  std::vector<double> out;
  for (const auto& x : v) {
    if (!x.is_number() || !std::isfinite(x.get<double>()))
      fail(key, "expected " + std::to_string(n) + " finite numbers, got " + v.dump());
    out.push_back(x.get<double>());
  }
  return out;
}

glm::dvec3 JsonReader::vec3(const char* key) const {
  const auto v = numbers(key, 3);
  return {v[0], v[1], v[2]};
}

JsonReader JsonReader::object(const char* key) const {
  const Json& v = at(key);
  if (!v.is_object()) fail(key, "expected an object, got " + v.dump());
  return {v, origin_, key_path(key)};
}

std::vector<JsonReader> JsonReader::array(const char* key, bool non_empty) const {
  const Json& v = at(key);
  if (!v.is_array() || (non_empty && v.empty()))
    fail(key, std::string("expected ") + (non_empty ? "a non-empty array" : "an array") + ", got " +
                  v.dump());
  std::vector<JsonReader> out;
  for (std::size_t i = 0; i < v.size(); ++i)
    out.emplace_back(v[i], origin_, key_path(key) + "[" + std::to_string(i) + "]");
  return out;
}

} // namespace amrvr::io
