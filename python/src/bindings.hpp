#pragma once
// Private to the Python extension vireskill._core: what every *_py.cpp
// shares — turning Result errors into the vireskill.Error family, carrying a
// Python exception raised in a trampoline through C++ and back, and keeping a
// Python-implemented object alive while C++ holds it.

#include <pybind11/pybind11.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <stop_token>
#include <thread>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "vireskill/core/error.hpp"

namespace vireskill::python {

namespace py = pybind11;

void define_errors(py::module_& m);
void define_values(py::module_& m);        // geometry, tasks, plans, skills, diagnoses
void define_observations(py::module_& m);  // observations, trajectories
void define_rollouts(py::module_& m);      // frames, rollouts, model calls
void define_interfaces(py::module_& m);
void define_voxel(py::module_& m);
void define_motion(py::module_& m);
void define_memory(py::module_& m);
void define_models(py::module_& m);
void define_planning(py::module_& m);
void define_reflect(py::module_& m);
void define_loop(py::module_& m);
void define_sim(py::module_& m);
void define_testing(py::module_& m);
void define_bench(py::module_& m);
void define_logging(py::module_& m);

/// Raises the vireskill.Error subclass of `error` (or, for a `user` error
/// that carried a Python exception out of a trampoline, that exception).
[[noreturn]] void raise(const Error& error);

/// The value of `r`, or raise().
template <class T>
T unwrap(Result<T>&& r) {
  if (!r) raise(r.error());
  if constexpr (!std::is_void_v<T>) return std::move(r).value();
}
inline void unwrap(Result<void>&& r) {
  if (!r) raise(r.error());
}

/// A failure of a Python override that has no error channel (object_names(),
/// workspace(), success(), ...): kept for this thread, so the library call
/// that met its consequences raises it (see without_gil).
void defer_failure(Error error);
std::optional<Error> take_deferred_failure();

/// Runs a C++ call with the GIL released (so worker threads can call back
/// into Python); its Result is unwrapped after, with the GIL held again. When
/// it failed after a Python override without an error channel failed on this
/// thread, that failure is the cause and replaces the error.
template <class F>
auto without_gil(F&& call) {
  (void)take_deferred_failure();
  auto r = [&] {
    py::gil_scoped_release release;
    return call();
  }();
  if (!r)
    if (auto cause = take_deferred_failure()) return decltype(r)(std::move(*cause));
  return r;
}

/// vireskill.Cancel: a stop request another Python thread can make while a
/// long call (train, evaluate, run) is running.
struct Cancel {
  std::stop_source source;
};

/// Runs a long C++ call on a worker thread while the calling thread keeps
/// handling Python signals: Ctrl-C (KeyboardInterrupt) or `cancel` requests a
/// stop through the stop token `call` is given; the call winds down at its
/// next check and KeyboardInterrupt is raised (for Ctrl-C) or the call's own
/// `cancelled` error comes back. The GIL is free meanwhile, so the worker's
/// trampolines and other Python threads run.
template <class F>
auto interruptible(const Cancel* cancel, F&& call) -> decltype(call(std::stop_token{})) {
  using R = decltype(call(std::stop_token{}));
  std::stop_source interrupt;
  std::optional<std::stop_callback<std::function<void()>>> forward;
  if (cancel) forward.emplace(cancel->source.get_token(), std::function<void()>([&interrupt] { interrupt.request_stop(); }));
  std::optional<R> result;
  std::exception_ptr failure;
  std::mutex mutex;
  std::condition_variable finished;
  bool done = false;
  (void)take_deferred_failure();
  std::thread worker([&] {
    try {
      R r = call(interrupt.get_token());
      if (!r)
        if (auto cause = take_deferred_failure()) r = R(std::move(*cause));
      result.emplace(std::move(r));
    } catch (...) {
      failure = std::current_exception();
    }
    std::lock_guard lock(mutex);
    done = true;
    finished.notify_all();
  });
  bool interrupted = false;
  PyObject *type = nullptr, *value = nullptr, *trace = nullptr;
  for (;;) {
    {
      py::gil_scoped_release release;
      std::unique_lock lock(mutex);
      if (finished.wait_for(lock, std::chrono::milliseconds(50), [&] { return done; })) break;
    }
    if (!interrupted && PyErr_CheckSignals() != 0) {  // KeyboardInterrupt (or a signal handler's exception)
      interrupted = true;
      PyErr_Fetch(&type, &value, &trace);
      interrupt.request_stop();
    }
  }
  {
    py::gil_scoped_release release;
    worker.join();
  }
  if (interrupted) {
    PyErr_Restore(type, value, trace);
    throw py::error_already_set();
  }
  if (failure) std::rethrow_exception(failure);
  return std::move(*result);
}

/// Inside a trampoline: the Python exception now being handled becomes a
/// `user` error for the C++ caller; the exception itself is kept (this
/// thread's last) so raise() re-raises it, traceback and all.
Error python_failure(const std::string& who, py::error_already_set& e);

/// Runs a trampoline body: Python exceptions become `user` errors, C++
/// exceptions `internal` ones. The GIL is taken for the body.
template <class T, class F>
Result<T> from_python(const std::string& who, F&& body) {
  py::gil_scoped_acquire gil;
  try {
    return body();
  } catch (py::error_already_set& e) {
    return python_failure(who, e);
  } catch (const py::cast_error& e) {
    return make_error(ErrorCode::user, who + " returned the wrong type: " + e.what());
  } catch (const py::builtin_exception& e) {
    return make_error(ErrorCode::user, who + ": " + e.what());
  } catch (const std::exception& e) {
    return make_error(ErrorCode::internal, who + ": " + e.what());
  }
}

/// The Python name of what a C++ type converts from, for messages:
/// "vireskill.Plan", "str", "list[vireskill.Skill]", "vireskill.Skill or None".
template <class T>
struct python_name_of {
  static std::string get() {
    if (const auto* info = py::detail::get_type_info(typeid(T))) {
      std::string name = info->type->tp_name;
      if (name.rfind("vireskill._core.", 0) == 0) name = "vireskill." + name.substr(16);
      return name.find('.') == std::string::npos ? "vireskill." + name : name;
    }
    if constexpr (std::is_same_v<T, bool>) return "bool";
    else if constexpr (std::is_integral_v<T>) return "int";
    else if constexpr (std::is_floating_point_v<T>) return "float";
    else return "a value of the documented type";
  }
};
template <>
struct python_name_of<std::string> {
  static std::string get() { return "str"; }
};
template <class X>
struct python_name_of<std::vector<X>> {
  static std::string get() { return "list[" + python_name_of<X>::get() + "]"; }
};
template <class X>
struct python_name_of<std::optional<X>> {
  static std::string get() { return python_name_of<X>::get() + " or None"; }
};

/// A Python override's return value as T; a value of another type is a
/// TypeError naming both ("returned dict, expected vireskill.Plan"), which
/// from_python reports with the method's name.
template <class T>
T returned(const py::handle& value) {
  try {
    return value.cast<T>();
  } catch (const py::cast_error&) {
    throw py::type_error("returned " + std::string(Py_TYPE(value.ptr())->tp_name) + ", expected " +
                         python_name_of<T>::get());
  }
}

/// A Python object that C++ copies around (a callback in a std::function)
/// and destroys on threads without the GIL: the last copy releases it under
/// the GIL.
template <class T>
std::shared_ptr<T> held_under_gil(T object) {
  return std::shared_ptr<T>(new T(std::move(object)), [](T* p) {
    py::gil_scoped_acquire gil;
    delete p;
  });
}

/// A C++ owner for an object implemented in Python: the pointer stays valid
/// while the Python object lives, and the shared_ptr holds a reference to it
/// (released under the GIL).
template <class T>
std::shared_ptr<T> python_owned(py::handle object) {
  T* raw = object.cast<T*>();
  object.inc_ref();
  return std::shared_ptr<T>(raw, [object](T*) {
    py::gil_scoped_acquire gil;
    object.dec_ref();
  });
}

}  // namespace vireskill::python
