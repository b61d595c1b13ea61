// _strata.viewport_mesh: a layer mesh as the GPU layer view's indexed vertex buffer.
#include "binding.hpp"
#include "strata/viewport_mesh.hpp"

namespace strata::py {
namespace {

PyDoc_STRVAR(viewport_mesh_doc,
             "viewport_mesh(mesh, *, tangents=False) -> dict\n--\n\n"
             "The layer view's vertex and index buffers of a layer mesh (the dict of flat buffers that\n"
             "addon/bridge.py mesh_arrays builds), for gpu.types.GPUVertBuf and GPUIndexBuf: corners whose\n"
             "normal, UV (and with tangents=True, tangent) are equal share a vertex. Returns positions\n"
             "(float32 x 3), normals (x 3), uvs (x 2), tangents (x 4: xyz + bitangent sign; zeros unless\n"
             "tangents=True, which a normal map needs), vertex_count, indices (uint32, 3 per triangle,\n"
             "triangles grouped by material), has_uvs and materials: a list of (first_triangle,\n"
             "triangle_count) per material slot. Raises strata.Error naming the argument for bad buffers\n"
             "or indices.");

PyObject* material_ranges(const ViewportMesh& mesh) {
  PyObject* list = PyList_New(static_cast<Py_ssize_t>(mesh.material_first.size()));
  if (!list) return nullptr;
  for (std::size_t m = 0; m < mesh.material_first.size(); ++m) {
    PyObject* item = Py_BuildValue("(kk)", static_cast<unsigned long>(mesh.material_first[m]),
                                   static_cast<unsigned long>(mesh.material_count[m]));
    if (!item || PyList_SetItem(list, static_cast<Py_ssize_t>(m), item) < 0) {
      Py_DECREF(list);
      return nullptr;
    }
  }
  return list;
}

PyObject* viewport_mesh(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"mesh", "tangents", nullptr};
    PyObject *mapping = nullptr, *tangents_object = nullptr;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "O|$O:viewport_mesh", const_cast<char**>(keywords), &mapping,
                                     &tangents_object))
      return nullptr;
    bool tangents = false;
    if (tangents_object && !read_bool(module, tangents_object, "tangents", tangents)) return nullptr;
    MeshBuffers mesh;
    if (!parse_mesh(module, mapping, "mesh", mesh)) return nullptr;
    ViewportMesh built;
    const Status status = run_without_gil(nullptr, [&] { return build_viewport_mesh(mesh.view, tangents, built); });
    if (!status.ok()) return raise_status(module, status), nullptr;
    PyObject* result = PyDict_New();
    if (!result) return nullptr;
    const bool ok = set_item(result, "positions", vector_array(built.positions, "f")) &&
                    set_item(result, "normals", vector_array(built.normals, "f")) &&
                    set_item(result, "uvs", vector_array(built.uvs, "f")) &&
                    set_item(result, "tangents", vector_array(built.tangents, "f")) &&
                    set_item(result, "vertex_count", PyLong_FromSize_t(built.vertex_count())) &&
                    set_item(result, "indices", vector_array(built.indices, "I")) &&
                    set_item(result, "has_uvs", PyBool_FromLong(built.has_uvs)) &&
                    set_item(result, "materials", material_ranges(built));
    if (!ok) {
      Py_DECREF(result);
      return nullptr;
    }
    return result;
  });
}

PyMethodDef viewport_methods[] = {
    {"viewport_mesh", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)(void)>(viewport_mesh)),
     METH_VARARGS | METH_KEYWORDS, viewport_mesh_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_viewport_functions(PyObject* module) { return PyModule_AddFunctions(module, viewport_methods); }

}  // namespace strata::py
