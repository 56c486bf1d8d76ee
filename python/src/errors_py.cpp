// Errors: a C++ Result error becomes the vireskill.Error subclass of its
// family (vireskill/errors.py); a Python exception raised inside a
// trampoline crosses the C++ caller as a `user` error and comes back out as
// itself, with its traceback.
#include <map>
#include <mutex>

#include "python/src/bindings.hpp"

namespace vireskill::python {
namespace {

// Exceptions on their way through C++, by ticket. Bounded: a `user` error
// that C++ swallows (a failed iteration recorded in a report) is never
// re-raised, so old tickets are dropped.
struct PendingExceptions {
  std::mutex mutex;
  struct Saved {
    py::object type, value, trace;
  };
  std::map<unsigned long, Saved> by_ticket;
  unsigned long next = 1;
};
PendingExceptions& pending() {
  static auto* p = new PendingExceptions();  // never destroyed: used during interpreter shutdown
  return *p;
}
constexpr const char* kTicket = " [python exception #";

}  // namespace

Error python_failure(const std::string& who, py::error_already_set& e) {
  const std::string what = e.what();
  auto& p = pending();
  unsigned long ticket = 0;
  {
    std::lock_guard lock(p.mutex);
    ticket = p.next++;
    p.by_ticket[ticket] = {e.type(), e.value(), e.trace()};
    while (p.by_ticket.size() > 64) p.by_ticket.erase(p.by_ticket.begin());
  }
  return make_error(ErrorCode::user, who + " raised " + what + kTicket + std::to_string(ticket) + "]");
}

namespace {
thread_local std::optional<Error> t_deferred;
}  // namespace

void defer_failure(Error error) {
  if (!t_deferred) t_deferred = std::move(error);  // the first failure is the cause
}
std::optional<Error> take_deferred_failure() {
  auto e = std::move(t_deferred);
  t_deferred.reset();
  return e;
}

void raise(const Error& error) {
  if (error.code == ErrorCode::user) {
    const auto at = error.message.rfind(kTicket);
    if (at != std::string::npos) {
      const unsigned long ticket = std::stoul(error.message.substr(at + std::string(kTicket).size()));
      std::optional<PendingExceptions::Saved> original;
      {
        auto& p = pending();
        std::lock_guard lock(p.mutex);
        if (auto it = p.by_ticket.find(ticket); it != p.by_ticket.end()) {
          original = std::move(it->second);
          p.by_ticket.erase(it);
        }
      }
      if (original) {
        // Restored with its own traceback: the frames of the override that raised it.
        PyErr_Restore(original->type.release().ptr(), original->value.release().ptr(), original->trace.release().ptr());
        throw py::error_already_set();
      }
    }
  }
  py::object errors = py::module_::import("vireskill.errors");
  py::object instance = errors.attr("_from_code")(std::string(to_string(error.code)), error.message);
  PyErr_SetObject(reinterpret_cast<PyObject*>(Py_TYPE(instance.ptr())), instance.ptr());
  throw py::error_already_set();
}

void define_errors(py::module_& m) {
  m.def("error_code_names", [] {
    py::list names;
    for (int c = 1; c <= static_cast<int>(ErrorCode::busy); ++c) names.append(std::string(to_string(static_cast<ErrorCode>(c))));
    return names;
  }, "Every ErrorCode name, in code order (1 = invalid_argument).");
  m.def("_raise_error", [](const std::string& code, const std::string& message) {
    ErrorCode c{};
    if (!error_code_from_string(code, c)) throw py::value_error("unknown error code '" + code + "'");
    raise(Error{c, message});
  }, "Raises the vireskill.Error of a code (for tests of the mapping).");
}

}  // namespace vireskill::python
