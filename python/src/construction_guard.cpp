// Every bound class is safe against construction done by halves.
//
// pybind11 (3.1) lets Python create an instance with `Cls.__new__(Cls)` and never run the C++
// constructor: its methods then read uninitialised memory (a Controller's `dofs` is garbage, its
// `param_names` hangs). And a second `obj.__init__(...)` on a built instance is silently ignored by
// pybind11's dispatcher, so a user who re-configures that way keeps the old configuration.
//
// guard_construction() walks the module once, after every class is bound, and for each class:
//   - gives it a metaclass whose __call__ (the normal `Cls(...)` path) marks the thread as
//     constructing, and a __new__ that refuses to run unless that mark is set;
//   - wraps its __init__ so that a second call on a built instance raises instead of being ignored.
// Instances that C++ returns (copies, results) are made by pybind11 without __new__ or __init__ and
// are not affected.
#include <pybind11/pybind11.h>

#include <string>

namespace py = pybind11;

namespace {

thread_local int constructing = 0;  // > 0 inside Cls(...) on this thread

PyTypeObject* pybind11_metaclass() { return py::detail::get_internals().default_metaclass; }

// tp_call of the guarded metaclass: Cls(...) as pybind11 does it, with the construction mark set.
PyObject* guarded_call(PyObject* type, PyObject* args, PyObject* kwargs) {
  ++constructing;
  PyObject* result = pybind11_metaclass()->tp_call(type, args, kwargs);
  --constructing;
  return result;
}

// The metaclass: pybind11's own, with guarded_call. Same instance layout, so an existing class can
// take it by assigning __class__.
py::handle guarded_metaclass() {
  static PyType_Slot slots[] = {{Py_tp_call, reinterpret_cast<void*>(&guarded_call)}, {0, nullptr}};
  static PyType_Spec spec = {"skyreach._core.guarded_type", 0, 0, Py_TPFLAGS_DEFAULT, slots};
  py::tuple bases = py::make_tuple(py::handle(reinterpret_cast<PyObject*>(pybind11_metaclass())));
  PyObject* meta = PyType_FromSpecWithBases(&spec, bases.ptr());
  if (meta == nullptr) throw py::error_already_set();
  return meta;  // one reference kept for the life of the process, as for any module-level type
}

bool is_built(py::handle self) {
  auto* inst = reinterpret_cast<py::detail::instance*>(self.ptr());
  for (const auto& vh : py::detail::values_and_holders(inst))
    if (!vh.holder_constructed()) return false;
  return true;
}

std::string class_name(py::handle cls) { return py::str(cls.attr("__qualname__")); }

void guard_class(py::handle cls, py::handle meta) {
  const std::string name = class_name(cls);
  cls.attr("__class__") = meta;

  cls.attr("__new__") = py::staticmethod(py::cpp_function(
      [name](py::handle type, py::args args, py::kwargs kwargs) -> py::object {
        if (constructing == 0)
          throw py::type_error(name + ".__new__() alone would leave the C++ object unbuilt; create it with " + name +
                               "(...) instead");
        auto* base = reinterpret_cast<PyTypeObject*>(py::detail::get_internals().instance_base);
        PyObject* obj = base->tp_new(reinterpret_cast<PyTypeObject*>(type.ptr()), args.ptr(), kwargs.ptr());
        if (obj == nullptr) throw py::error_already_set();
        return py::reinterpret_steal<py::object>(obj);
      },
      py::name("__new__")));

  py::object init = cls.attr("__init__");
  cls.attr("__init__") = py::cpp_function(
      [name, init](py::handle self, py::args args, py::kwargs kwargs) {
        if (is_built(self))
          throw py::type_error(name + ".__init__() on an object that is already built would be ignored; create a new " +
                               name + "(...) instead");
        init(self, *args, **kwargs);
      },
      // Not named "__init__": pybind11 would treat a function of that name as a constructor and skip it
      // on a built instance, which is the very thing this wrapper reports.
      py::name("guarded_init"), py::is_method(cls), py::doc(py::str(init.attr("__doc__")).cast<std::string>().c_str()));
}

void guard_scope(py::handle scope, py::handle meta) {
  const py::dict attrs = scope.attr("__dict__");
  for (const auto& item : attrs) {
    py::handle value = item.second;
    if (PyModule_Check(value.ptr())) {
      guard_scope(value, meta);
    } else if (PyType_Check(value.ptr()) && Py_TYPE(value.ptr()) == pybind11_metaclass()) {
      guard_class(value, meta);
      guard_scope(value, meta);  // nested classes
    }
  }
}

}  // namespace

// Called once, last, from the module's init.
void guard_construction(py::module_& m) { guard_scope(m, guarded_metaclass()); }
