// _strata.validate_layers, nesting_order, height_to_normal, height_file_to_normal.
#include <cmath>
#include <memory>

#include "binding.hpp"
#include "strata/height_to_normal.hpp"
#include "strata/image_io.hpp"
#include "strata/validate.hpp"

namespace strata::py {
namespace {

const char* orientation_name(Orientation o) {
  switch (o) {
    case Orientation::outward:
      return "OUTWARD";
    case Orientation::inward:
      return "INWARD";
    case Orientation::unknown:
      break;
  }
  return "UNKNOWN";
}

const char* nesting_name(Nesting n) {
  switch (n) {
    case Nesting::inside:
      return "INSIDE";
    case Nesting::not_inside:
      return "NOT_INSIDE";
    case Nesting::unknown:
      break;
  }
  return "UNKNOWN";
}

// a sequence of mesh dicts -> parsed buffers, named "layer <i>" (or `label` <i>) in messages
bool parse_mesh_list(PyObject* module, PyObject* sequence, const char* argument, const char* label,
                     std::vector<std::unique_ptr<MeshBuffers>>& out, std::vector<MeshView>& views) {
  if (!PySequence_Check(sequence) || PyUnicode_Check(sequence) || PyDict_Check(sequence)) {
    PyErr_Format(state(module)->error, "%s must be a list of mesh dicts", argument);
    return false;
  }
  const Py_ssize_t count = PySequence_Size(sequence);
  if (count < 0) return false;
  if (count > 4096) {
    PyErr_Format(state(module)->error, "%s has %zd meshes; at most 4096 are accepted", argument, count);
    return false;
  }
  for (Py_ssize_t i = 0; i < count; ++i) {
    PyObject* item = PySequence_GetItem(sequence, i);
    if (!item) return false;
    auto buffers = std::make_unique<MeshBuffers>();
    const bool ok = parse_mesh(module, item, std::string(label) + " " + std::to_string(i), *buffers);
    Py_DECREF(item);  // the buffers hold what they borrow
    if (!ok) return false;
    views.push_back(buffers->view);
    out.push_back(std::move(buffers));
  }
  return true;
}

PyObject* layer_dict(const LayerValidation& r) {
  PyObject* d = PyDict_New();
  if (!d) return nullptr;
  const bool ok = set_item(d, "vertex_count", PyLong_FromSize_t(r.vertex_count)) &&
                  set_item(d, "triangle_count", PyLong_FromSize_t(r.triangle_count)) &&
                  set_item(d, "degenerate_triangles", PyLong_FromSize_t(r.degenerate_triangles)) &&
                  set_item(d, "border_edges", PyLong_FromSize_t(r.border_edges)) &&
                  set_item(d, "non_manifold_edges", PyLong_FromSize_t(r.non_manifold_edges)) &&
                  set_item(d, "non_manifold_vertices", PyLong_FromSize_t(r.non_manifold_vertices)) &&
                  set_item(d, "inconsistent_edges", PyLong_FromSize_t(r.inconsistent_edges)) &&
                  set_item(d, "components", PyLong_FromSize_t(r.components)) &&
                  set_item(d, "closed", PyBool_FromLong(r.closed)) &&
                  set_item(d, "manifold", PyBool_FromLong(r.manifold)) &&
                  set_item(d, "orientation", PyUnicode_FromString(orientation_name(r.orientation))) &&
                  set_item(d, "volume", PyFloat_FromDouble(r.volume)) &&
                  set_item(d, "self_intersections", PyLong_FromSize_t(r.self_intersections)) &&
                  set_item(d, "self_intersections_complete", PyBool_FromLong(r.self_intersections_complete)) &&
                  set_item(d, "ok", PyBool_FromLong(r.ok()));
  if (!ok) {
    Py_DECREF(d);
    return nullptr;
  }
  return d;
}

PyObject* pair_dict(const PairValidation& p) {
  PyObject* d = PyDict_New();
  if (!d) return nullptr;
  const bool ok = set_item(d, "outer", PyLong_FromSize_t(p.outer)) &&
                  set_item(d, "inner", PyLong_FromSize_t(p.inner)) &&
                  set_item(d, "intersections", PyLong_FromSize_t(p.intersections)) &&
                  set_item(d, "intersections_complete", PyBool_FromLong(p.intersections_complete)) &&
                  set_item(d, "nesting", PyUnicode_FromString(nesting_name(p.nesting))) &&
                  set_item(d, "components_outside", PyLong_FromSize_t(p.components_outside));
  if (!ok) {
    Py_DECREF(d);
    return nullptr;
  }
  return d;
}

template <class T, class F>
PyObject* list_of(const std::vector<T>& values, F&& convert) {
  PyObject* list = PyList_New(0);
  if (!list) return nullptr;
  for (const T& v : values) {
    PyObject* item = convert(v);
    if (!item || PyList_Append(list, item) < 0) {
      Py_XDECREF(item);
      Py_DECREF(list);
      return nullptr;
    }
    Py_DECREF(item);
  }
  return list;
}

PyDoc_STRVAR(validate_layers_doc,
             "validate_layers(layers, *, max_pairs=10000, time_budget=20.0, threads=0, progress=None) -> dict\n--\n\n"
             "Validate a layer set, outermost first. `layers` is a list of mesh dicts (the keys of\n"
             "mesh_check: positions, tri_vertices, ...), in world space. Returns {'layers': [...],\n"
             "'pairs': [...], 'ok': bool}. Per layer: vertex_count (welded), triangle_count,\n"
             "degenerate_triangles, border_edges, non_manifold_edges, non_manifold_vertices,\n"
             "inconsistent_edges, components, closed, manifold, orientation ('OUTWARD', 'INWARD',\n"
             "'UNKNOWN'), volume, self_intersections, self_intersections_complete, ok. Per consecutive\n"
             "pair (outer, inner): intersections, intersections_complete, nesting ('INSIDE',\n"
             "'NOT_INSIDE', 'UNKNOWN'), components_outside. Intersection counts stop at `max_pairs` or\n"
             "after `time_budget` seconds each (then *_complete is False). Releases the GIL; pass a\n"
             "strata.Progress to watch it from another thread and cancel (raises strata.Cancelled).\n"
             "threads: layers (and pairs) checked at once; 0 = one per core.");

PyObject* validate_layers(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"layers", "max_pairs", "time_budget", "threads", "progress", nullptr};
    PyObject* sequence = nullptr;
    PyObject* progress_object = Py_None;
    Py_ssize_t max_pairs = 10000;
    double time_budget = 20.0;
    int threads = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "O|$ndiO:validate_layers", const_cast<char**>(keywords), &sequence,
                                     &max_pairs, &time_budget, &threads, &progress_object))
      return nullptr;
    if (threads < 0) return raise_error(module, "threads must be 0 (all cores) or more"), nullptr;
    if (max_pairs < 1) return raise_error(module, "max_pairs must be at least 1"), nullptr;
    if (!(time_budget > 0.0) || time_budget > 86400.0)
      return raise_error(module, "time_budget must be between 0 and 86400 seconds"), nullptr;
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;
    std::vector<std::unique_ptr<MeshBuffers>> buffers;
    std::vector<MeshView> views;
    if (!parse_mesh_list(module, sequence, "layers", "layer", buffers, views)) return nullptr;
    ValidateOptions options;
    options.max_pairs = static_cast<std::size_t>(max_pairs);
    options.time_budget_seconds = time_budget;
    options.threads = static_cast<unsigned>(threads);
    ValidationReport report;
    const Status status = run_without_gil(progress_object == Py_None ? nullptr : progress_object, [&] {
      return strata::validate_layers(views.data(), views.size(), options, report, progress);
    });
    if (!status.ok()) return raise_status(module, status), nullptr;
    PyObject* result = PyDict_New();
    if (!result) return nullptr;
    const bool ok = set_item(result, "layers", list_of(report.layers, layer_dict)) &&
                    set_item(result, "pairs", list_of(report.pairs, pair_dict)) &&
                    set_item(result, "ok", PyBool_FromLong(report.ok()));
    if (!ok) {
      Py_DECREF(result);
      return nullptr;
    }
    return result;
  });
}

