// _strata.render and _strata.write_render: the native multi-layer renderer for Python.
#include <memory>

#include "binding.hpp"
#include "strata/render.hpp"

namespace strata::py {
namespace {

PyDoc_STRVAR(render_doc,
             "render(layers, view_matrix, projection_matrix, width, height, *, mode='LAYERS', shading='PBR',\n"
             "       v_alpha=0.5, path='PER_LAYER', diagnostics=False, blend_opacity=None, threads=0,\n"
             "       progress=None) -> dict\n--\n\n"
             "Render the layer view (the paper's multi-layer renderer) on the CPU.\n\n"
             "layers: list, outermost first, of dicts {'mesh': <mesh dict as for parse_mesh: positions,\n"
             "  tri_vertices, ... in world space>, 'materials': [material dict, ...] (indexed by\n"
             "  tri_materials; empty: a grey default), 'highlight': bool, 'tint': (r, g, b) or None,\n"
             "  'tint_strength': float, 'name': str}. Only 'mesh' is required.\n"
             "material dict: 'base_color', 'normal', 'roughness', 'metallic', 'occlusion': each None or\n"
             "  (pixels, width, height[, srgb]) with pixels float32 RGBA, bottom row first (Image.pixels);\n"
             "  srgb defaults to True for base_color and False for the data maps. Factors:\n"
             "  'base_color_factor' (r, g, b[, a]) linear, 'normal_strength', 'roughness_factor',\n"
             "  'metallic_factor' (maps are multiplied by their factor); 'roughness_channel',\n"
             "  'metallic_channel', 'occlusion_channel' 0-3 pick one channel of the image. 'name',\n"
             "  'height' and 'height_strength' are accepted and ignored.\n"
             "A layer's optional 'rti' relights it from an RTI: {'planes': [float32 RGBA pixels, ...] (the\n"
             "  coefficient maps rti_bake(coefficients=True) returns, in the layer's UV space), 'width',\n"
             "  'height', 'basis' ('PTM'|'HSH'), 'color' ('RGB'|'LRGB'|'LUM'), 'terms', 'light' (x, y, z in\n"
             "  the RTI frame), 'mode' ('STANDARD'|'SPECULAR'|'DIFFUSE_GAIN'|'NORMALS'), 'kd', 'ks',\n"
             "  'exponent', 'gain'}: where the RTI saw the surface its relit colour replaces the PBR one\n"
             "  (shading 'NORMAL' and 'PBR').\n"
             "view_matrix, projection_matrix: 16 float32 each, row-major as mathutils rows; OpenGL clip\n"
             "  conventions. Camera: calc_matrix_camera(...) and matrix_world.inverted(); 3D View:\n"
             "  region_3d.window_matrix and region_3d.view_matrix.\n"
             "mode: 'LAYERS' (the selection rule) or 'ALPHA_BLEND' (every fragment blended in submission\n"
             "  order, opacity = the layer's weight, or blend_opacity when given). shading: 'GEOMETRY',\n"
             "  'NORMAL' or 'PBR'. path: 'PER_LAYER' (fast) or 'ABUFFER' (per-pixel fragment lists, the\n"
             "  reference); both give the same image. threads: 0 = all cores.\n\n"
             "Returns {'width', 'height', 'pixels': memoryview of float32 RGBA, sRGB, straight alpha,\n"
             "bottom row first (Image.pixels.foreach_set takes it)}, and with diagnostics=True also\n"
             "'fragment_count' (uint32 per pixel), 'front_layer' (int32 per pixel, -1 = none),\n"
             "'layer_depth' (float32, layer-major, window depth 0..1, 1 = none) and 'fragments' (total).\n"
             "Runs without the GIL; with progress= a strata.Progress, cancel() makes it raise\n"
             "strata.Cancelled. Bad input raises strata.Error naming the argument (e.g.\n"
             "\"layers[2] materials[0] base_color: ...\"); NaN vertices are refused before rendering.");

PyDoc_STRVAR(write_render_doc,
             "write_render(filepath, pixels, width, height) -> None\n--\n\n"
             "Write a render result (float32 RGBA, sRGB, straight alpha, bottom row first) to a .png\n"
             "(8 bits per channel) or .exr (half float, converted to linear light) through OpenImageIO.");

// all the Python-owned buffers the LayerViews point into, alive until the render returns
struct Inputs {
  std::vector<std::unique_ptr<MeshBuffers>> meshes;
  std::vector<std::unique_ptr<Buffer>> images;
  std::vector<LayerView> layers;
};

// borrowed item of a dict or null when absent / None (no exception)
PyObject* item_or_null(PyObject* dict, const char* key) {
  PyObject* item = PyDict_GetItemString(dict, key);  // borrowed, never raises
  return item == Py_None ? nullptr : item;
}

bool fail(PyObject* module, const std::string& message) {
  raise_error(module, message);
  return false;
}

bool parse_float(PyObject* module, PyObject* dict, const char* key, const std::string& what, float& out) {
  PyObject* item = item_or_null(dict, key);
  if (!item) return true;
  const double v = PyFloat_AsDouble(item);
  if (v == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    return fail(module, what + " " + key + ": must be a number");
  }
  out = static_cast<float>(v);
  return true;
}

bool parse_int(PyObject* module, PyObject* dict, const char* key, const std::string& what, int& out) {
  PyObject* item = item_or_null(dict, key);
  if (!item) return true;
  const long v = PyLong_AsLong(item);
  if (v == -1 && PyErr_Occurred()) {
    PyErr_Clear();
    return fail(module, what + " " + key + ": must be an integer");
  }
  if (v < -1000000 || v > 1000000) return fail(module, what + " " + key + ": out of range");
  out = static_cast<int>(v);
  return true;
}

// a tuple/list of `min_count` to `max_count` numbers into out[]
bool parse_floats(PyObject* module, PyObject* dict, const char* key, const std::string& what, float* out,
                  Py_ssize_t min_count, Py_ssize_t max_count) {
  PyObject* item = item_or_null(dict, key);
  if (!item) return true;
  const std::string name = what + " " + key;
  PyObject* seq = PySequence_Fast(item, "");
  if (!seq) {
    PyErr_Clear();
    return fail(module, name + ": must be a sequence of " + std::to_string(min_count) + " numbers");
  }
  const Py_ssize_t n = PySequence_Size(seq);
  bool ok = n >= min_count && n <= max_count;
  for (Py_ssize_t i = 0; ok && i < n; ++i) {
    PyObject* v = PySequence_GetItem(seq, i);
    const double d = v ? PyFloat_AsDouble(v) : -1.0;
    Py_XDECREF(v);
    if (d == -1.0 && PyErr_Occurred()) {
      PyErr_Clear();
      ok = false;
    }
    out[i] = static_cast<float>(d);
  }
  Py_DECREF(seq);
  if (!ok)
    return fail(module, name + ": must be " + std::to_string(min_count) +
                            (max_count > min_count ? " or " + std::to_string(max_count) : std::string()) + " numbers");
  return true;
}

// (pixels, width, height[, srgb]) -> ImageView over a held buffer
bool parse_image(PyObject* module, PyObject* dict, const char* key, const std::string& what, bool default_srgb,
                 Inputs& inputs, ImageView& out) {
  out = ImageView{nullptr, 0, 0, default_srgb};
  PyObject* item = item_or_null(dict, key);
  if (!item) return true;
  const std::string name = what + " " + key;
  if (!PyTuple_Check(item) || PyTuple_Size(item) < 3 || PyTuple_Size(item) > 4)
    return fail(module, name + ": must be None or a tuple (pixels, width, height[, srgb])");
  const long w = PyLong_AsLong(PyTuple_GetItem(item, 1));
  const long h = w == -1 && PyErr_Occurred() ? -1 : PyLong_AsLong(PyTuple_GetItem(item, 2));
  if (PyErr_Occurred()) {
    PyErr_Clear();
    return fail(module, name + ": width and height must be integers");
  }
  if (w <= 0 || h <= 0 || w > max_image_side || h > max_image_side)
    return fail(module, name + ": size " + std::to_string(w) + " x " + std::to_string(h) + " is not a valid image size");
  if (PyTuple_Size(item) == 4) {
    const int srgb = PyObject_IsTrue(PyTuple_GetItem(item, 3));
    if (srgb < 0) {
      PyErr_Clear();
      return fail(module, name + ": srgb must be a bool");
    }
    out.srgb = srgb != 0;
  }
  auto buffer = std::make_unique<Buffer>();
  const std::string pixels_name = name + " pixels";
  if (!buffer->acquire(module, PyTuple_GetItem(item, 0), pixels_name.c_str(), Element::float32, 4)) return false;
  const std::size_t expected = std::size_t(w) * std::size_t(h);
  if (buffer->count() != expected)
    return fail(module, name + ": pixels hold " + std::to_string(buffer->count()) + " RGBA pixels but " +
                            std::to_string(w) + " x " + std::to_string(h) + " needs " + std::to_string(expected));
  out.rgba = buffer->floats();
  out.width = static_cast<int>(w);
  out.height = static_cast<int>(h);
  inputs.images.push_back(std::move(buffer));
  return true;
}

bool check_keys(PyObject* module, PyObject* dict, const std::string& what, std::initializer_list<const char*> keys) {
  PyObject *key = nullptr, *value = nullptr;
  Py_ssize_t pos = 0;
  while (PyDict_Next(dict, &pos, &key, &value)) {
    bool known = false;
    if (PyUnicode_Check(key))
      for (const char* k : keys) known |= PyUnicode_CompareWithASCIIString(key, k) == 0;
    if (!known) {
      PyObject* text = PyObject_Str(key);
      const char* k = text ? PyUnicode_AsUTF8AndSize(text, nullptr) : nullptr;
      std::string list;
      for (const char* name : keys) list += std::string(list.empty() ? "" : ", ") + name;
      const std::string message = what + ": unknown key '" + (k ? k : "?") + "' (expected " + list + ")";
      Py_XDECREF(text);
      PyErr_Clear();
      return fail(module, message);
    }
  }
  return true;
}

bool parse_material(PyObject* module, PyObject* dict, const std::string& what, Inputs& inputs, MaterialView& m) {
  if (!PyDict_Check(dict)) return fail(module, what + ": must be a dict");
  if (!check_keys(module, dict, what,
                  {"name", "base_color", "base_color_factor", "normal", "normal_strength", "roughness",
                   "roughness_factor", "roughness_channel", "metallic", "metallic_factor", "metallic_channel",
                   "occlusion", "occlusion_channel", "height", "height_strength"}))
    return false;
  return parse_image(module, dict, "base_color", what, true, inputs, m.base_color) &&
         parse_floats(module, dict, "base_color_factor", what, m.base_color_factor, 3, 4) &&
         parse_image(module, dict, "normal", what, false, inputs, m.normal) &&
         parse_float(module, dict, "normal_strength", what, m.normal_strength) &&
         parse_image(module, dict, "roughness", what, false, inputs, m.roughness) &&
         parse_float(module, dict, "roughness_factor", what, m.roughness_factor) &&
         parse_int(module, dict, "roughness_channel", what, m.roughness_channel) &&
         parse_image(module, dict, "metallic", what, false, inputs, m.metallic) &&
         parse_float(module, dict, "metallic_factor", what, m.metallic_factor) &&
         parse_int(module, dict, "metallic_channel", what, m.metallic_channel) &&
         parse_image(module, dict, "occlusion", what, false, inputs, m.occlusion) &&
         parse_int(module, dict, "occlusion_channel", what, m.occlusion_channel);
}

// a string item of `dict` among `names` -> its index in `names`
bool parse_choice(PyObject* module, PyObject* dict, const char* key, const std::string& what,
                  std::initializer_list<const char*> names, int& out, bool optional = false) {
  PyObject* item = item_or_null(dict, key);
  if (!item) return optional || fail(module, what + " " + key + ": is missing");
  const char* text = PyUnicode_Check(item) ? PyUnicode_AsUTF8AndSize(item, nullptr) : nullptr;
  PyErr_Clear();
  std::string list;
  int i = 0;
  for (const char* name : names) {
    if (text && std::string(text) == name) return out = i, true;
    list += std::string(list.empty() ? "'" : ", '") + name + "'";
    ++i;
  }
  return fail(module, what + " " + key + ": must be one of " + list);
}

// the optional 'rti' of a layer: {'planes': [pixels, ...], 'width', 'height', 'basis', 'color',
// 'terms', 'light', 'mode', 'kd', 'ks', 'exponent', 'gain'} (see render's docstring)
bool parse_rti_view(PyObject* module, PyObject* dict, const std::string& what, Inputs& inputs, RtiView& rti) {
  if (!PyDict_Check(dict)) return fail(module, what + ": must be a dict");
  if (!check_keys(module, dict, what,
                  {"planes", "width", "height", "basis", "color", "terms", "light", "mode", "kd", "ks", "exponent",
                   "gain"}))
    return false;
  int basis = 0, color = 0, mode = 0, width = 0, height = 0, terms = 0;
  RelightParams params;
  if (!parse_choice(module, dict, "basis", what, {"PTM", "HSH"}, basis) ||
      !parse_choice(module, dict, "color", what, {"RGB", "LRGB", "LUM"}, color) ||
      !parse_choice(module, dict, "mode", what, {"STANDARD", "SPECULAR", "DIFFUSE_GAIN", "NORMALS"}, mode, true) ||
      !parse_int(module, dict, "width", what, width) || !parse_int(module, dict, "height", what, height) ||
      !parse_int(module, dict, "terms", what, terms) || !parse_floats(module, dict, "light", what, params.light.data(), 3, 3) ||
      !parse_float(module, dict, "kd", what, params.kd) || !parse_float(module, dict, "ks", what, params.ks) ||
      !parse_float(module, dict, "exponent", what, params.exponent) || !parse_float(module, dict, "gain", what, params.gain))
    return false;
  if (width <= 0 || height <= 0 || width > max_image_side || height > max_image_side)
    return fail(module, what + ": size " + std::to_string(width) + " x " + std::to_string(height) +
                            " is not a valid image size");
  static const RelightMode modes[] = {RelightMode::standard, RelightMode::specular_enhancement,
                                      RelightMode::diffuse_gain, RelightMode::normals};
  params.mode = modes[mode];
  const RtiBasis b = basis == 0 ? RtiBasis::ptm : RtiBasis::hsh;
  const RtiColor c = color == 0 ? RtiColor::rgb : (color == 1 ? RtiColor::lrgb : RtiColor::lum);
  if (b == RtiBasis::ptm ? terms != 6 : (terms != 4 && terms != 9))
    return fail(module, what + " terms: " + std::to_string(terms) + " does not fit the basis (PTM: 6, HSH: 4 or 9)");
  PyObject* planes = item_or_null(dict, "planes");
  if (!planes || (!PyList_Check(planes) && !PyTuple_Check(planes)))
    return fail(module, what + " planes: must be a list of float32 RGBA pixel buffers");
  const Py_ssize_t count = PySequence_Size(planes);
  const int needed = rti_coefficient_planes(c, terms);
  if (count != needed)
    return fail(module, what + " planes: holds " + std::to_string(count) + " planes; this RTI needs " +
                            std::to_string(needed));
  for (Py_ssize_t i = 0; i < count; ++i) {
    PyObject* plane = PySequence_GetItem(planes, i);
    if (!plane) return false;
    auto buffer = std::make_unique<Buffer>();
    const std::string name = what + " planes[" + std::to_string(i) + "]";
    const bool ok = buffer->acquire(module, plane, name.c_str(), Element::float32, 4);
    Py_DECREF(plane);
    if (!ok) return false;
    const std::size_t expected = std::size_t(width) * std::size_t(height);
    if (buffer->count() != expected)
      return fail(module, name + ": holds " + std::to_string(buffer->count()) + " RGBA pixels but " +
                              std::to_string(width) + " x " + std::to_string(height) + " needs " + std::to_string(expected));
    rti.planes[i] = buffer->floats();
    inputs.images.push_back(std::move(buffer));
  }
  rti.plane_count = needed;
  rti.width = width;
  rti.height = height;
  rti.setup = rti_relight_setup(b, c, terms, params);
  return true;
}

bool parse_layer(PyObject* module, PyObject* dict, std::size_t index, Inputs& inputs, LayerView& layer) {
  const std::string what = "layers[" + std::to_string(index) + "]";
  if (!PyDict_Check(dict)) return fail(module, what + ": must be a dict with at least a 'mesh'");
  if (!check_keys(module, dict, what, {"mesh", "materials", "highlight", "tint", "tint_strength", "name", "rti"}))
    return false;
  if (PyObject* rti = item_or_null(dict, "rti"))
    if (!parse_rti_view(module, rti, what + " rti", inputs, layer.rti)) return false;
  if (PyObject* name = item_or_null(dict, "name")) {
    const char* text = PyUnicode_Check(name) ? PyUnicode_AsUTF8AndSize(name, nullptr) : nullptr;
    if (!text) {
      PyErr_Clear();
      return fail(module, what + " name: must be a str");
    }
    layer.name = text;
  }
  PyObject* mesh = item_or_null(dict, "mesh");
  if (!mesh) return fail(module, what + " mesh: is missing");
  auto buffers = std::make_unique<MeshBuffers>();
  if (!parse_mesh(module, mesh, what + " mesh", *buffers)) return false;
  layer.mesh = buffers->view;
  inputs.meshes.push_back(std::move(buffers));
  if (PyObject* materials = item_or_null(dict, "materials")) {
    if (!PyList_Check(materials) && !PyTuple_Check(materials))
      return fail(module, what + " materials: must be a list of dicts");
    const Py_ssize_t n = PySequence_Size(materials);
    if (n > 32767) return fail(module, what + " materials: too many materials");
    layer.materials.resize(static_cast<std::size_t>(n));
    for (Py_ssize_t i = 0; i < n; ++i) {
      PyObject* m = PySequence_GetItem(materials, i);
      if (!m) return false;
      const bool ok = parse_material(module, m, what + " materials[" + std::to_string(i) + "]", inputs,
                                     layer.materials[static_cast<std::size_t>(i)]);
      Py_DECREF(m);
      if (!ok) return false;
    }
  }
  if (PyObject* highlight = item_or_null(dict, "highlight")) {
    const int truth = PyObject_IsTrue(highlight);
    if (truth < 0) return false;
    layer.highlight = truth != 0;
  }
  if (item_or_null(dict, "tint")) {
    layer.has_tint = true;
    if (!parse_floats(module, dict, "tint", what, layer.tint, 3, 3)) return false;
  }
  return parse_float(module, dict, "tint_strength", what, layer.tint_strength);
}

bool parse_matrix(PyObject* module, PyObject* object, const char* name, float* out) {
  Buffer buffer;
  if (PyObject_CheckBuffer(object)) {
    if (!buffer.acquire(module, object, name, Element::float32, 1)) return false;
    if (buffer.count() != 16) return fail(module, std::string(name) + ": must hold 16 float32 values, got " +
                                                      std::to_string(buffer.count()));
    std::copy(buffer.floats(), buffer.floats() + 16, out);
    return true;
  }
  // a sequence of 16 numbers (or of 4 rows, like a mathutils.Matrix)
  PyObject* seq = PySequence_Fast(object, "");
  if (!seq) {
    PyErr_Clear();
    return fail(module, std::string(name) + ": must be 16 numbers, row-major (or 4 rows of 4)");
  }
  std::vector<double> values;
  const Py_ssize_t n = PySequence_Size(seq);
  for (Py_ssize_t i = 0; i < n; ++i) {
    PyObject* v = PySequence_GetItem(seq, i);
    if (v && PyNumber_Check(v)) {
      values.push_back(PyFloat_AsDouble(v));
    } else if (v) {
      PyObject* row = PySequence_Fast(v, "");
      if (row) {
        for (Py_ssize_t j = 0; j < PySequence_Size(row); ++j) {
          PyObject* x = PySequence_GetItem(row, j);
          values.push_back(x ? PyFloat_AsDouble(x) : -1.0);
          Py_XDECREF(x);
        }
        Py_DECREF(row);
      }
    }
    Py_XDECREF(v);
  }
  Py_DECREF(seq);
  if (PyErr_Occurred() || values.size() != 16) {
    PyErr_Clear();
    return fail(module, std::string(name) + ": must be 16 numbers, row-major (or 4 rows of 4)");
  }
  for (int i = 0; i < 16; ++i) out[i] = static_cast<float>(values[std::size_t(i)]);
  return true;
}

bool parse_choice(PyObject* module, const char* value, const char* name,
                  std::initializer_list<const char*> choices, int& out) {
  int i = 0;
  std::string list;
  for (const char* c : choices) {
    if (std::string(value) == c) {
      out = i;
      return true;
    }
    list += std::string(list.empty() ? "'" : ", '") + c + "'";
    ++i;
  }
  return fail(module, std::string(name) + " must be one of " + list + ", got '" + value + "'");
}

// a memoryview of `bytes` bytes copied from data, cast to `format`
PyObject* typed_view(const void* data, std::size_t bytes, const char* format) {
  PyObject* raw = PyByteArray_FromStringAndSize(static_cast<const char*>(data), static_cast<Py_ssize_t>(bytes));
  if (!raw) return nullptr;
  PyObject* view = PyMemoryView_FromObject(raw);
  Py_DECREF(raw);
  if (!view) return nullptr;
  PyObject* cast = PyObject_CallMethod(view, "cast", "s", format);
  Py_DECREF(view);
  return cast;
}

PyObject* render(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"layers",  "view_matrix", "projection_matrix", "width",      "height",
                                     "mode",    "shading",     "v_alpha",           "path",       "diagnostics",
                                     "blend_opacity", "threads", "progress", nullptr};
    PyObject *layers = nullptr, *view = nullptr, *projection = nullptr, *blend_opacity = Py_None,
             *progress_object = Py_None;
    int width = 0, height = 0, diagnostics = 0, threads = 0;
    const char *mode = "LAYERS", *shading = "PBR", *path = "PER_LAYER";
    double v_alpha = 0.5;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOOii|$ssdspOiO:render", const_cast<char**>(keywords), &layers,
                                     &view, &projection, &width, &height, &mode, &shading, &v_alpha, &path,
                                     &diagnostics, &blend_opacity, &threads, &progress_object))
      return nullptr;
    RenderSettings settings;
    int choice = 0;
    if (!parse_choice(module, mode, "mode", {"LAYERS", "ALPHA_BLEND"}, choice)) return nullptr;
    settings.mode = static_cast<ViewMode>(choice);
    if (!parse_choice(module, shading, "shading", {"GEOMETRY", "NORMAL", "PBR"}, choice)) return nullptr;
    settings.shading = static_cast<ShadingMode>(choice);
    if (!parse_choice(module, path, "path", {"PER_LAYER", "ABUFFER"}, choice)) return nullptr;
    settings.path = static_cast<RenderPath>(choice);
    if (!parse_matrix(module, view, "view_matrix", settings.view) ||
        !parse_matrix(module, projection, "projection_matrix", settings.projection))
      return nullptr;
    settings.width = width;
    settings.height = height;
    settings.v_alpha = static_cast<float>(v_alpha);
    settings.diagnostics = diagnostics != 0;
    settings.threads = threads;
    if (blend_opacity != Py_None) {
      const double b = PyFloat_AsDouble(blend_opacity);
      if (b == -1.0 && PyErr_Occurred()) {
        PyErr_Clear();
        raise_error(module, "blend_opacity must be None or a number between 0 and 1");
        return nullptr;
      }
      settings.blend_opacity = static_cast<float>(b);
    }
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;

    if (!PyList_Check(layers) && !PyTuple_Check(layers)) {
      raise_error(module, "layers must be a list of layer dicts");
      return nullptr;
    }
    const Py_ssize_t layer_count = PySequence_Size(layers);
    if (layer_count > Py_ssize_t(max_render_layers)) {
      raise_error(module, "layers: " + std::to_string(layer_count) + " layers, at most " +
                              std::to_string(max_render_layers) + " can be rendered together");
      return nullptr;
    }
    Inputs inputs;
    inputs.layers.resize(static_cast<std::size_t>(layer_count));
    for (Py_ssize_t i = 0; i < layer_count; ++i) {
      PyObject* layer = PySequence_GetItem(layers, i);
      if (!layer) return nullptr;
      const bool ok = parse_layer(module, layer, std::size_t(i), inputs, inputs.layers[std::size_t(i)]);
      Py_DECREF(layer);
      if (!ok) return nullptr;
    }

    RenderResult result;
    const Status status = run_without_gil(progress_object == Py_None ? nullptr : progress_object,
                                          [&] { return strata::render(inputs.layers, settings, result, progress); });
    if (!status.ok()) {
      raise_status(module, status);
      return nullptr;
    }
    PyObject* out = PyDict_New();
    if (!out) return nullptr;
    bool ok = set_item(out, "width", PyLong_FromLong(result.width)) &&
              set_item(out, "height", PyLong_FromLong(result.height)) &&
              set_item(out, "pixels", typed_view(result.rgba.data(), result.rgba.size() * sizeof(float), "f"));
    if (ok && settings.diagnostics)
      ok = set_item(out, "fragment_count",
                    typed_view(result.fragment_count.data(), result.fragment_count.size() * 4, "I")) &&
           set_item(out, "front_layer", typed_view(result.front_layer.data(), result.front_layer.size() * 4, "i")) &&
           set_item(out, "layer_depth", typed_view(result.layer_depth.data(), result.layer_depth.size() * 4, "f")) &&
           set_item(out, "fragments", PyLong_FromSize_t(result.fragments));
    if (!ok) {
      Py_DECREF(out);
      return nullptr;
    }
    return out;
  });
}

