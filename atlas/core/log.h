// Logging for library code. Libraries never print; they send messages here, and the CLI installs
// a sink that writes them to stderr (or drops them under --quiet). The default sink drops all.
#pragma once

#include <functional>
#include <string>

namespace cryoatlas::log {

enum class Level { Debug, Info, Warning };

using Sink = std::function<void(Level, const std::string&)>;

/// Installs the process-wide sink (not thread-safe against concurrent logging; call at start-up).
void setSink(Sink sink);
/// Thread-safe: messages from several threads are serialised.
void write(Level level, const std::string& message);
inline void debug(const std::string& m) { write(Level::Debug, m); }
inline void info(const std::string& m) { write(Level::Info, m); }
inline void warning(const std::string& m) { write(Level::Warning, m); }

}  // namespace cryoatlas::log