PyDoc_STRVAR(nesting_order_doc,
             "nesting_order(meshes, *, progress=None) -> dict\n--\n\n"
             "Order meshes outermost first by nesting: a mesh's depth is the number of other closed\n"
             "meshes that contain it (CGAL Side_of_triangle_mesh on a few of its vertices); ties by\n"
             "bounding-box volume. Returns {'order': [indices], 'open': [indices of meshes that are not\n"
             "closed manifold meshes, whose place rests on bounding volume only]}.");

PyObject* nesting_order(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"meshes", "progress", nullptr};
    PyObject* sequence = nullptr;
    PyObject* progress_object = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "O|$O:nesting_order", const_cast<char**>(keywords), &sequence,
                                     &progress_object))
      return nullptr;
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;
    std::vector<std::unique_ptr<MeshBuffers>> buffers;
    std::vector<MeshView> views;
    if (!parse_mesh_list(module, sequence, "meshes", "mesh", buffers, views)) return nullptr;
    std::vector<std::size_t> order, open;
    const Status status = run_without_gil(progress_object == Py_None ? nullptr : progress_object, [&] {
      return strata::nesting_order(views.data(), views.size(), order, open, progress);
    });
    if (!status.ok()) return raise_status(module, status), nullptr;
    auto index = [](std::size_t i) { return PyLong_FromSize_t(i); };
    PyObject* result = PyDict_New();
    if (!result) return nullptr;
    if (!set_item(result, "order", list_of(order, index)) || !set_item(result, "open", list_of(open, index))) {
      Py_DECREF(result);
      return nullptr;
    }
    return result;
  });
}

