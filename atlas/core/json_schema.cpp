#include "atlas/core/json_schema.h"

#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validation_results.hpp>
#include <valijson/validator.hpp>

#include "atlas/core/error.h"

namespace cryoatlas {

namespace {

/// Follows a local "$ref": "#/definitions/x".
const nlohmann::json* resolve(const nlohmann::json& root, const nlohmann::json* node) {
    for (int hops = 0; node && node->is_object() && node->contains("$ref") && hops < 8; ++hops) {
        const std::string ref = (*node)["$ref"].get<std::string>();
        if (ref.rfind("#/", 0) != 0) return nullptr;
        try {
            node = &root.at(nlohmann::json::json_pointer(ref.substr(1)));
        } catch (const nlohmann::json::exception&) {
            return nullptr;
        }
    }
    return node;
}

/// The schema's own words for the value at valijson's context ("<root>", "[name]", "[1]"...):
/// the "description" of the subschema reached through properties and items, if any.
std::string describe(const nlohmann::json& root, const std::vector<std::string>& context) {
    const nlohmann::json* node = &root;
    for (const std::string& c : context) {
        if (c.size() < 3 || c.front() != '[' || c.back() != ']') continue;  // "<root>"
        const std::string key = c.substr(1, c.size() - 2);
        node = resolve(root, node);
        if (!node || !node->is_object()) return {};
        const bool index = key.find_first_not_of("0123456789") == std::string::npos;
        if (index && node->contains("items") && (*node)["items"].is_object())
            node = &(*node)["items"];
        else if (node->contains("properties") && (*node)["properties"].contains(key))
            node = &(*node)["properties"][key];
        else
            return {};
    }
    node = resolve(root, node);
    if (node && node->is_object() && node->contains("description") &&
        (*node)["description"].is_string())
        return (*node)["description"].get<std::string>();
    return {};
}

}  // namespace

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
    std::string path, pointer;
    for (const auto& c : deepest.context) {
        path += c;
        if (c.size() < 2 || c.front() != '[' || c.back() != ']') continue;  // "<root>"
        pointer += '/';
        for (const char ch : c.substr(1, c.size() - 2))  // RFC 6901: '~' is "~0", '/' is "~1"
            pointer += ch == '~' ? std::string("~0") : ch == '/' ? std::string("~1") : std::string(1, ch);
    }
    std::string message = what + ": " + (path.empty() ? "<root>" : path) + ": " + deepest.description;
    if (const std::string d = describe(schemaDoc, deepest.context); !d.empty())
        message += " (" + d + ")";
    throw InputError(message, pointer);
}

}  // namespace cryoatlas
