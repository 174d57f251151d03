#pragma once
// Strict reading of our JSON files (scene files, transfer functions, camera paths): one style of
// error for all of them, "<file>: <key path>: <what was expected>, got <value>", with key paths
// like "camera.eye" or "points[2].a", and unknown keys refused at every level so a typo never
// silently changes a picture.
#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include <array>
#include <cstddef>
#include <initializer_list>
#include <string>
#include <vector>

// GLM vectors (world coordinates, colours) are written as JSON arrays [x, y, z]. Reading goes
// through JsonReader::vec3, which also checks the count and that the numbers are finite.
template <> struct nlohmann::adl_serializer<glm::dvec3> {
  template <typename BasicJson> static void to_json(BasicJson& j, const glm::dvec3& v) {
    j = BasicJson::array({v.x, v.y, v.z});
  }
};

namespace amrvr::io {

using Json = nlohmann::ordered_json;

// Parses `text`; DataError "<origin>: not valid JSON: ..." otherwise.
[[nodiscard]] Json parse_json(const std::string& text, const std::string& origin);

// One JSON value being read: its file and key path for messages. Holds a reference: the
// document outlives its readers.
class JsonReader {
public:
  JsonReader(const Json& j, std::string origin, std::string path = {});

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  // "camera.eye" for key "eye" under "camera"; the reader's own path for "".
  [[nodiscard]] std::string key_path(const std::string& key) const;
  // "<origin>: <key path>", the place renderer_settings.hpp's parsers name.
  [[nodiscard]] std::string where(const std::string& key) const {
    return origin_ + ": " + key_path(key);
  }

  // This value must be an object whose keys are all in `allowed`.
  void only(std::initializer_list<const char*> allowed) const;
  // Present and not null.
  [[nodiscard]] bool has(const char* key) const;
  [[nodiscard]] const Json& at(const char* key) const;

  [[nodiscard]] std::string string(const char* key) const;
  [[nodiscard]] double number(const char* key) const; // finite
  [[nodiscard]] int integer(const char* key, long lo, long hi) const;
  [[nodiscard]] std::vector<double> numbers(const char* key, std::size_t n) const; // finite
  [[nodiscard]] glm::dvec3 vec3(const char* key) const;
  [[nodiscard]] JsonReader object(const char* key) const;
  // The elements of an array (non-empty where `non_empty`), each a reader at "key[i]".
  [[nodiscard]] std::vector<JsonReader> array(const char* key, bool non_empty = false) const;

  [[nodiscard]] const Json& json() const { return j_; }
  [[nodiscard]] const std::string& origin() const { return origin_; }

private:
  const Json& j_;
  std::string origin_;
  std::string path_;
};

} // namespace amrvr::io
