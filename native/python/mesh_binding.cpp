// _strata.mesh_check: the first entry point, and the pattern the others follow.
#include "binding.hpp"

namespace strata::py {
namespace {

PyDoc_STRVAR(mesh_check_doc,
             "mesh_check(positions, tri_vertices, *, tri_loops=None, loop_uvs=None, loop_normals=None,\n"
             "           loop_tangents=None, tri_materials=None, material_count=0) -> dict\n--\n\n"
             "Validate a mesh given as flat buffers and measure it.\n\n"
             "positions: float32 x 3 per vertex; tri_vertices: int32 x 3 per triangle; tri_loops:\n"
             "int32 x 3 per triangle (corner -> loop); loop_uvs/normals/tangents: float32 x 2/3/4 per\n"
             "loop; tri_materials: int32 per triangle. Returns vertex/triangle/loop counts, bbox_min,\n"
             "bbox_max, degenerate_triangles, non_finite_values and has_* flags. Raises strata.Error\n"
             "naming the argument for a wrong dtype, shape, length or index.");

PyObject* mesh_check(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"positions",     "tri_vertices",  "tri_loops",      "loop_uvs", "loop_normals",
                                     "loop_tangents", "tri_materials", "material_count", nullptr};
    PyObject *positions = nullptr, *tri_vertices = nullptr, *tri_loops = Py_None, *uvs = Py_None,
             *normals = Py_None, *tangents = Py_None, *materials = Py_None, *material_count = nullptr;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OO|$OOOOOO:mesh_check", const_cast<char**>(keywords),
                                     &positions, &tri_vertices, &tri_loops, &uvs, &normals, &tangents, &materials,
                                     &material_count))
      return nullptr;
    PyObject* mapping = PyDict_New();
    if (!mapping) return nullptr;
    const bool built = PyDict_SetItemString(mapping, "positions", positions) == 0 &&
                       PyDict_SetItemString(mapping, "tri_vertices", tri_vertices) == 0 &&
                       PyDict_SetItemString(mapping, "tri_loops", tri_loops) == 0 &&
                       PyDict_SetItemString(mapping, "loop_uvs", uvs) == 0 &&
                       PyDict_SetItemString(mapping, "loop_normals", normals) == 0 &&
                       PyDict_SetItemString(mapping, "loop_tangents", tangents) == 0 &&
                       PyDict_SetItemString(mapping, "tri_materials", materials) == 0 &&
                       (!material_count || PyDict_SetItemString(mapping, "material_count", material_count) == 0);
    MeshBuffers mesh;
    const bool parsed = built && parse_mesh(module, mapping, "mesh", mesh);
    Py_DECREF(mapping);
    if (!parsed) return nullptr;

    MeshCheck check;
    const Status status = run_without_gil(nullptr, [&] { return check_mesh(mesh.view, check); });
    if (!status.ok()) {
      raise_status(module, status);
      return nullptr;
    }
    PyObject* result = PyDict_New();
    if (!result) return nullptr;
    const bool ok = set_item(result, "vertex_count", PyLong_FromSize_t(check.vertex_count)) &&
                    set_item(result, "triangle_count", PyLong_FromSize_t(check.triangle_count)) &&
                    set_item(result, "loop_count", PyLong_FromSize_t(check.loop_count)) &&
                    set_item(result, "degenerate_triangles", PyLong_FromSize_t(check.degenerate_triangles)) &&
                    set_item(result, "non_finite_values", PyLong_FromSize_t(check.non_finite_values)) &&
                    set_item(result, "bbox_min", float_tuple(check.bbox_min.data(), 3)) &&
                    set_item(result, "bbox_max", float_tuple(check.bbox_max.data(), 3)) &&
                    set_item(result, "has_uvs", PyBool_FromLong(check.has_uvs)) &&
                    set_item(result, "has_normals", PyBool_FromLong(check.has_normals)) &&
                    set_item(result, "has_tangents", PyBool_FromLong(check.has_tangents)) &&
                    set_item(result, "has_materials", PyBool_FromLong(check.has_materials));
    if (!ok) {
      Py_DECREF(result);
      return nullptr;
    }
    return result;
  });
}

PyMethodDef mesh_methods[] = {
    {"mesh_check", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(mesh_check)),
     METH_VARARGS | METH_KEYWORDS, mesh_check_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_mesh_functions(PyObject* module) { return PyModule_AddFunctions(module, mesh_methods); }

}  // namespace strata::py
