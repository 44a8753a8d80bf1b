#pragma once

// JSON inputs (model files, the shard files of `fdi bench`) read strictly: one JSON value, no key
// twice in an object, a bounded depth; and typed values that refuse what nlohmann::json would
// convert silently (a bool as a number, 2.5 as the integer 2, -1 as an unsigned seed).

#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "fdi/export.hpp"

namespace fdi {

/// How deep a JSON input may nest; fdi's own files nest a few levels.
inline constexpr int kMaxJsonDepth = 64;

/// Parses `text` as one JSON value. A syntax error, a key given twice in one object or nesting
/// deeper than kMaxJsonDepth is a DataError "WHERE is not valid JSON: ...".
FDI_EXPORT nlohmann::json ParseJson(std::string_view text, const std::string& where);

/// `value` shown in a message: its JSON text, cut after 64 bytes.
FDI_EXPORT std::string JsonShown(const nlohmann::json& value);

/// The typed value of `value`, the JSON value at `key` (a path such as "jobs[3].seed" for the
/// message). Each refusal is a DataError "'KEY' holds VALUE, not ...".
FDI_EXPORT std::int64_t JsonInt(const nlohmann::json& value, const std::string& key,
                                std::int64_t min = std::numeric_limits<std::int64_t>::min(),
                                std::int64_t max = std::numeric_limits<std::int64_t>::max());
FDI_EXPORT std::uint64_t JsonUnsigned(const nlohmann::json& value, const std::string& key);
/// A finite number, at least `min`.
FDI_EXPORT double JsonNumber(const nlohmann::json& value, const std::string& key,
                             double min = -std::numeric_limits<double>::infinity());
FDI_EXPORT bool JsonBool(const nlohmann::json& value, const std::string& key);
FDI_EXPORT std::string JsonString(const nlohmann::json& value, const std::string& key);
/// `value` when it is an array.
FDI_EXPORT const nlohmann::json& JsonArray(const nlohmann::json& value, const std::string& key);

/// The value of `key` in `object`; a DataError "'PATH' has no key 'KEY'" or "'PATH' holds ..., not
/// an object" when there is none. `path` names `object` ("" for the top level).
FDI_EXPORT const nlohmann::json& JsonAt(const nlohmann::json& object, const std::string& path,
                                        const std::string& key);

/// `path` and `key` joined: "key" at the top level, else "path.key".
FDI_EXPORT std::string JsonPath(const std::string& path, const std::string& key);

}  // namespace fdi
