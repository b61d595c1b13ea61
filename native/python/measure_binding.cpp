// _strata.measure_thickness, measure_change (one pair or several), measure_map_uvs.
#include <deque>
#include <vector>

#include "strata/limits.hpp"

#include "binding.hpp"
#include "strata/measure.hpp"

namespace strata::py {
namespace {

// the pairs of one call: the meshes' buffers (kept alive while measuring), the names and outputs
struct Pairs {
  std::deque<MeshBuffers> meshes;
  std::vector<MeasurePair> pairs;
  std::deque<std::vector<float>> values, along_normal;
};

// one pair's meshes and names; `to_key` is 'inner' or 'reference', `path` the pair's path in
// messages ("pairs[1]", or empty for a single pair's own arguments)
bool read_pair(PyObject* module, PyObject* mesh_object, PyObject* to_object, PyObject* mesh_name_object,
               PyObject* to_name_object, const char* to_key, const char* to_default, const std::string& path,
               Pairs& out) {
  const std::string prefix = path.empty() ? "" : path + ".";
  MeasurePair pair;
  pair.from_name = "mesh";
  pair.to_name = to_default;
  if ((mesh_name_object && !read_string(module, mesh_name_object, prefix + "mesh_name", pair.from_name)) ||
      (to_name_object && !read_string(module, to_name_object, prefix + to_key + "_name", pair.to_name)))
    return false;
  MeshBuffers& mesh = out.meshes.emplace_back();
  MeshBuffers& to = out.meshes.emplace_back();
  if (!parse_mesh(module, mesh_object, prefix + "mesh ('" + pair.from_name + "')", mesh) ||
      !parse_mesh(module, to_object, prefix + to_key + " ('" + pair.to_name + "')", to))
    return false;
  pair.from = mesh.view;
  pair.to = to.view;
  out.pairs.push_back(std::move(pair));
  return true;
}

// a list of pair dicts {'mesh', <to_key>, 'mesh_name', '<to_key>_name'}
bool read_pairs(PyObject* module, PyObject* list, const char* to_key, const char* to_default, Pairs& out) {
  std::size_t count = 0;
  if (!read_list(module, list, "pairs", max_render_layers, count, "pair dicts")) return false;
  const std::string to_name_key = std::string(to_key) + "_name";
  for (std::size_t i = 0; i < count; ++i) {
    PyObject* item = PySequence_GetItem(list, Py_ssize_t(i));  // the list keeps it alive too
    if (!item) return false;
    Py_DECREF(item);
    DictArgument pair;
    if (!pair.open(module, item, item_path("pairs", i), {"mesh", to_key, "mesh_name", to_name_key.c_str()}))
      return false;
    PyObject *mesh = pair.require("mesh"), *to = mesh ? pair.require(to_key) : nullptr;
    if (!mesh || !to ||
        !read_pair(module, mesh, to, pair.get("mesh_name"), pair.get(to_name_key.c_str()), to_key, to_default,
                   pair.path(), out))
      return false;
  }
  return true;
}

// measures the pairs without the GIL (the outputs allocated there)
Status measure_pairs(Pairs& in, bool thickness, PyObject* progress_object, Progress* progress) {
  return run_without_gil(progress_object == Py_None ? nullptr : progress_object, [&] {
    for (MeasurePair& pair : in.pairs) {
      pair.values = in.values.emplace_back(pair.from.vertex_count).data();
      if (thickness) pair.along_normal = in.along_normal.emplace_back(pair.from.vertex_count).data();
    }
    return thickness ? strata::measure_thickness(in.pairs.data(), in.pairs.size(), {}, progress)
                     : strata::measure_change(in.pairs.data(), in.pairs.size(), {}, progress);
  });
}

// a thickness pair's result dict
PyObject* thickness_result(const Pairs& in, std::size_t p) {
  PyObject* out = PyDict_New();
  if (!out) return nullptr;
  const bool ok = set_item(out, "closest", vector_array(in.values[p], "f")) &&
                  set_item(out, "along_normal", vector_array(in.along_normal[p], "f")) &&
                  set_item(out, "no_hit", PyLong_FromSize_t(in.pairs[p].no_hit));
  if (!ok) {
    Py_DECREF(out);
    return nullptr;
  }
  return out;
}

// the results of all pairs as a list
PyObject* results_list(const Pairs& in, bool thickness) {
  PyObject* list = PyList_New(Py_ssize_t(in.pairs.size()));
  if (!list) return nullptr;
  for (std::size_t p = 0; p < in.pairs.size(); ++p) {
    PyObject* item = thickness ? thickness_result(in, p) : vector_array(in.values[p], "f");
    if (!item || PyList_SetItem(list, Py_ssize_t(p), item) < 0) {
      Py_DECREF(list);
      return nullptr;
    }
  }
  return list;
}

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
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;
    Pairs pairs;
    if (!read_pair(module, mesh_object, inner_object, mesh_name_object, inner_name_object, "inner", "inner layer", "",
                   pairs))
      return nullptr;
    const Status status = measure_pairs(pairs, true, progress_object, progress);
    if (!status.ok()) return raise_status(module, status), nullptr;
    return thickness_result(pairs, 0);
  });
}

