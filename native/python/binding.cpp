// Buffer checking, mesh parsing, errors and GIL release shared by every binding file.
#include "binding.hpp"

#include <cstring>

namespace strata::py {

ModuleState* state(PyObject* module) { return static_cast<ModuleState*>(PyModule_GetState(module)); }

void raise_error(PyObject* module, const std::string& message) {
  PyErr_SetString(module ? state(module)->error : PyExc_ValueError, message.c_str());
}

void raise_status(PyObject* module, const strata::Status& status) {
  if (status.code() == strata::StatusCode::cancelled && module) {
    PyErr_SetString(state(module)->cancelled, status.message().c_str());
    return;
  }
  raise_error(module, status.message());
}

Buffer::Buffer(Buffer&& other) noexcept { *this = std::move(other); }

Buffer& Buffer::operator=(Buffer&& other) noexcept {
  if (this != &other) {
    release();
    view_ = other.view_;
    held_ = other.held_;
    aligned_copy_ = std::move(other.aligned_copy_);
    data_ = aligned_copy_.empty() ? other.data_ : aligned_copy_.data();
    count_ = other.count_;
    components_ = other.components_;
    other.held_ = false;
    other.data_ = nullptr;
    other.count_ = 0;
  }
  return *this;
}

Buffer::~Buffer() { release(); }

void Buffer::release() {
  if (held_) PyBuffer_Release(&view_);
  held_ = false;
  data_ = nullptr;
  aligned_copy_.clear();
}

namespace {

const char* element_name(Element element) {
  switch (element) {
    case Element::float32: return "float32 ('f')";
    case Element::int32: return "int32 ('i')";
    case Element::uint8: return "uint8 ('B')";
  }
  return "?";
}

// the struct-module format of one item, without byte-order prefix when it is native
std::string plain_format(const char* format) {
  std::string f = format ? format : "B";
  if (!f.empty() && (f[0] == '@' || f[0] == '=' || f[0] == '<')) f.erase(0, 1);
  return f;
}

bool format_matches(const std::string& f, Py_ssize_t itemsize, Element element) {
  switch (element) {
    case Element::float32: return f == "f" && itemsize == 4;
    case Element::int32: return (f == "i" || f == "l" || f == "I") && itemsize == 4;  // l is 4 bytes on Windows
    case Element::uint8: return (f == "B" || f == "b" || f == "c") && itemsize == 1;
  }
  return false;
}

}  // namespace

bool Buffer::acquire(PyObject* module, PyObject* object, const char* name, Element element, int components,
                     bool writable) {
  release();
  components_ = components;
  if (PyObject_CheckBuffer(object) == 0) {
    PyObject* type_name = PyType_GetName(Py_TYPE(object));
    PyErr_Format(state(module)->error, "%s: must be a buffer of %s (array.array, bytearray, memoryview or numpy), got %S",
                 name, element_name(element), type_name ? type_name : Py_None);
    Py_XDECREF(type_name);
    return false;
  }
  int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT;
  if (writable) flags |= PyBUF_WRITABLE;
  if (PyObject_GetBuffer(object, &view_, flags) != 0) {
    PyErr_Clear();
    PyErr_Format(state(module)->error, "%s: must be a C-contiguous%s buffer of %s", name,
                 writable ? ", writable" : "", element_name(element));
    return false;
  }
  held_ = true;
  const std::string f = plain_format(view_.format);
  const bool raw_bytes = format_matches(f, view_.itemsize, Element::uint8);
  const std::size_t element_size = element == Element::uint8 ? 1 : 4;
  if (!format_matches(f, view_.itemsize, element) && !raw_bytes) {
    PyErr_Format(state(module)->error, "%s: must hold %s values, got format '%s' (%zd bytes per item)", name,
                 element_name(element), f.c_str(), view_.itemsize);
    release();
    return false;
  }
  const std::size_t bytes = static_cast<std::size_t>(view_.len);
  const std::size_t items = bytes / element_size;
  if (bytes % element_size != 0 || items % static_cast<std::size_t>(components) != 0) {
    PyErr_Format(state(module)->error, "%s: has %zu values, which is not a whole number of %d-value elements",
                 name, bytes / element_size, components);
    release();
    return false;
  }
  if (!raw_bytes && view_.ndim == 2 && view_.shape && view_.shape[1] != components) {
    PyErr_Format(state(module)->error, "%s: has shape (%zd, %zd) but must have shape (n, %d)", name, view_.shape[0],
                 view_.shape[1], components);
    release();
    return false;
  }
  if (!raw_bytes && view_.ndim > 2) {
    PyErr_Format(state(module)->error, "%s: must be 1- or 2-dimensional, got %d dimensions", name, view_.ndim);
    release();
    return false;
  }
  data_ = view_.buf;
  if (reinterpret_cast<std::uintptr_t>(data_) % element_size != 0) {
    if (writable) {
      PyErr_Format(state(module)->error, "%s: must be %zu-byte aligned to be written into", name, element_size);
      release();
      return false;
    }
    aligned_copy_.resize(bytes + element_size);
    // vector storage comes from operator new: aligned for any fundamental type
    std::memcpy(aligned_copy_.data(), view_.buf, bytes);
    data_ = aligned_copy_.data();
  }
  count_ = items / static_cast<std::size_t>(components);
  return true;
}

bool parse_mesh(PyObject* module, PyObject* mapping, const std::string& what, MeshBuffers& out) {
  DictArgument mesh;
  if (!mesh.open(module, mapping, what,
                 {"positions", "tri_vertices", "tri_loops", "loop_uvs", "loop_normals", "loop_tangents",
                  "tri_materials", "material_count"}))
    return false;
  struct Spec {
    const char* key;
    Buffer* buffer;
    Element element;
    int components;
    bool required;
  };
  const Spec specs[] = {
      {"positions", &out.positions, Element::float32, 3, true},
      {"tri_vertices", &out.tri_vertices, Element::int32, 3, true},
      {"tri_loops", &out.tri_loops, Element::int32, 3, false},
      {"loop_uvs", &out.loop_uvs, Element::float32, 2, false},
      {"loop_normals", &out.loop_normals, Element::float32, 3, false},
      {"loop_tangents", &out.loop_tangents, Element::float32, 4, false},
      {"tri_materials", &out.tri_materials, Element::int32, 1, false},
  };
  for (const Spec& spec : specs) {
    PyObject* item = spec.required ? mesh.require(spec.key) : mesh.get(spec.key);
    if (!item) {
      if (spec.required) return false;
      continue;
    }
    if (!spec.buffer->acquire(module, item, mesh.path(spec.key).c_str(), spec.element, spec.components)) return false;
  }
  MeshView& v = out.view;
  v = MeshView{};
  v.positions = out.positions.floats();
  v.vertex_count = out.positions.count();
  v.tri_vertices = out.tri_vertices.ints();
  v.triangle_count = out.tri_vertices.count();
  // loop arrays must agree with each other on the number of corners
  std::size_t loops = 0;
  const char* loops_from = nullptr;
  for (const Spec& spec : specs) {
    if (spec.buffer == &out.positions || spec.buffer == &out.tri_vertices || spec.buffer == &out.tri_loops ||
        spec.buffer == &out.tri_materials || !spec.buffer->held())
      continue;
    if (loops_from && spec.buffer->count() != loops)
      return fail(module, mesh.path(spec.key),
                  "has " + std::to_string(spec.buffer->count()) + " corners but " + loops_from + " has " +
                      std::to_string(loops));
    loops = spec.buffer->count();
    loops_from = spec.key;
  }
  if (out.tri_loops.held()) {
    if (out.tri_loops.count() != v.triangle_count)
      return fail(module, mesh.path("tri_loops"),
                  "has " + std::to_string(out.tri_loops.count()) + " triangles but tri_vertices has " +
                      std::to_string(v.triangle_count));
    v.tri_loops = out.tri_loops.ints();
  }
  v.loop_count = loops;
  if (out.loop_uvs.held()) v.loop_uvs = out.loop_uvs.floats();
  if (out.loop_normals.held()) v.loop_normals = out.loop_normals.floats();
  if (out.loop_tangents.held()) v.loop_tangents = out.loop_tangents.floats();
  if (out.tri_materials.held()) {
    if (out.tri_materials.count() != v.triangle_count)
      return fail(module, mesh.path("tri_materials"),
                  "has " + std::to_string(out.tri_materials.count()) + " values but there are " +
                      std::to_string(v.triangle_count) + " triangles");
    v.tri_materials = out.tri_materials.ints();
  }
  if (PyObject* count = mesh.get("material_count"))
    if (!read_int(module, count, mesh.path("material_count"), v.material_count, 0, max_materials)) return false;
  const strata::Status valid = v.validate(what.empty() ? "mesh" : what);
  if (!valid.ok()) {
    raise_status(module, valid);
    return false;
  }
  return true;
}

namespace {

// a C-contiguous buffer of `length` single-byte items
bool is_byte_buffer(PyObject* object, std::size_t length) {
  if (PyObject_CheckBuffer(object) == 0) return false;
  Py_buffer view;
  if (PyObject_GetBuffer(object, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) != 0) {
    PyErr_Clear();
    return false;
  }
  const bool bytes = view.itemsize == 1 && static_cast<std::size_t>(view.len) == length;
  PyBuffer_Release(&view);
  return bytes;
}

}  // namespace

bool read_image_tuple(PyObject* module, PyObject* value, const std::string& path, bool with_srgb, Buffer& pixels,
                      strata::ImageView& out) {
  const Py_ssize_t size = PyTuple_Check(value) ? PyTuple_Size(value) : -1;
  if (size != 3 && !(with_srgb && size == 4))
    return fail(module, path,
                std::string("must be None, an image path or a tuple (pixels, width, height") +
                    (with_srgb ? "[, srgb])" : ")") + ", got " + describe(value));
  int width = 0, height = 0;
  if (!read_int(module, PyTuple_GetItem(value, 1), item_path(path, 1), width, 0, INT32_MAX) ||
      !read_int(module, PyTuple_GetItem(value, 2), item_path(path, 2), height, 0, INT32_MAX))
    return false;
  const strata::Status limits = strata::check_image_size(width, height, path);
  if (!limits.ok()) {
    raise_status(module, limits);
    return false;
  }
  if (size == 4 && !read_bool(module, PyTuple_GetItem(value, 3), item_path(path, 3), out.srgb)) return false;
  const std::string pixels_path = item_path(path, 0);
  PyObject* object = PyTuple_GetItem(value, 0);
  const std::size_t expected = std::size_t(width) * std::size_t(height);
  // an 8-bit image's bytes (read_image_bytes): a buffer of single bytes, 4 a pixel; any other
  // buffer holds float32 pixels (raw bytes of 16 a pixel included, as everywhere)
  const bool bytes = is_byte_buffer(object, expected * 4);
  if (!pixels.acquire(module, object, pixels_path.c_str(), bytes ? Element::uint8 : Element::float32, 4))
    return false;
  if (pixels.count() != expected)
    return fail(module, pixels_path, "holds " + std::to_string(pixels.count()) + " RGBA pixels but " +
                                         std::to_string(width) + " x " + std::to_string(height) + " needs " +
                                         std::to_string(expected));
  if (bytes)
    out.bytes = pixels.bytes();
  else
    out.rgba = pixels.floats();
  out.width = width;
  out.height = height;
  return true;
}

bool parse_progress(PyObject* module, PyObject* object, strata::Progress** out) {
  *out = nullptr;
  if (!object || object == Py_None) return true;
  if (!PyObject_TypeCheck(object, reinterpret_cast<PyTypeObject*>(state(module)->progress_type))) {
    PyErr_SetString(PyExc_TypeError, "progress must be a strata.Progress or None");
    return false;
  }
  *out = &reinterpret_cast<ProgressObject*>(object)->progress;
  return true;
}

strata::Status run_without_gil(PyObject* progress_object, const std::function<strata::Status()>& work) {
  Py_XINCREF(progress_object);
  strata::Status status;
  Py_BEGIN_ALLOW_THREADS
  try {
    status = work();
  } catch (const std::bad_alloc&) {
    status = strata::Status::memory("out of memory");
  } catch (const std::exception& e) {
    status = strata::Status::invalid(std::string("internal error: ") + e.what());
  } catch (...) {
    status = strata::Status::invalid("internal error: unknown exception");
  }
  Py_END_ALLOW_THREADS
  Py_XDECREF(progress_object);
  return status;
}

bool set_item(PyObject* dict, const char* key, PyObject* value) {
  if (!value) return false;
  const int rc = PyDict_SetItemString(dict, key, value);
  Py_DECREF(value);
  return rc == 0;
}

PyObject* string_list(const std::vector<std::string>& items) {
  PyObject* list = PyList_New(0);
  if (!list) return nullptr;
  for (const auto& s : items) {
    PyObject* text = PyUnicode_DecodeUTF8(s.data(), Py_ssize_t(s.size()), "replace");
    if (!text || PyList_Append(list, text) < 0) {
      Py_XDECREF(text);
      Py_DECREF(list);
      return nullptr;
    }
    Py_DECREF(text);
  }
  return list;
}

PyObject* float_tuple(const float* values, int count) {
  PyObject* tuple = PyTuple_New(count);
  if (!tuple) return nullptr;
  for (int i = 0; i < count; ++i) {
    PyObject* item = PyFloat_FromDouble(values[i]);
    if (!item) {
      Py_DECREF(tuple);
      return nullptr;
    }
    PyTuple_SetItem(tuple, i, item);
  }
  return tuple;
}

PyObject* typed_array(const void* data, std::size_t bytes, const char* typecode) {
  PyObject* array_module = PyImport_ImportModule("array");
  if (!array_module) return nullptr;
  PyObject* result = PyObject_CallMethod(array_module, "array", "s", typecode);
  Py_DECREF(array_module);
  if (!result) return nullptr;
  PyObject* raw = PyBytes_FromStringAndSize(static_cast<const char*>(data), static_cast<Py_ssize_t>(bytes));
  PyObject* done = raw ? PyObject_CallMethod(result, "frombytes", "O", raw) : nullptr;
  Py_XDECREF(raw);
  if (!done) {
    Py_DECREF(result);
    return nullptr;
  }
  Py_DECREF(done);
  return result;
}

}  // namespace strata::py