bool check_scale(PyObject* module, double value, const char* name) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    PyErr_Format(state(module)->error, "%s must be a positive number", name);
    return false;
  }
  return true;
}

PyObject* normal_result(PyObject* module, const std::vector<float>& rgba, int width, int height) {
  (void)module;
  PyObject* result = PyDict_New();
  if (!result) return nullptr;
  const bool ok = set_item(result, "pixels", vector_array(rgba, "f")) &&
                  set_item(result, "width", PyLong_FromLong(width)) &&
                  set_item(result, "height", PyLong_FromLong(height));
  if (!ok) {
    Py_DECREF(result);
    return nullptr;
  }
  return result;
}

PyDoc_STRVAR(
    height_to_normal_doc,
    "height_to_normal(pixels, width, height, *, size_u, size_v, height_scale=1.0, strength=1.0) -> dict\n--\n\n"
    "Tangent-space normal map from a height map given as Blender image pixels (float32 RGBA,\n"
    "bottom row first; the red channel is the height). The map spans size_u x size_v on the\n"
    "surface and a pixel value of 1.0 is `height_scale` high, in the same unit (e.g. mm).\n"
    "`strength` scales the relief. Returns {'pixels': float32 RGBA array.array, 'width', 'height'}\n"
    "with (n + 1) / 2 in RGB: +X along U, +Y along V (Blender's Normal Map node).");

