// _strata.measure_thickness, measure_change, measure_map_uvs.
#include <vector>

#include "binding.hpp"
#include "strata/measure.hpp"

namespace strata::py {
namespace {

PyDoc_STRVAR(measure_thickness_doc,
             "measure_thickness(mesh, inner, *, mesh_name='mesh', inner_name='inner layer', progress=None) -> dict\n--\n\n"
             "Per vertex of `mesh` (a mesh dict, world space): 'closest', the unsigned distance to the\n"
             "nearest point of `inner`'s surface, and 'along_normal', the distance along the inward\n"
             "vertex normal to the first hit on `inner` (NaN where the ray hits nothing), both float32\n"
             "array.array of one value per vertex, in scene units; 'no_hit' counts the NaNs. The names\n"
             "appear in the messages of strata.Error (a mesh with no vertices, a non-finite position, an\n"
             "inner mesh without a triangle of non-zero area). Releases the GIL; pass a strata.Progress to\n"
             "watch it from another thread and cancel (raises strata.Cancelled).");

PyObject* measure_thickness_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"mesh", "inner", "mesh_name", "inner_name", "progress", nullptr};
    PyObject *mesh_object = nullptr, *inner_object = nullptr, *mesh_name_object = nullptr, *inner_name_object = nullptr,
             *progress_object = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OO|$OOO:measure_thickness", const_cast<char**>(keywords),
                                     &mesh_object, &inner_object, &mesh_name_object, &inner_name_object,
                                     &progress_object))
      return nullptr;
    std::string mesh_name = "mesh", inner_name = "inner layer";
    if ((mesh_name_object && !read_string(module, mesh_name_object, "mesh_name", mesh_name)) ||
        (inner_name_object && !read_string(module, inner_name_object, "inner_name", inner_name)))
      return nullptr;
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;
    MeshBuffers mesh, inner;
    if (!parse_mesh(module, mesh_object, "mesh ('" + mesh_name + "')", mesh) ||
        !parse_mesh(module, inner_object, "inner ('" + inner_name + "')", inner))
      return nullptr;
    MeasureOptions options;
    options.from_name = mesh_name;
    options.to_name = inner_name;
    std::vector<float> closest, along_normal;
    ThicknessResult result;
    const Status status = run_without_gil(progress_object == Py_None ? nullptr : progress_object, [&] {
      closest.resize(mesh.view.vertex_count);
      along_normal.resize(mesh.view.vertex_count);
      return strata::measure_thickness(mesh.view, inner.view, closest.data(), along_normal.data(), result, options,
                                       progress);
    });
    if (!status.ok()) return raise_status(module, status), nullptr;
    PyObject* out = PyDict_New();
    if (!out) return nullptr;
    const bool ok = set_item(out, "closest", vector_array(closest, "f")) &&
                    set_item(out, "along_normal", vector_array(along_normal, "f")) &&
                    set_item(out, "no_hit", PyLong_FromSize_t(result.no_hit));
    if (!ok) {
      Py_DECREF(out);
      return nullptr;
    }
    return out;
  });
}

PyDoc_STRVAR(measure_change_doc,
             "measure_change(mesh, reference, *, mesh_name='mesh', reference_name='reference', progress=None) -> array\n--\n\n"
             "Per vertex of `mesh` (a mesh dict, world space): the signed distance to the nearest point\n"
             "of `reference`'s surface in scene units, negative inside it (the side of the closest\n"
             "feature's angle-weighted pseudo-normal), as a float32 array.array. Refusals and progress\n"
             "as measure_thickness.");

