// _strata.mesh_check: the first entry point, and the pattern the others follow.
#include "binding.hpp"
#include "strata/mesh_prepare.hpp"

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
    const bool parsed = built && parse_mesh(module, mapping, "", mesh);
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

PyDoc_STRVAR(prepare_mesh_doc,
             "prepare_mesh(positions, loop_vertices, face_loop_starts, face_loop_totals, *, matrix=None,\n"
             "             face_materials=None, material_count=1, face_smooth=None, vertex_normals=None,\n"
             "             face_normals=None, corner_normals=None, normals=True) -> dict\n--\n\n"
             "Blender's polygon arrays (local space) -> world-space triangles for the other calls.\n\n"
             "positions/vertex_normals: float32 x 3 per vertex; loop_vertices: int32 per loop;\n"
             "face_loop_starts/totals/materials: int32 per face; face_smooth: uint8/int8 per face;\n"
             "face_normals: float32 x 3 per face; corner_normals: float32 x 3 per loop (Blender's own\n"
             "split normals; when given they are used as they are); matrix: 4x4, row by row (16 numbers,\n"
             "4 rows, a mathutils.Matrix or a float32 buffer).\n"
             "Returns positions, tri_vertices, tri_loops, tri_materials and (normals=True)\n"
             "loop_normals, all world space. Triangles and quads split exactly as Blender's loop\n"
             "triangles; a mirrored matrix keeps the winding counter-clockwise from outside.");

PyObject* prepare_mesh_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"positions",      "loop_vertices",  "face_loop_starts", "face_loop_totals",
                                     "matrix",         "face_materials", "material_count",   "face_smooth",
                                     "vertex_normals", "face_normals",   "corner_normals",   "normals",
                                     nullptr};
    PyObject *positions = nullptr, *loop_vertices = nullptr, *starts = nullptr, *totals = nullptr;
    PyObject *matrix = Py_None, *materials = Py_None, *smooth = Py_None, *vertex_normals = Py_None,
             *face_normals = Py_None, *corner_normals = Py_None, *material_count_object = nullptr,
             *normals_object = nullptr;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOOO|$OOOOOOOO:prepare_mesh", const_cast<char**>(keywords),
                                     &positions, &loop_vertices, &starts, &totals, &matrix, &materials,
                                     &material_count_object, &smooth, &vertex_normals, &face_normals,
                                     &corner_normals, &normals_object))
      return nullptr;
    int material_count = 1;
    bool normals = true;
    float world[16];
    if ((material_count_object &&
         !read_int(module, material_count_object, "material_count", material_count, 1, max_materials)) ||
        (normals_object && !read_bool(module, normals_object, "normals", normals)) ||
        (matrix != Py_None && !read_matrix(module, matrix, "matrix", world)))
      return nullptr;
    Buffer b_positions, b_loops, b_starts, b_totals, b_materials, b_smooth, b_vnormals, b_fnormals, b_cnormals;
    if (!b_positions.acquire(module, positions, "positions", Element::float32, 3) ||
        !b_loops.acquire(module, loop_vertices, "loop_vertices", Element::int32, 1) ||
        !b_starts.acquire(module, starts, "face_loop_starts", Element::int32, 1) ||
        !b_totals.acquire(module, totals, "face_loop_totals", Element::int32, 1))
      return nullptr;
    const std::size_t faces = b_starts.count();
    struct Optional {
      PyObject* object;
      Buffer* buffer;
      const char* name;
      Element element;
      int components;
      std::size_t expected;
    };
    const Optional optional[] = {
        {materials, &b_materials, "face_materials", Element::int32, 1, faces},
        {smooth, &b_smooth, "face_smooth", Element::uint8, 1, faces},
        {vertex_normals, &b_vnormals, "vertex_normals", Element::float32, 3, b_positions.count()},
        {face_normals, &b_fnormals, "face_normals", Element::float32, 3, faces},
        {corner_normals, &b_cnormals, "corner_normals", Element::float32, 3, b_loops.count()},
    };
    if (b_totals.count() != faces)
      return fail(module, "face_loop_totals", "has " + std::to_string(b_totals.count()) +
                                                  " faces but face_loop_starts has " + std::to_string(faces)),
             nullptr;
    for (const Optional& o : optional) {
      if (o.object == Py_None) continue;
      if (!o.buffer->acquire(module, o.object, o.name, o.element, o.components)) return nullptr;
      if (o.buffer->count() != o.expected)
        return fail(module, o.name, "has " + std::to_string(o.buffer->count()) + " elements but " +
                                        std::to_string(o.expected) + " are needed"),
               nullptr;
    }
    PolygonMeshView view;
    view.positions = b_positions.floats();
    view.vertex_count = b_positions.count();
    view.loop_vertices = b_loops.ints();
    view.loop_count = b_loops.count();
    view.face_loop_starts = b_starts.ints();
    view.face_loop_totals = b_totals.ints();
    view.face_count = faces;
    view.material_count = material_count;
    if (matrix != Py_None) view.matrix = world;
    if (b_materials.held()) view.face_materials = b_materials.ints();
    if (b_smooth.held()) view.face_smooth = b_smooth.bytes();
    if (b_vnormals.held()) view.vertex_normals = b_vnormals.floats();
    if (b_fnormals.held()) view.face_normals = b_fnormals.floats();
    if (b_cnormals.held()) view.corner_normals = b_cnormals.floats();

    PreparedMesh prepared;
    const Status status = run_without_gil(nullptr, [&] { return prepare_mesh(view, normals, prepared); });
    if (!status.ok()) {
      raise_status(module, status);
      return nullptr;
    }
    PyObject* result = PyDict_New();
    if (!result) return nullptr;
    bool ok = set_item(result, "positions", vector_array(prepared.positions, "f")) &&
              set_item(result, "tri_vertices", vector_array(prepared.tri_vertices, "i")) &&
              set_item(result, "tri_loops", vector_array(prepared.tri_loops, "i")) &&
              set_item(result, "tri_materials", vector_array(prepared.tri_materials, "i")) &&
              set_item(result, "material_count", PyLong_FromLong(material_count));
    if (ok && normals) ok = set_item(result, "loop_normals", vector_array(prepared.loop_normals, "f"));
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
    {"prepare_mesh", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(prepare_mesh_entry)),
     METH_VARARGS | METH_KEYWORDS, prepare_mesh_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_mesh_functions(PyObject* module) { return PyModule_AddFunctions(module, mesh_methods); }

}  // namespace strata::py
