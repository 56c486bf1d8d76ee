// The library's log into Python's `logging`: one sink that hands each
// message to a Python function (vireskill/__init__.py installs one that
// logs to the "vireskill.<source>" loggers), under the GIL, from whichever
// thread logged. Exceptions in the handler are swallowed: logging must never
// fail the call that logged.
#include <algorithm>

#include "python/src/bindings.hpp"
#include "vireskill/core/log.hpp"

namespace vireskill::python {

void define_logging(py::module_& m) {
  m.def(
      "_route_log",
      [](py::object handler) {
        if (handler.is_none()) {
          set_log_sink(nullptr);
          return;
        }
        auto held = held_under_gil(py::function(handler));
        set_log_sink([held](LogLevel level, std::string_view message, std::string_view source) {
          if (!Py_IsInitialized() || _Py_IsFinalizing()) return;
          py::gil_scoped_acquire gil;
          try {
            (*held)(static_cast<int>(level), std::string(source), std::string(message));
          } catch (py::error_already_set& e) {
            e.discard_as_unraisable("vireskill's log handler");
          }
        });
      },
      py::arg("handler"),
      "Routes the library's log to handler(level, source, message) (level 0 debug .. 3 error); None "
      "restores the default (stderr).");
  m.def(
      "_set_log_level", [](int level) { set_log_level(static_cast<LogLevel>(std::clamp(level, 0, 4))); },
      py::arg("level"), "Messages below this level (0 debug, 1 info, 2 warning, 3 error, 4 off) are not produced.");
  m.def("_log_level", [] { return static_cast<int>(log_level()); });
  m.def(
      "_log", [](int level, const std::string& source, const std::string& message) {
        log(static_cast<LogLevel>(std::clamp(level, 0, 3)), source, message);
      },
      py::arg("level"), py::arg("source"), py::arg("message"), "Logs through the library's sink (for tests).");
}

}  // namespace vireskill::python