PyObject* measure_change_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"mesh", "reference", "mesh_name", "reference_name", "progress", nullptr};
    PyObject *mesh_object = nullptr, *reference_object = nullptr, *mesh_name_object = nullptr,
             *reference_name_object = nullptr, *progress_object = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OO|$OOO:measure_change", const_cast<char**>(keywords),
                                     &mesh_object, &reference_object, &mesh_name_object, &reference_name_object,
                                     &progress_object))
      return nullptr;
    std::string mesh_name = "mesh", reference_name = "reference";
    if ((mesh_name_object && !read_string(module, mesh_name_object, "mesh_name", mesh_name)) ||
        (reference_name_object && !read_string(module, reference_name_object, "reference_name", reference_name)))
      return nullptr;
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;
    MeshBuffers mesh, reference;
    if (!parse_mesh(module, mesh_object, "mesh ('" + mesh_name + "')", mesh) ||
        !parse_mesh(module, reference_object, "reference ('" + reference_name + "')", reference))
      return nullptr;
    MeasureOptions options;
    options.from_name = mesh_name;
    options.to_name = reference_name;
    std::vector<float> distances;
    const Status status = run_without_gil(progress_object == Py_None ? nullptr : progress_object, [&] {
      distances.resize(mesh.view.vertex_count);
      return strata::measure_change(mesh.view, reference.view, distances.data(), options, progress);
    });
    if (!status.ok()) return raise_status(module, status), nullptr;
    return vector_array(distances, "f");
  });
}

PyDoc_STRVAR(measure_map_uvs_doc,
             "measure_map_uvs(values, loop_vertices, lo, hi, map_width) -> array\n--\n\n"
             "Colour-map coordinates of per-vertex `values` (float32, NaN: no value) for each loop of\n"
             "`loop_vertices` (int32 vertex index per loop): u the texel centre of (value - lo) / (hi - lo)\n"
             "clamped to [0, 1] on a map `map_width` texels wide, v 0.25 (row 0; 0.75, row 1, for NaN).\n"
             "Returns float32 array.array of 2 per loop.");

PyObject* measure_map_uvs_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"values", "loop_vertices", "lo", "hi", "map_width", nullptr};
    PyObject *values_object = nullptr, *loops_object = nullptr, *lo_object = nullptr, *hi_object = nullptr,
             *width_object = nullptr;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOOOO:measure_map_uvs", const_cast<char**>(keywords),
                                     &values_object, &loops_object, &lo_object, &hi_object, &width_object))
      return nullptr;
    double lo = 0.0, hi = 1.0;
    int map_width = 0;
    if (!read_number(module, lo_object, "lo", lo) || !read_number(module, hi_object, "hi", hi) ||
        !read_int(module, width_object, "map_width", map_width, 2, 65536))
      return nullptr;
    if (!(hi > lo)) return fail(module, "hi", "must be greater than lo"), nullptr;
    Buffer values, loops;
    if (!values.acquire(module, values_object, "values", Element::float32, 1) ||
        !loops.acquire(module, loops_object, "loop_vertices", Element::int32, 1))
      return nullptr;
    for (std::size_t l = 0; l < loops.count(); ++l) {
      const int32_t v = loops.ints()[l];
      if (v < 0 || static_cast<std::size_t>(v) >= values.count())
        return fail(module, item_path("loop_vertices", l), "is " + std::to_string(v) + " but values has " +
                                                               std::to_string(values.count()) + " vertices"),
               nullptr;
    }
    std::vector<float> uv(loops.count() * 2);
    measure_map_uvs(values.floats(), values.count(), loops.ints(), loops.count(), float(lo), float(hi), map_width,
                    uv.data());
    return vector_array(uv, "f");
  });
}

PyMethodDef measure_methods[] = {
    {"measure_thickness", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(measure_thickness_entry)),
     METH_VARARGS | METH_KEYWORDS, measure_thickness_doc},
    {"measure_change", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(measure_change_entry)),
     METH_VARARGS | METH_KEYWORDS, measure_change_doc},
    {"measure_map_uvs", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(measure_map_uvs_entry)),
     METH_VARARGS | METH_KEYWORDS, measure_map_uvs_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_measure_functions(PyObject* module) {
  return PyModule_AddFunctions(module, measure_methods);
}

}  // namespace strata::py
