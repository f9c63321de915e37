// JSON Schema validation (draft 7, through the header-only valijson library) for the documents
// users write by hand: recipes now, scenes and entries later. The schemas themselves live in
// schema/; this is the one place that applies them, so every document gets the same kind of
// message: the JSON path of the first violation and what the schema wanted there.
#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace cryoatlas {

/// Throws InputError "<what>: <path>: <reason>" unless `document` satisfies the schema given as
/// JSON text; its field() is the JSON pointer of the value in `document` ("/steps/1/radius"). Thread-safe (parses the schema per call; schemas are small).
void validateJson(const nlohmann::json& document, std::string_view schemaText,
                  const std::string& what);

}  // namespace cryoatlas
