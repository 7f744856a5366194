// import chor: the library the CLI runs, from Python (issue 34). chor's
// errors become Python exceptions with the CLI's message: InputError (a file,
// line and field) and ParameterError, both ValueErrors.
#include <pybind11/pybind11.h>

#include "common/errors.hpp"
#include "python/bindings.hpp"

namespace py = pybind11;

PYBIND11_MODULE(_chor, m) {
  m.doc() = "chor's library: motion files, trained models, generation (see the chor package's docstring)";
  py::register_exception<chor::InputError>(m, "InputError", PyExc_ValueError).doc() =
      "Bad input: the message names the file, line and field, as the CLI prints it";
  py::register_exception<chor::ParameterError>(m, "ParameterError", PyExc_ValueError).doc() =
      "A bad argument or setting: the message names it";
  chor::python::bind_files(m);
  chor::python::bind_models(m);
}
