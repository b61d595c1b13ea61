// _strata.export_print: the transparent print export, all or nothing.
#include <memory>

#include "binding.hpp"
#include "strata/edge_check.hpp"
#include "strata/image_io.hpp"
#include "strata/print_export.hpp"

namespace strata::py {
namespace {

// windows: a list of matrices (16 numbers, 4 rows, or a float32 buffer) or dicts {"name", "matrix"}
bool parse_windows(PyObject* module, PyObject* value, std::vector<float>& matrices, std::vector<std::string>& names) {
  if (value == Py_None) return true;
  std::size_t count = 0;
  if (!read_list(module, value, "windows", max_windows, count, "matrices or {'name', 'matrix'} dicts")) return false;
  matrices.resize(count * 16);
  for (std::size_t i = 0; i < count; ++i) {
    PyObject* item = PySequence_GetItem(value, Py_ssize_t(i));
    if (!item) return false;
    std::string name = "window " + std::to_string(i), path = item_path("windows", i);
    PyObject* matrix = item;
    bool ok = true;
    if (PyDict_Check(item)) {
      DictArgument window;
      ok = window.open(module, item, path, {"name", "matrix"});
      if (ok && window.get("name")) ok = read_string(module, window.get("name"), window.path("name"), name);
      matrix = ok ? window.require("matrix") : nullptr;
      ok = matrix != nullptr;
      path = window.path("matrix");
    }
    ok = ok && read_matrix(module, matrix, path, matrices.data() + i * 16);
    Py_DECREF(item);
    if (!ok) return false;
    names.push_back(name);
  }
  return true;
}

// a base colour's colour space by its Blender name
strata::Status encoding_from_name(const std::string& space, const std::string& path, strata::SourceEncoding& out) {
  if (space.empty() || space == "sRGB") {
    out = strata::SourceEncoding::srgb;
    return {};
  }
  if (space == "Linear" || space == "Linear Rec.709" || space == "Non-Color" || space == "Raw") {
    out = strata::SourceEncoding::linear;
    return {};
  }
  return strata::Status::invalid(path + ": unsupported colour space '" + space +
                                 "' for a base colour (use sRGB, Linear Rec.709 or Non-Color)");
}

// everything one layer owns while the export runs
struct LayerArgs {
  MeshBuffers mesh;
  Buffer pixels;
  std::string image_path;  // when base_color is a file: read (without the GIL) just before the export
  std::string path;        // "layers[2] ('Core')", for messages
  std::string color_space;
  strata::ImageFile file;
  strata::PrintLayerInput input;
};

bool parse_layer(PyObject* module, PyObject* value, std::size_t index, LayerArgs& out) {
  DictArgument dict;
  if (!dict.open(module, value, named_item_path("layers", index, value),
                 {"name", "layer_index", "mesh", "base_color", "color_space", "source_bits", "source_description",
                  "base_color_factor", "material_colors", "material_names"}))
    return false;
  out.path = dict.path();
  strata::PrintLayerInput& in = out.input;
  in.name = "layer " + std::to_string(index);
  if (PyObject* name = dict.get("name"))
    if (!read_string(module, name, dict.path("name"), in.name)) return false;
  PyObject* mesh = dict.require("mesh");
  if (!mesh || !parse_mesh(module, mesh, dict.path("mesh"), out.mesh)) return false;
  in.mesh = out.mesh.view;
  if (PyObject* space = dict.get("color_space"))
    if (!read_string(module, space, dict.path("color_space"), out.color_space)) return false;
  if (PyObject* bits = dict.get("source_bits"))
    if (!read_int(module, bits, dict.path("source_bits"), in.source_bits, 1, 64)) return false;
  if (PyObject* layer_index = dict.get("layer_index"))
    if (!read_int(module, layer_index, dict.path("layer_index"), in.layer_index, 0, max_render_layers)) return false;
  if (PyObject* description = dict.get("source_description"))
    if (!read_string(module, description, dict.path("source_description"), in.source_description)) return false;
  if (PyObject* factor = dict.get("base_color_factor"))
    if (!read_numbers(module, factor, dict.path("base_color_factor"), in.base_color_factor.data(), 4, 4)) return false;
  if (PyObject* colours = dict.get("material_colors")) {
    std::size_t n = 0;
    if (!read_list(module, colours, dict.path("material_colors"), std::size_t(max_materials), n, "RGBA colours"))
      return false;
    in.material_colors.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      PyObject* c = PySequence_GetItem(colours, Py_ssize_t(i));
      const bool ok = c && read_numbers(module, c, item_path(dict.path("material_colors"), i),
                                        in.material_colors[i].data(), 4, 4);
      Py_XDECREF(c);
      if (!ok) return false;
    }
  }
  if (PyObject* names = dict.get("material_names")) {
    std::size_t n = 0;
    if (!read_list(module, names, dict.path("material_names"), std::size_t(max_materials), n, "str")) return false;
    in.material_names.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      PyObject* text = PySequence_GetItem(names, Py_ssize_t(i));
      const bool ok = text && read_string(module, text, item_path(dict.path("material_names"), i), in.material_names[i]);
      Py_XDECREF(text);
      if (!ok) return false;
    }
  }
  PyObject* base = dict.get("base_color");
  if (!base) return true;
  if (!PyTuple_Check(base))  // an image file, read through OpenImageIO without the GIL
    return read_path(module, base, dict.path("base_color"), out.image_path);
  if (!read_image_tuple(module, base, dict.path("base_color"), /*with_srgb=*/false, out.pixels, in.base_color))
    return false;
  const strata::Status encoding = encoding_from_name(out.color_space, dict.path("color_space"), in.encoding);
  if (!encoding.ok()) raise_status(module, encoding);
  return encoding.ok();
}

