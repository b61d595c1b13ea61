// _strata.viewport_corners: a layer mesh expanded per corner for the GPU layer view's batches.
#include "binding.hpp"
#include "strata/viewport_mesh.hpp"

namespace strata::py {
namespace {

PyDoc_STRVAR(viewport_corners_doc,
             "viewport_corners(mesh) -> dict\n--\n\n"
             "Expand a layer mesh (the dict of flat buffers that addon/bridge.py mesh_arrays builds)\n"
             "to one vertex per triangle corner, triangles grouped by material, for gpu.types.GPUVertBuf.\n"
             "Returns positions (float32 x 3), normals (x 3), uvs (x 2), tangents (x 4: xyz + bitangent\n"
             "sign), corner_count, has_uvs and materials: a list of (first_triangle, triangle_count)\n"
             "per material slot. Raises strata.Error naming the argument for bad buffers or indices.");

PyObject* material_ranges(const CornerMesh& mesh) {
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

PyObject* viewport_corners(PyObject* module, PyObject* args) {
  return guarded(module, [&]() -> PyObject* {
    PyObject* mapping = nullptr;
    if (!PyArg_ParseTuple(args, "O:viewport_corners", &mapping)) return nullptr;
    MeshBuffers mesh;
    if (!parse_mesh(module, mapping, "mesh", mesh)) return nullptr;
    CornerMesh corners;
    const Status status = run_without_gil(nullptr, [&] { return expand_corners(mesh.view, corners); });
    if (!status.ok()) return raise_status(module, status), nullptr;
    PyObject* result = PyDict_New();
    if (!result) return nullptr;
    const bool ok = set_item(result, "positions", vector_array(corners.positions, "f")) &&
                    set_item(result, "normals", vector_array(corners.normals, "f")) &&
                    set_item(result, "uvs", vector_array(corners.uvs, "f")) &&
                    set_item(result, "tangents", vector_array(corners.tangents, "f")) &&
                    set_item(result, "corner_count", PyLong_FromSize_t(corners.positions.size() / 3)) &&
                    set_item(result, "has_uvs", PyBool_FromLong(corners.has_uvs)) &&
                    set_item(result, "materials", material_ranges(corners));
    if (!ok) {
      Py_DECREF(result);
      return nullptr;
    }
    return result;
  });
}

PyMethodDef viewport_methods[] = {
    {"viewport_corners", viewport_corners, METH_VARARGS, viewport_corners_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_viewport_functions(PyObject* module) { return PyModule_AddFunctions(module, viewport_methods); }

}  // namespace strata::py
