#include "atlas/server/api_error.h"

#include "atlas/core/error.h"

namespace cryoatlas::server {

std::string fieldPointer(const std::string& field) {
    if (field.empty()) return "";
    return field.front() == '/' ? field : "/" + field;
}

nlohmann::json errorObject(int status, const std::string& message, const std::string& field) {
    nlohmann::json j = {{"status", status}, {"error", message}};
    if (!field.empty()) j["field"] = fieldPointer(field);
    return j;
}

nlohmann::json errorObject(std::exception_ptr e) {
    try {
        std::rethrow_exception(e);
    } catch (const HttpError& h) {
        return errorObject(h.status, h.message, h.field);
    } catch (const CancelledError& x) {
        return errorObject(409, x.what());
    } catch (const ConflictError& x) {
        return errorObject(409, x.what(), x.field());
    } catch (const NotFoundError& x) {
        return errorObject(404, x.what(), x.field());
    } catch (const VerificationError& x) {
        return errorObject(422, x.what(), x.field());
    } catch (const IoError& x) {
        const std::string m = x.what();
        return errorObject(m.find("No space left on device") != std::string::npos ||
                                   m.find("no space left") != std::string::npos
                               ? 507
                               : 500,
                           m, x.field());
    } catch (const Error& x) {  // InputError, UsageError
        nlohmann::json j = errorObject(400, x.what(), x.field());
        if (!x.suggestion().empty()) j["suggestion"] = x.suggestion();
        return j;
    } catch (const nlohmann::json::exception& x) {
        return errorObject(400, std::string("malformed JSON: ") + x.what());
    } catch (const std::bad_alloc&) {
        return errorObject(503, "out of memory");
    } catch (const std::exception& x) {
        return errorObject(500, x.what());
    } catch (...) {
        return errorObject(500, "unknown error");
    }
}

}  // namespace cryoatlas::server