PyObject* write_render(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"filepath", "pixels", "width", "height", nullptr};
    const char* filepath = nullptr;
    PyObject* pixels = nullptr;
    int width = 0, height = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "sOii:write_render", const_cast<char**>(keywords), &filepath,
                                     &pixels, &width, &height))
      return nullptr;
    const Status size = check_image_size(width, height, "write_render size");
    if (!size.ok()) {
      raise_status(module, size);
      return nullptr;
    }
    Buffer buffer;
    if (!buffer.acquire(module, pixels, "pixels", Element::float32, 4)) return nullptr;
    if (buffer.count() != std::size_t(width) * std::size_t(height)) {
      raise_error(module, "pixels hold " + std::to_string(buffer.count()) + " RGBA pixels but " +
                              std::to_string(width) + " x " + std::to_string(height) + " needs " +
                              std::to_string(std::size_t(width) * std::size_t(height)));
      return nullptr;
    }
    const std::string path = filepath;
    const Status status =
        run_without_gil(nullptr, [&] { return write_render_image(path, buffer.floats(), width, height); });
    if (!status.ok()) {
      raise_status(module, status);
      return nullptr;
    }
    Py_RETURN_NONE;
  });
}

PyMethodDef render_methods[] = {
    {"render", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(render)), METH_VARARGS | METH_KEYWORDS,
     render_doc},
    {"write_render", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(write_render)),
     METH_VARARGS | METH_KEYWORDS, write_render_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_render_functions(PyObject* module) { return PyModule_AddFunctions(module, render_methods); }

}  // namespace strata::py
