// The argument readers of arguments.hpp: one message format, one rule per kind of value.
#include "arguments.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "binding.hpp"

namespace strata::py {

std::string item_path(const std::string& path, std::size_t index, const std::string& name) {
  std::string out = path + "[" + std::to_string(index) + "]";
  if (!name.empty()) out += " ('" + name + "')";
  return out;
}

std::string named_item_path(const std::string& path, std::size_t index, PyObject* item) {
  PyObject* name = PyDict_Check(item) ? PyDict_GetItemString(item, "name") : nullptr;  // borrowed
  const char* text = name && PyUnicode_Check(name) ? PyUnicode_AsUTF8AndSize(name, nullptr) : nullptr;
  PyErr_Clear();
  return item_path(path, index, text ? text : "");
}

std::string key_path(const std::string& path, const char* key) { return path.empty() ? key : path + "." + key; }

namespace {

std::string type_name(PyObject* value) {
  PyObject* name = PyType_GetName(Py_TYPE(value));
  const char* text = name ? PyUnicode_AsUTF8AndSize(name, nullptr) : nullptr;
  std::string out = text ? text : "object";
  Py_XDECREF(name);
  PyErr_Clear();
  return out;
}

std::string number_text(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}

}  // namespace

std::string describe(PyObject* value) {
  if (value == Py_None) return "None";
  if (PyBool_Check(value)) return value == Py_True ? "True" : "False";
  const std::string type = type_name(value);
  const char* article = std::strchr("aeiou", type[0]) ? "an " : "a ";
  if (PyFloat_Check(value)) return article + type + " (" + number_text(PyFloat_AsDouble(value)) + ")";
  return article + type;
}

bool fail(PyObject* module, const std::string& path, const std::string& problem) {
  raise_error(module, path + ": " + problem);
  return false;
}

namespace {

std::string range_text(double min, double max) {
  if (min > -unbounded && max < unbounded) return " from " + number_text(min) + " to " + number_text(max);
  if (min > -unbounded) return " of at least " + number_text(min);
  if (max < unbounded) return " of at most " + number_text(max);
  return "";
}

// the value as a double with no exception set, or false when it is not a number
bool as_double(PyObject* value, double& out) {
  if (PyUnicode_Check(value) || PyBytes_Check(value) || value == Py_None) return false;
  out = PyFloat_AsDouble(value);
  if (out == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    return false;
  }
  return true;
}

}  // namespace

bool read_number(PyObject* module, PyObject* value, const std::string& path, double& out, double min, double max) {
  const std::string expected = "must be a finite number" + range_text(min, max);
  if (!as_double(value, out)) return fail(module, path, expected + ", got " + describe(value));
  if (!std::isfinite(out) || out < min || out > max) return fail(module, path, expected + ", got " + number_text(out));
  return true;
}

bool read_float(PyObject* module, PyObject* value, const std::string& path, float& out, double min, double max) {
  double v = 0;
  if (!read_number(module, value, path, v, min, max)) return false;
  out = static_cast<float>(v);
  if (!std::isfinite(out)) return fail(module, path, "must fit a 32-bit float, got " + number_text(v));
  return true;
}

bool read_integer(PyObject* module, PyObject* value, const std::string& path, long long& out, long long min,
                  long long max) {
  const std::string expected = "must be a whole number from " + std::to_string(min) + " to " + std::to_string(max);
  PyObject* index = PyFloat_Check(value) ? nullptr : PyNumber_Index(value);  // int, bool, numpy integers
  if (!index) {
    PyErr_Clear();
    return fail(module, path, expected + ", got " + describe(value));
  }
  int overflow = 0;
  out = PyLong_AsLongLongAndOverflow(index, &overflow);
  Py_DECREF(index);
  if (out == -1 && PyErr_Occurred()) {
    PyErr_Clear();
    return fail(module, path, expected);
  }
  if (overflow || out < min || out > max)
    return fail(module, path, expected + ", got " + (overflow ? std::string("a larger one") : std::to_string(out)));
  return true;
}

bool read_bool(PyObject* module, PyObject* value, const std::string& path, bool& out) {
  if (PyBool_Check(value)) {
    out = value == Py_True;
    return true;
  }
  long long v = 0;
  PyObject* index = PyFloat_Check(value) ? nullptr : PyNumber_Index(value);
  if (index) {
    v = PyLong_AsLongLong(index);
    Py_DECREF(index);
  }
  PyErr_Clear();
  if (!index || (v != 0 && v != 1)) return fail(module, path, "must be True or False, got " + describe(value));
  out = v == 1;
  return true;
}

bool read_string(PyObject* module, PyObject* value, const std::string& path, std::string& out) {
  if (!PyUnicode_Check(value)) return fail(module, path, "must be a str, got " + describe(value));
  Py_ssize_t size = 0;
  const char* text = PyUnicode_AsUTF8AndSize(value, &size);
  if (!text) {
    PyErr_Clear();
    return fail(module, path, "must be a str that encodes as UTF-8");
  }
  out.assign(text, static_cast<std::size_t>(size));
  return true;
}

bool read_path(PyObject* module, PyObject* value, const std::string& path, std::string& out) {
  PyObject* encoded = nullptr;  // the file system encoding, as open() does it
  if (!PyUnicode_FSConverter(value, &encoded)) {
    PyErr_Clear();
    return fail(module, path, "must be a path (str or os.PathLike), got " + describe(value));
  }
  char* bytes = nullptr;
  Py_ssize_t size = 0;
  const bool ok = PyBytes_AsStringAndSize(encoded, &bytes, &size) == 0;
  if (ok) out.assign(bytes, static_cast<std::size_t>(size));
  Py_DECREF(encoded);
  if (!ok) {
    PyErr_Clear();
    return fail(module, path, "must be a path without NUL characters");
  }
  if (out.empty()) return fail(module, path, "must not be an empty path");
  return true;
}

bool read_choice(PyObject* module, PyObject* value, const std::string& path, std::initializer_list<const char*> choices,
                 int& out) {
  const char* text = PyUnicode_Check(value) ? PyUnicode_AsUTF8AndSize(value, nullptr) : nullptr;
  PyErr_Clear();
  std::string list;
  int i = 0;
  for (const char* choice : choices) {
    if (text && std::strcmp(text, choice) == 0) {
      out = i;
      return true;
    }
    list += std::string(list.empty() ? "'" : ", '") + choice + "'";
    ++i;
  }
  const std::string got = text ? "'" + std::string(text) + "'" : describe(value);
  return fail(module, path, "must be one of " + list + ", got " + got);
}

bool read_numbers(PyObject* module, PyObject* value, const std::string& path, float* out, std::size_t min_count,
                  std::size_t max_count, std::size_t* count) {
  const std::string expected =
      "must be a sequence of " + std::to_string(min_count) +
      (max_count > min_count ? " or " + std::to_string(max_count) : std::string()) + " finite numbers";
  if (PyUnicode_Check(value) || PyBytes_Check(value) || !PySequence_Check(value))
    return fail(module, path, expected + ", got " + describe(value));
  const Py_ssize_t n = PySequence_Size(value);
  if (n < 0) {
    PyErr_Clear();
    return fail(module, path, expected + ", got " + describe(value));
  }
  if (std::size_t(n) < min_count || std::size_t(n) > max_count)
    return fail(module, path, expected + ", got " + std::to_string(n));
  for (Py_ssize_t i = 0; i < n; ++i) {
    PyObject* item = PySequence_GetItem(value, i);
    if (!item) {
      PyErr_Clear();
      return fail(module, path, expected);
    }
    const bool ok = read_float(module, item, item_path(path, std::size_t(i)), out[i]);
    Py_DECREF(item);
    if (!ok) return false;
  }
  if (count) *count = std::size_t(n);
  return true;
}

bool read_matrix(PyObject* module, PyObject* value, const std::string& path, float out[16]) {
  if (PyObject_CheckBuffer(value)) {
    Buffer buffer;
    if (!buffer.acquire(module, value, path.c_str(), Element::float32, 1)) return false;
    if (buffer.count() != 16)
      return fail(module, path, "must hold 16 float32 values, got " + std::to_string(buffer.count()));
    for (int i = 0; i < 16; ++i)
      if (!std::isfinite(buffer.floats()[i]))
        return fail(module, item_path(path, std::size_t(i)), "must be a finite number, got " +
                                                                 number_text(buffer.floats()[i]));
    std::memcpy(out, buffer.floats(), 16 * sizeof(float));
    return true;
  }
  const char* expected = "must be a 4x4 matrix: 16 numbers row by row, or 4 rows of 4 (a mathutils.Matrix)";
  if (PyUnicode_Check(value) || !PySequence_Check(value)) return fail(module, path, expected + (", got " + describe(value)));
  const Py_ssize_t n = PySequence_Size(value);
  if (n == 16) return read_numbers(module, value, path, out, 16, 16);
  if (n != 4) {
    PyErr_Clear();
    return fail(module, path, expected);
  }
  for (Py_ssize_t r = 0; r < 4; ++r) {
    PyObject* row = PySequence_GetItem(value, r);
    if (!row) {
      PyErr_Clear();
      return fail(module, path, expected);
    }
    const bool ok = read_numbers(module, row, item_path(path, std::size_t(r)), out + r * 4, 4, 4);
    Py_DECREF(row);
    if (!ok) return false;
  }
  return true;
}

bool read_list(PyObject* module, PyObject* value, const std::string& path, std::size_t max_count, std::size_t& count,
               const char* of_what) {
  if (!PyList_Check(value) && !PyTuple_Check(value))
    return fail(module, path, std::string("must be a list of ") + of_what + ", got " + describe(value));
  const Py_ssize_t n = PySequence_Size(value);
  if (n < 0) return false;
  if (std::size_t(n) > max_count)
    return fail(module, path, "holds " + std::to_string(n) + " " + of_what + "; at most " + std::to_string(max_count) +
                                  " are supported");
  count = std::size_t(n);
  return true;
}

bool DictArgument::open(PyObject* module, PyObject* value, const std::string& path,
                        std::initializer_list<const char*> keys) {
  module_ = module;
  path_ = path;
  dict_ = nullptr;
  if (!PyDict_Check(value)) return fail(module, path, "must be a dict, got " + describe(value));
  PyObject *key = nullptr, *item = nullptr;
  Py_ssize_t pos = 0;
  while (PyDict_Next(value, &pos, &key, &item)) {
    const char* text = PyUnicode_Check(key) ? PyUnicode_AsUTF8AndSize(key, nullptr) : nullptr;
    PyErr_Clear();
    bool known = false;
    for (const char* k : keys) known |= text && std::strcmp(text, k) == 0;
    if (!known) {
      std::string list;
      for (const char* k : keys) list += std::string(list.empty() ? "" : ", ") + k;
      const std::string name = text ? "'" + std::string(text) + "'" : describe(key);
      return fail(module, path, "unknown key " + name + " (expected " + list + ")");
    }
  }
  dict_ = value;
  return true;
}

PyObject* DictArgument::get(const char* key) const {
  PyObject* item = dict_ ? PyDict_GetItemString(dict_, key) : nullptr;  // borrowed, never raises
  return item == Py_None ? nullptr : item;
}

PyObject* DictArgument::require(const char* key) const {
  PyObject* item = get(key);
  if (!item) fail(module_, path(key), "is required");
  return item;
}

}  // namespace strata::py