PyObject* height_to_normal_entry(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"pixels", "width",        "height",   "size_u",
                                     "size_v", "height_scale", "strength", nullptr};
    PyObject* pixels_object = nullptr;
    int width = 0, height = 0;
    double size_u = 0, size_v = 0, height_scale = 1.0, strength = 1.0;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "Oii|$dddd:height_to_normal", const_cast<char**>(keywords),
                                     &pixels_object, &width, &height, &size_u, &size_v, &height_scale, &strength))
      return nullptr;
    if (!check_scale(module, size_u, "size_u") || !check_scale(module, size_v, "size_v") ||
        !check_scale(module, height_scale, "height_scale"))
      return nullptr;
    const Status size = check_image_size(width, height, "height map");
    if (!size.ok()) return raise_status(module, size), nullptr;
    Buffer pixels;
    if (!pixels.acquire(module, pixels_object, "pixels", Element::float32, 4)) return nullptr;
    if (pixels.count() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
      PyErr_Format(state(module)->error, "pixels has %zu RGBA pixels but width x height is %d x %d", pixels.count(),
                   width, height);
      return nullptr;
    }
    std::vector<float> rgba;
    const Status status = run_without_gil(nullptr, [&] {
      std::vector<float> heights(pixels.count());
      for (std::size_t i = 0; i < heights.size(); ++i)
        heights[i] = static_cast<float>(pixels.floats()[4 * i] * height_scale);
      return strata::height_to_normal(heights.data(), width, height, size_u / width, size_v / height, strength, rgba);
    });
    if (!status.ok()) return raise_status(module, status), nullptr;
    return normal_result(module, rgba, width, height);
  });
}

PyDoc_STRVAR(height_file_to_normal_doc,
             "height_file_to_normal(path, *, size_u, size_v, height_scale=1.0, strength=1.0) -> dict\n--\n\n"
             "Read a height map file through OpenImageIO (first channel; 8/16-bit values as 0..1, float\n"
             "files as stored) and convert it like height_to_normal. The result also has\n"
             "'bits_per_channel' (of the file). Raises strata.Error naming the file when it cannot be\n"
             "read.");

PyObject* height_file_to_normal(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"path", "size_u", "size_v", "height_scale", "strength", nullptr};
    const char* path = nullptr;
    double size_u = 0, size_v = 0, height_scale = 1.0, strength = 1.0;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "s|$dddd:height_file_to_normal", const_cast<char**>(keywords), &path,
                                     &size_u, &size_v, &height_scale, &strength))
      return nullptr;
    if (!check_scale(module, size_u, "size_u") || !check_scale(module, size_v, "size_v") ||
        !check_scale(module, height_scale, "height_scale"))
      return nullptr;
    const std::string file = path;
    ImageFile image;
    std::vector<float> rgba;
    const Status status = run_without_gil(nullptr, [&]() -> Status {
      STRATA_TRY(read_image(file, image));
      std::vector<float> heights(static_cast<std::size_t>(image.width) * image.height);
      for (std::size_t i = 0; i < heights.size(); ++i)
        heights[i] = static_cast<float>(image.rgba[4 * i] * height_scale);
      image.rgba.clear();
      image.rgba.shrink_to_fit();
      return strata::height_to_normal(heights.data(), image.width, image.height, size_u / image.width,
                                      size_v / image.height, strength, rgba);
    });
    if (!status.ok()) return raise_status(module, status), nullptr;
    PyObject* result = normal_result(module, rgba, image.width, image.height);
    if (!result) return nullptr;
    if (!set_item(result, "bits_per_channel", PyLong_FromLong(image.bits_per_channel))) {
      Py_DECREF(result);
      return nullptr;
    }
    return result;
  });
}

PyMethodDef validate_methods[] = {
    {"validate_layers", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(validate_layers)),
     METH_VARARGS | METH_KEYWORDS, validate_layers_doc},
    {"nesting_order", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(nesting_order)),
     METH_VARARGS | METH_KEYWORDS, nesting_order_doc},
    {"height_to_normal", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(height_to_normal_entry)),
     METH_VARARGS | METH_KEYWORDS, height_to_normal_doc},
    {"height_file_to_normal", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(height_file_to_normal)),
     METH_VARARGS | METH_KEYWORDS, height_file_to_normal_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_validate_functions(PyObject* module) {
  return PyModule_AddFunctions(module, validate_methods);
}

}  // namespace strata::py
