#include "atlas/core/json_schema.h"

#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validation_results.hpp>
#include <valijson/validator.hpp>

#include "atlas/core/error.h"

namespace cryoatlas {

void validateJson(const nlohmann::json& document, std::string_view schemaText,
                  const std::string& what) {
    const nlohmann::json schemaDoc = nlohmann::json::parse(schemaText);
    valijson::Schema schema;
    valijson::SchemaParser parser;
    valijson::adapters::NlohmannJsonAdapter schemaAdapter(schemaDoc);
    parser.populateSchema(schemaAdapter, schema);

    valijson::Validator validator;
    valijson::ValidationResults results;
    valijson::adapters::NlohmannJsonAdapter docAdapter(document);
    if (validator.validate(schema, docAdapter, &results)) return;

    // valijson reports from the outside in; the deepest error says most about the cause.
    valijson::ValidationResults::Error error, deepest;
    size_t depth = 0;
    bool any = false;
    while (results.popError(error)) {
        if (!any || error.context.size() >= depth) {
            deepest = error;
            depth = error.context.size();
            any = true;
        }
    }
    std::string path;
    for (const auto& c : deepest.context) path += c;
    throw InputError(what + ": " + (path.empty() ? "<root>" : path) + ": " + deepest.description);
}

}  // namespace cryoatlas