PyDoc_STRVAR(measure_thickness_pairs_doc,
             "measure_thickness_pairs(pairs, *, progress=None) -> list\n--\n\n"
             "measure_thickness of several pairs in one call: `pairs` is a list of dicts {'mesh', 'inner',\n"
             "'mesh_name', 'inner_name'} (the names optional), the result a list of measure_thickness's\n"
             "dicts in the same order, with the same values. The pairs' trees and normals are built side\n"
             "by side over the worker pool, then all their vertices are measured in one parallel loop.\n"
             "Refusals name the first pair at fault (\"pairs[1].inner ('Core')...\"); nothing is measured then.");

PyObject* measure_thickness_pairs_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"pairs", "progress", nullptr};
    PyObject *pairs_object = nullptr, *progress_object = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "O|$O:measure_thickness_pairs", const_cast<char**>(keywords),
                                     &pairs_object, &progress_object))
      return nullptr;
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;
    Pairs pairs;
    if (!read_pairs(module, pairs_object, "inner", "inner layer", pairs)) return nullptr;
    const Status status = measure_pairs(pairs, true, progress_object, progress);
    if (!status.ok()) return raise_status(module, status), nullptr;
    return results_list(pairs, true);
  });
}

PyDoc_STRVAR(measure_change_doc,
             "measure_change(mesh, reference, *, mesh_name='mesh', reference_name='reference', progress=None) -> array\n--\n\n"
             "Per vertex of `mesh` (a mesh dict, world space): the signed distance to the nearest point\n"
             "of `reference`'s surface in scene units, negative inside it (the side of the closest\n"
             "feature's angle-weighted pseudo-normal), as a float32 array.array. Refusals and progress\n"
             "as measure_thickness. The reference's tree and pseudo-normals are built side by side.");

PyObject* measure_change_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"mesh", "reference", "mesh_name", "reference_name", "progress", nullptr};
    PyObject *mesh_object = nullptr, *reference_object = nullptr, *mesh_name_object = nullptr,
             *reference_name_object = nullptr, *progress_object = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OO|$OOO:measure_change", const_cast<char**>(keywords),
                                     &mesh_object, &reference_object, &mesh_name_object, &reference_name_object,
                                     &progress_object))
      return nullptr;
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;
    Pairs pairs;
    if (!read_pair(module, mesh_object, reference_object, mesh_name_object, reference_name_object, "reference",
                   "reference", "", pairs))
      return nullptr;
    const Status status = measure_pairs(pairs, false, progress_object, progress);
    if (!status.ok()) return raise_status(module, status), nullptr;
    return vector_array(pairs.values[0], "f");
  });
}

PyDoc_STRVAR(measure_change_pairs_doc,
             "measure_change_pairs(pairs, *, progress=None) -> list\n--\n\n"
             "measure_change of several pairs in one call: `pairs` is a list of dicts {'mesh', 'reference',\n"
             "'mesh_name', 'reference_name'} (the names optional), the result a list of measure_change's\n"
             "arrays in the same order, with the same values; built and measured as\n"
             "measure_thickness_pairs.");

PyObject* measure_change_pairs_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"pairs", "progress", nullptr};
    PyObject *pairs_object = nullptr, *progress_object = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "O|$O:measure_change_pairs", const_cast<char**>(keywords),
                                     &pairs_object, &progress_object))
      return nullptr;
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;
    Pairs pairs;
    if (!read_pairs(module, pairs_object, "reference", "reference", pairs)) return nullptr;
    const Status status = measure_pairs(pairs, false, progress_object, progress);
    if (!status.ok()) return raise_status(module, status), nullptr;
    return results_list(pairs, false);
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
    {"measure_thickness_pairs", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(measure_thickness_pairs_entry)),
     METH_VARARGS | METH_KEYWORDS, measure_thickness_pairs_doc},
    {"measure_change", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(measure_change_entry)),
     METH_VARARGS | METH_KEYWORDS, measure_change_doc},
    {"measure_change_pairs", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(measure_change_pairs_entry)),
     METH_VARARGS | METH_KEYWORDS, measure_change_pairs_doc},
    {"measure_map_uvs", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(measure_map_uvs_entry)),
     METH_VARARGS | METH_KEYWORDS, measure_map_uvs_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_measure_functions(PyObject* module) {
  return PyModule_AddFunctions(module, measure_methods);
}

}  // namespace strata::py