// a base colour given as a file: read it (called without the GIL) and fill the layer's input
strata::Status read_base_color_file(LayerArgs& layer) {
  strata::PrintLayerInput& in = layer.input;
  const strata::Status read = strata::read_image(layer.image_path, layer.file);
  if (!read.ok()) return read.prefixed(layer.path + ".base_color: ");
  in.base_color.rgba = layer.file.rgba.data();
  in.base_color.width = layer.file.width;
  in.base_color.height = layer.file.height;
  in.source_bits = layer.file.bits_per_channel;
  if (in.source_description.empty()) in.source_description = layer.file.format_name;
  std::string space = layer.color_space;  // unnamed: what the file says it holds
  if (space.empty()) space = layer.file.is_float || layer.file.color_space == "Linear" ? "Linear" : "sRGB";
  return encoding_from_name(space, layer.path + ".color_space", in.encoding);
}

PyObject* edges_dict(const strata::EdgeCheck& e) {
  PyObject* d = PyDict_New();
  if (!d) return nullptr;
  const bool ok = set_item(d, "edges", PyLong_FromSize_t(e.edges)) &&
                  set_item(d, "open_edges", PyLong_FromSize_t(e.open_edges)) &&
                  set_item(d, "non_manifold_edges", PyLong_FromSize_t(e.non_manifold_edges)) &&
                  set_item(d, "misoriented_edges", PyLong_FromSize_t(e.misoriented_edges)) &&
                  set_item(d, "watertight", PyBool_FromLong(e.watertight()));
  if (!ok) {
    Py_DECREF(d);
    return nullptr;
  }
  return d;
}

