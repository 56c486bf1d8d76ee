#pragma once
// The one library-wide log sink. Library code never prints; it logs here.
// Default: warnings and errors to stderr. Hosts replace the sink to route
// messages into their own logging. The sink may be called from any thread
// that calls into vireskill; it must be thread-safe.

#include <functional>
#include <string>
#include <string_view>

#include "vireskill/export.hpp"

namespace vireskill {

enum class LogLevel { debug = 0, info = 1, warning = 2, error = 3, off = 4 };

/// (level, message, source) where source names the module, e.g. "memory.sqlite".
using LogSink = std::function<void(LogLevel, std::string_view message, std::string_view source)>;

/// Replace the sink (nullptr restores the default stderr sink). Thread-safe.
VIRESKILL_EXPORT void set_log_sink(LogSink sink);
/// Messages below this level are dropped before formatting reaches the sink.
VIRESKILL_EXPORT void set_log_level(LogLevel level);
VIRESKILL_EXPORT LogLevel log_level();
VIRESKILL_EXPORT void log(LogLevel level, std::string_view source, std::string_view message);

inline bool log_enabled(LogLevel level) { return level >= log_level(); }

}  // namespace vireskill
