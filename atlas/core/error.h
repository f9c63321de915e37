// The exception hierarchy of cryoatlas. Library code throws these at module boundaries; only the
// CLI catches them, prints one line and picks the exit status. Every message names the file or
// parameter that is wrong and, where it can, the values that would be valid.
#pragma once

#include <stdexcept>
#include <string>

namespace cryoatlas {

/// Base of every cryoatlas error.
class Error : public std::runtime_error {
public:
    explicit Error(const std::string& what) : std::runtime_error(what) {}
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

}  // namespace cryoatlas
