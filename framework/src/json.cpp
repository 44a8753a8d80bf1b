#include "fdi/json.hpp"

#include <cmath>
#include <set>
#include <vector>

#include "fdi/error.hpp"
#include "fdi/params.hpp"
#include "fdi/text.hpp"

namespace fdi {

namespace {

using nlohmann::json;

[[noreturn]] void Refuse(const json& value, const std::string& key, const std::string& expected) {
  throw DataError("'" + key + "' holds " + JsonShown(value) + ", not " + expected);
}

std::string Range(std::int64_t min, std::int64_t max) {
  const bool low = min != std::numeric_limits<std::int64_t>::min();
  const bool high = max != std::numeric_limits<std::int64_t>::max();
  if (low && high) return " in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (low) return " >= " + std::to_string(min);
  if (high) return " <= " + std::to_string(max);
  return "";
}

}  // namespace

json ParseJson(std::string_view text, const std::string& where) {
  // The keys of each object being read, innermost last.
  std::vector<std::set<std::string>> keys;
  const json::parser_callback_t check = [&](int depth, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        if (depth >= kMaxJsonDepth) {
          throw DataError(where + " is not valid JSON: it nests deeper than " +
                          std::to_string(kMaxJsonDepth) + " levels.");
        }
        if (event == json::parse_event_t::object_start) keys.emplace_back();
        break;
      case json::parse_event_t::object_end: keys.pop_back(); break;
      case json::parse_event_t::key:
        if (!keys.back().insert(parsed.get<std::string>()).second) {
          throw DataError(where + " is not valid JSON: the key " +
                          Quote(parsed.get<std::string>()) + " is given twice in one object.");
        }
        break;
      default: break;
    }
    return true;
  };
  // nlohmann::json ends its input at a NUL byte and would ignore what follows; JSON has none.
  if (const auto nul = text.find('\0'); nul != std::string_view::npos) {
    throw DataError(where + " is not valid JSON: it holds a NUL byte (\\x00) at byte " +
                    std::to_string(nul + 1) + ".");
  }
  try {
    return json::parse(text.begin(), text.end(), check);
  } catch (const json::exception& e) {
    throw DataError(where + " is not valid JSON: " + Printable(e.what(), 400));
  }
}

std::string JsonShown(const json& value) {
  return Printable(value.dump(-1, ' ', false, json::error_handler_t::replace), 64);
}

std::int64_t JsonInt(const json& value, const std::string& key, std::int64_t min,
                     std::int64_t max) {
  const std::string expected = "an integer" + Range(min, max);
  std::int64_t v = 0;
  if (value.is_number_integer() && !value.is_number_unsigned()) {
    v = value.get<std::int64_t>();
  } else if (value.is_number_unsigned() &&
             value.get<std::uint64_t>() <=
                 static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    v = static_cast<std::int64_t>(value.get<std::uint64_t>());
  } else {
    Refuse(value, key, expected);
  }
  if (v < min || v > max) Refuse(value, key, expected);
  return v;
}

std::uint64_t JsonUnsigned(const json& value, const std::string& key) {
  if (value.is_number_unsigned()) return value.get<std::uint64_t>();
  if (value.is_number_integer() && value.get<std::int64_t>() >= 0) {
    return static_cast<std::uint64_t>(value.get<std::int64_t>());
  }
  Refuse(value, key, "an integer >= 0");
}

double JsonNumber(const json& value, const std::string& key, double min) {
  const std::string expected =
      std::isfinite(min) ? "a finite number >= " + parse::Format(min) : "a finite number";
  if (!value.is_number()) Refuse(value, key, expected);
  const double v = value.get<double>();
  if (!std::isfinite(v) || v < min) Refuse(value, key, expected);
  return v;
}

bool JsonBool(const json& value, const std::string& key) {
  if (!value.is_boolean()) Refuse(value, key, "true or false");
  return value.get<bool>();
}

std::string JsonString(const json& value, const std::string& key) {
  if (!value.is_string()) Refuse(value, key, "a string");
  return value.get<std::string>();
}

const json& JsonArray(const json& value, const std::string& key) {
  if (!value.is_array()) Refuse(value, key, "an array");
  return value;
}

std::string JsonPath(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

const json& JsonAt(const json& object, const std::string& path, const std::string& key) {
  const std::string where = path.empty() ? "the top level" : "'" + path + "'";
  if (!object.is_object()) {
    throw DataError(where + " holds " + JsonShown(object) + ", not an object");
  }
  const auto it = object.find(key);
  if (it == object.end()) throw DataError(where + " has no key " + Quote(key));
  return *it;
}

}  // namespace fdi
