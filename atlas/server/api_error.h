// How the HTTP API says that a request failed: a status code and one JSON object
// {"error": message, "status": code, "field": "/json/pointer"} (field when the error is about one
// field of the request, as the library names it, written as a JSON pointer into the request).
// The status follows the error's kind: bad input 400, not found 404, a conflict with what the
// atlas holds 409 (with the version that won), a failed verification 422, a cancelled request
// 409 (superseded), an operating-system failure 500 (507 when the disk is full).
#pragma once

#include <exception>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

namespace cryoatlas::server {

/// An error the server itself raises: a status and a message (and a field).
struct HttpError {
    HttpError(int status, std::string message, std::string field = {})
        : status(status), message(std::move(message)), field(std::move(field)) {}
    int status = 400;
    std::string message;
    std::string field;
};

/// The error object of an exception: {"status", "error", "field"?}.
nlohmann::json errorObject(std::exception_ptr e);
/// The error object for a status and message.
nlohmann::json errorObject(int status, const std::string& message, const std::string& field = "");

/// A library field name ("expectVersion", "query/under") as a JSON pointer ("/expectVersion").
std::string fieldPointer(const std::string& field);

}  // namespace cryoatlas::server
