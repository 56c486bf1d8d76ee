#pragma once
// Private: Python-implemented parts handed to C++ owners.
#include "python/src/bindings.hpp"
#include "vireskill/loop/trainer.hpp"

namespace vireskill::python {

/// A C++ EnvironmentFactory over a Python callable returning a
/// vireskill.Environment (a Python subclass or one of ours); each made
/// environment keeps its Python object alive.
loop::EnvironmentFactory environment_factory(py::object make);

}  // namespace vireskill::python