PyObject* report_dict(const strata::PrintReport& r) {
  PyObject* d = PyDict_New();
  if (!d) return nullptr;
  PyObject* layers = PyList_New(0);
  bool ok = layers != nullptr;
  for (std::size_t i = 0; ok && i < r.layers.size(); ++i) {
    const strata::LayerReport& l = r.layers[i];
    PyObject* ld = PyDict_New();
    const double bmin[3] = {l.bbox_min_mm[0], l.bbox_min_mm[1], l.bbox_min_mm[2]};
    const double bmax[3] = {l.bbox_max_mm[0], l.bbox_max_mm[1], l.bbox_max_mm[2]};
    ok = ld && set_item(ld, "name", PyUnicode_FromString(l.name.c_str())) &&
         set_item(ld, "triangles_in", PyLong_FromSize_t(l.triangles_in)) &&
         set_item(ld, "triangles_out", PyLong_FromSize_t(l.triangles_out)) &&
         set_item(ld, "inside_triangles", PyLong_FromSize_t(l.inside_triangles)) &&
         set_item(ld, "split_triangles", PyLong_FromSize_t(l.split_triangles)) &&
         set_item(ld, "texels_rewritten", PyLong_FromSize_t(l.texture.texels_rewritten)) &&
         set_item(ld, "conflict_texels", PyLong_FromSize_t(l.texture.conflict_texels)) &&
         set_item(ld, "tile_fallback", PyBool_FromLong(l.texture.tile_fallback)) &&
         set_item(ld, "generated_texture", PyBool_FromLong(l.texture.generated)) &&
         set_item(ld, "texture_size", Py_BuildValue("(ii)", l.texture_width, l.texture_height)) &&
         set_item(ld, "watertight_before", edges_dict(l.before)) &&
         set_item(ld, "watertight_after", edges_dict(l.after)) &&
         set_item(ld, "bbox_min_mm", Py_BuildValue("(ddd)", bmin[0], bmin[1], bmin[2])) &&
         set_item(ld, "bbox_max_mm", Py_BuildValue("(ddd)", bmax[0], bmax[1], bmax[2])) &&
         set_item(ld, "skipped_windows", string_list(l.skipped_windows)) &&
         set_item(ld, "notes", string_list(l.notes)) &&
         set_item(ld, "stl", l.stl_file.empty() ? Py_NewRef(Py_None) : PyUnicode_FromString(l.stl_file.c_str())) &&
         set_item(ld, "png", l.png_file.empty() ? Py_NewRef(Py_None) : PyUnicode_FromString(l.png_file.c_str()));
    if (ok) ok = PyList_Append(layers, ld) == 0;
    Py_XDECREF(ld);
  }
  PyObject* timings = ok ? PyDict_New() : nullptr;
  for (std::size_t i = 0; timings && ok && i < r.timings.size(); ++i) {
    PyObject* v = PyFloat_FromDouble(r.timings[i].second);
    ok = v && PyDict_SetItemString(timings, r.timings[i].first.c_str(), v) == 0;
    Py_XDECREF(v);
  }
  ok = ok && timings && set_item(d, "layers", layers) && set_item(d, "timings", timings);
  if (!ok) {
    Py_XDECREF(layers);
    Py_XDECREF(timings);
    Py_DECREF(d);
    return nullptr;
  }
  ok = set_item(d, "directory", PyUnicode_DecodeFSDefault(r.directory.c_str())) &&
       set_item(d, "files", string_list(r.files)) && set_item(d, "windows", string_list(r.windows)) &&
       set_item(d, "notes", string_list(r.notes)) && set_item(d, "watertight", PyBool_FromLong(r.watertight())) &&
       set_item(d, "seconds", PyFloat_FromDouble(r.seconds)) &&
       set_item(d, "unit_scale_mm", PyFloat_FromDouble(r.unit_scale_mm)) &&
       set_item(d, "inset", PyFloat_FromDouble(r.inset));
  if (!ok) {
    Py_DECREF(d);
    return nullptr;
  }
  return d;
}

bool parse_formats(PyObject* module, PyObject* value, strata::PrintExportOptions& options) {
  if (!value) return true;
  std::size_t count = 0;
  if (!read_list(module, value, "formats", 4, count, "formats")) return false;
  options.write_stl = options.write_png = options.write_obj = options.write_3mf = false;
  for (std::size_t i = 0; i < count; ++i) {
    PyObject* item = PySequence_GetItem(value, Py_ssize_t(i));
    int format = 0;
    const bool ok = item && read_choice(module, item, item_path("formats", i), {"STL", "PNG", "OBJ", "3MF"}, format);
    Py_XDECREF(item);
    if (!ok) return false;
    bool* flags[] = {&options.write_stl, &options.write_png, &options.write_obj, &options.write_3mf};
    *flags[format] = true;
  }
  return true;
}

PyDoc_STRVAR(export_print_doc,
             "export_print(layers, windows, directory, *, inset=0.0, unit_scale_mm=1000.0,\n"
             "             formats=('STL', 'PNG', 'OBJ', '3MF'), require_closed=True,\n"
             "             keep_source_alpha=False, basename='artifact', threads=0, progress=None) -> dict\n--\n\n"
             "The transparent print export (ARCHITECTURE.md section 5), all or nothing.\n\n"
             "layers: outermost first, each a dict with 'name', 'layer_index' (inset depth; default\n"
             "its position), 'mesh' (a mesh dict as for mesh_check,\n"
             "world space), optional 'base_color' (None, an image file path (str or os.PathLike), or\n"
             "(pixels, width, height) with float32 RGBA bottom row first as Image.pixels), 'color_space'\n"
             "('sRGB', 'Linear Rec.709', 'Non-Color'), 'source_bits', 'source_description',\n"
             "'base_color_factor' (linear RGBA, used without texture), 'material_colors', 'material_names'.\n"
             "windows: matrices (16 numbers row-major or 4 rows, cube [-1,1]^3 -> world) or dicts\n"
             "{'name', 'matrix'}. inset in scene units; unit_scale_mm = millimetres per scene unit;\n"
             "threads: worker threads, 0 = one per core.\n"
             "Returns the report (also written as report.json). Raises strata.Error naming the bad\n"
             "argument by its path (\"layers[1] ('Coating').mesh.positions: ...\") or the failing file,\n"
             "strata.Cancelled on progress.cancel(); nothing is left in the folder then.");

