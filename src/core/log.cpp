#include "vireskill/core/log.hpp"

#include <atomic>
#include <cstdio>
#include <memory>
#include <mutex>

namespace vireskill {
namespace {

std::atomic<LogLevel> g_level{LogLevel::warning};
std::mutex g_mutex;
std::shared_ptr<const LogSink> g_sink;  // null = default stderr sink

std::string_view level_name(LogLevel l) {
  switch (l) {
    case LogLevel::debug: return "debug";
    case LogLevel::info: return "info";
    case LogLevel::warning: return "warning";
    case LogLevel::error: return "error";
    case LogLevel::off: return "off";
  }
  return "?";
}

}  // namespace

void set_log_sink(LogSink sink) {
  std::lock_guard lock(g_mutex);
  g_sink = sink ? std::make_shared<const LogSink>(std::move(sink)) : nullptr;
}

void set_log_level(LogLevel level) { g_level.store(level, std::memory_order_relaxed); }
LogLevel log_level() { return g_level.load(std::memory_order_relaxed); }

void log(LogLevel level, std::string_view source, std::string_view message) {
  if (level < log_level() || level == LogLevel::off) return;
  std::shared_ptr<const LogSink> sink;
  {
    std::lock_guard lock(g_mutex);
    sink = g_sink;
  }
  if (sink) {
    (*sink)(level, message, source);
    return;
  }
  // The default sink: one line per message, written whole.
  std::lock_guard lock(g_mutex);
  std::fprintf(stderr, "vireskill[%.*s] %.*s: %.*s\n", static_cast<int>(level_name(level).size()),
               level_name(level).data(), static_cast<int>(source.size()), source.data(),
               static_cast<int>(message.size()), message.data());
}

}  // namespace vireskill
