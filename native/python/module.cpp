// The _strata module: multi-phase init, module state, heap types (CPython limited API 3.11).
#include "binding.hpp"

namespace strata::py {
namespace {

PyDoc_STRVAR(module_doc,
             "Strata's native core: mesh checks, the multi-layer renderer, print export.\n\n"
             "Inputs are buffer-protocol objects (array.array, bytearray, memoryview, numpy). Bad\n"
             "input raises strata.Error (a ValueError) with a message that names the argument.");

// --- strata.Progress: shared between a worker call and the thread that watches it

PyDoc_STRVAR(progress_doc,
             "Progress()\n--\n\n"
             "Progress of a long native call. Pass it as `progress=` to a long call made on a\n"
             "worker thread; read `fraction` from Blender's main thread and call `cancel()` on Esc.");

PyObject* progress_new(PyTypeObject* type, PyObject*, PyObject*) {
  allocfunc alloc = reinterpret_cast<allocfunc>(PyType_GetSlot(type, Py_tp_alloc));
  PyObject* self = alloc(type, 0);
  if (!self) return nullptr;
  new (&reinterpret_cast<ProgressObject*>(self)->progress) strata::Progress();
  return self;
}

void progress_dealloc(PyObject* self) {
  PyTypeObject* type = Py_TYPE(self);
  reinterpret_cast<ProgressObject*>(self)->progress.~Progress();
  freefunc free_slot = reinterpret_cast<freefunc>(PyType_GetSlot(type, Py_tp_free));
  free_slot(self);
  Py_DECREF(type);
}

PyObject* progress_fraction(PyObject* self, void*) {
  return PyFloat_FromDouble(reinterpret_cast<ProgressObject*>(self)->progress.fraction.load());
}

PyObject* progress_is_cancelled(PyObject* self, void*) {
  return PyBool_FromLong(reinterpret_cast<ProgressObject*>(self)->progress.cancel.load());
}

PyObject* progress_cancel(PyObject* self, PyObject*) {
  reinterpret_cast<ProgressObject*>(self)->progress.cancel.store(true);
  Py_RETURN_NONE;
}

PyGetSetDef progress_getset[] = {
    {"fraction", progress_fraction, nullptr, "Done so far, 0.0 to 1.0.", nullptr},
    {"cancelled", progress_is_cancelled, nullptr, "True once cancel() was called.", nullptr},
    {nullptr, nullptr, nullptr, nullptr, nullptr},
};

PyMethodDef progress_methods[] = {
    {"cancel", progress_cancel, METH_NOARGS, "Ask the running call to stop; it raises strata.Cancelled."},
    {nullptr, nullptr, 0, nullptr},
};

PyType_Slot progress_slots[] = {
    {Py_tp_doc, const_cast<char*>(progress_doc)},
    {Py_tp_new, reinterpret_cast<void*>(progress_new)},
    {Py_tp_dealloc, reinterpret_cast<void*>(progress_dealloc)},
    {Py_tp_getset, progress_getset},
    {Py_tp_methods, progress_methods},
    {0, nullptr},
};

PyType_Spec progress_spec = {"strata._strata.Progress", sizeof(ProgressObject), 0, Py_TPFLAGS_DEFAULT,
                             progress_slots};

// --- module

PyObject* build_flags() {
  PyObject* flags = PyDict_New();
  if (!flags) return nullptr;
  const bool ok = set_item(flags, "openimageio", PyBool_FromLong(1)) && set_item(flags, "cgal", PyBool_FromLong(1)) &&
                  set_item(flags, "zlib", PyBool_FromLong(1)) &&
#ifdef NDEBUG
                  set_item(flags, "debug", PyBool_FromLong(0)) &&
#else
                  set_item(flags, "debug", PyBool_FromLong(1)) &&
#endif
#if defined(__SANITIZE_ADDRESS__)
                  set_item(flags, "sanitizers", PyBool_FromLong(1)) &&
#else
                  set_item(flags, "sanitizers", PyBool_FromLong(0)) &&
#endif
                  set_item(flags, "limited_api", PyUnicode_FromString("3.11"));
  if (!ok) {
    Py_DECREF(flags);
    return nullptr;
  }
  return flags;
}

int module_exec(PyObject* module) {
  ModuleState* st = state(module);
  st->error = PyErr_NewExceptionWithDoc("strata._strata.Error",
                                        "Bad input or a failed native operation; the message says what.",
                                        PyExc_ValueError, nullptr);
  if (!st->error || PyModule_AddObjectRef(module, "Error", st->error) < 0) return -1;
  st->cancelled = PyErr_NewExceptionWithDoc("strata._strata.Cancelled", "The user cancelled a long operation.",
                                            st->error, nullptr);
  if (!st->cancelled || PyModule_AddObjectRef(module, "Cancelled", st->cancelled) < 0) return -1;
  st->progress_type = PyType_FromModuleAndSpec(module, &progress_spec, nullptr);
  if (!st->progress_type || PyModule_AddObjectRef(module, "Progress", st->progress_type) < 0) return -1;
  if (PyModule_AddStringConstant(module, "__version__", STRATA_VERSION) < 0) return -1;
  PyObject* flags = build_flags();
  if (!flags || PyModule_AddObject(module, "build_flags", flags) < 0) {
    Py_XDECREF(flags);
    return -1;
  }
  if (add_mesh_functions(module) < 0) return -1;
  if (add_rti_functions(module) < 0) return -1;
  if (add_volume_functions(module) < 0) return -1;
  if (add_render_functions(module) < 0) return -1;
  if (add_sample_functions(module) < 0) return -1;
  if (add_validate_functions(module) < 0) return -1;
  if (add_viewport_functions(module) < 0) return -1;
  if (add_export_functions(module) < 0) return -1;
  if (add_measure_functions(module) < 0) return -1;
  if (add_section_functions(module) < 0) return -1;
  strata::start_workers();  // threads born while memory is there (strata/workers.hpp)
  return 0;
}

int module_traverse(PyObject* module, visitproc visit, void* arg) {
  ModuleState* st = state(module);
  Py_VISIT(st->error);
  Py_VISIT(st->cancelled);
  Py_VISIT(st->progress_type);
  return 0;
}

int module_clear(PyObject* module) {
  ModuleState* st = state(module);
  Py_CLEAR(st->error);
  Py_CLEAR(st->cancelled);
  Py_CLEAR(st->progress_type);
  return 0;
}

void module_free(void* module) { module_clear(static_cast<PyObject*>(module)); }

PyModuleDef_Slot module_slots[] = {
    {Py_mod_exec, reinterpret_cast<void*>(module_exec)},
    {0, nullptr},
};

PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, "_strata", module_doc, sizeof(ModuleState), nullptr, module_slots,
    module_traverse,       module_clear, module_free,
};

}  // namespace
}  // namespace strata::py

extern "C" __attribute__((visibility("default"))) PyObject* PyInit__strata() {
  return PyModuleDef_Init(&strata::py::module_def);
}