PyObject* export_print(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"layers",         "windows",          "directory",
                                     "inset",          "unit_scale_mm",    "formats",
                                     "require_closed", "keep_source_alpha", "basename",
                                     "threads",        "progress",         nullptr};
    PyObject *layers_obj = nullptr, *windows_obj = nullptr, *dir_obj = nullptr, *inset_obj = nullptr,
             *scale_obj = nullptr, *formats_obj = nullptr, *closed_obj = nullptr, *alpha_obj = nullptr,
             *basename_obj = nullptr, *threads_obj = nullptr, *progress_obj = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOO|$OOOOOOOO:export_print", const_cast<char**>(keywords),
                                     &layers_obj, &windows_obj, &dir_obj, &inset_obj, &scale_obj, &formats_obj,
                                     &closed_obj, &alpha_obj, &basename_obj, &threads_obj, &progress_obj))
      return nullptr;
    strata::PrintExportOptions options;
    if (!read_path(module, dir_obj, "directory", options.directory) ||
        (inset_obj && !read_number(module, inset_obj, "inset", options.inset, 0.0)) ||
        (scale_obj && !read_number(module, scale_obj, "unit_scale_mm", options.unit_scale_mm)) ||
        (basename_obj && !read_string(module, basename_obj, "basename", options.basename)) ||
        (closed_obj && !read_bool(module, closed_obj, "require_closed", options.require_closed)) ||
        (alpha_obj && !read_bool(module, alpha_obj, "keep_source_alpha", options.keep_source_alpha)) ||
        (threads_obj && !read_int(module, threads_obj, "threads", options.threads, 0, max_threads)) ||
        !parse_formats(module, formats_obj, options))
      return nullptr;
    strata::Progress* progress = nullptr;
    if (!parse_progress(module, progress_obj, &progress)) return nullptr;

    std::size_t n = 0;
    if (!read_list(module, layers_obj, "layers", max_render_layers, n, "layer dicts")) return nullptr;
    std::vector<std::unique_ptr<LayerArgs>> parsed;
    // the layer objects stay referenced while their buffers are borrowed
    std::vector<PyObject*> held;
    struct Release {
      std::vector<PyObject*>& items;
      ~Release() {
        for (PyObject* o : items) Py_DECREF(o);
      }
    } release{held};
    for (std::size_t i = 0; i < n; ++i) {
      PyObject* item = PySequence_GetItem(layers_obj, Py_ssize_t(i));
      if (!item) return nullptr;
      held.push_back(item);
      parsed.push_back(std::make_unique<LayerArgs>());
      if (!parse_layer(module, item, i, *parsed.back())) return nullptr;
    }
    std::vector<float> matrices;
    std::vector<std::string> names;
    if (!parse_windows(module, windows_obj, matrices, names)) return nullptr;

    strata::PrintReport report;
    const strata::Status status = run_without_gil(progress_obj == Py_None ? nullptr : progress_obj, [&]() -> Status {
      std::vector<strata::PrintLayerInput> inputs;
      for (const auto& p : parsed) {
        if (!p->image_path.empty()) STRATA_TRY(read_base_color_file(*p));
        inputs.push_back(p->input);
      }
      return strata::export_print(inputs, matrices.data(), names.size(), names, options, report, progress);
    });
    if (!status.ok()) {
      raise_status(module, status);
      return nullptr;
    }
    return report_dict(report);
  });
}

PyMethodDef export_methods[] = {
    {"export_print", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(export_print)),
     METH_VARARGS | METH_KEYWORDS, export_print_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_export_functions(PyObject* module) { return PyModule_AddFunctions(module, export_methods); }

}  // namespace strata::py
