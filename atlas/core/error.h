// The exception hierarchy of cryoatlas. Library code throws these at module boundaries; only the
// front ends catch them: the CLI prints one line and picks the exit status, the HTTP API answers
// with one JSON error object and a status code. Every message names the file or parameter that
// is wrong and, where it can, the values that would be valid. An error about one field of a
// request carries that field's name as the library knows it ("name", "expectVersion",
// "overlaps"); each front end maps it to its own spelling (a CLI flag, a JSON pointer), so no
// library message speaks of flags.
#pragma once

#include <stdexcept>
#include <string>

namespace cryoatlas {

/// Base of every cryoatlas error.
class Error : public std::runtime_error {
public:
    explicit Error(const std::string& what, std::string field = {}, std::string suggestion = {})
        : std::runtime_error(what), mField(std::move(field)), mSuggestion(std::move(suggestion)) {}
    /// The request field the error is about (camelCase, as in the JSON requests), or empty.
    const std::string& field() const { return mField; }
    /// A value of field() that would do what the requester wants, when there is one ("select
    /// what is part of the group instead": field "under", suggestion the group's name).
    const std::string& suggestion() const { return mSuggestion; }

private:
    std::string mField, mSuggestion;
};

/// Bad input data: a truncated, corrupt or inconsistent file, NaN in a parameter, and so on.
class InputError : public Error {
public:
    using Error::Error;
};

/// A parameter or option outside its valid range (a usage error at the CLI).
class UsageError : public Error {
public:
    using Error::Error;
};

/// Something named does not exist: a source, an entry, a file.
class NotFoundError : public Error {
public:
    using Error::Error;
};

/// A concurrent writer got there first (optimistic concurrency on the atlas).
class ConflictError : public Error {
public:
    using Error::Error;
};

/// A check failed: replay mismatch, blob hash mismatch, inconsistent catalog.
class VerificationError : public Error {
public:
    using Error::Error;
};

/// The operating system refused: a write, a rename, an fsync.
class IoError : public Error {
public:
    using Error::Error;
};

/// The work was cancelled by its requester (a job's cancel, a superseded render) before it
/// finished; nothing it would have written was written.
class CancelledError : public Error {
public:
    using Error::Error;
};

}  // namespace cryoatlas
