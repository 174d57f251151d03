#include "io/hdf5/hdf5_file.hpp"

#include "core/error.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <fstream>
#include <mutex>

namespace amrvr::io::hdf5 {
namespace {

// Metadata (boxes, offsets) beyond this many elements is a corrupt or hostile file, not a
// hierarchy: refused before anything is allocated for it.
constexpr hsize_t kMaxMetadataElements = hsize_t{1} << 27;

std::mutex& library_mutex() {
  static std::mutex m;
  return m;
}

// One HDF5 identifier, closed with the function its kind needs.
class Id {
public:
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Id() {
    if (id_ >= 0) (void)close_(id_);
  }
  Id(Id&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id& operator=(Id&&) = delete;
  [[nodiscard]] hid_t get() const { return id_; }
  [[nodiscard]] bool ok() const { return id_ >= 0; }

private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

void silence_library() {
  static std::once_flag once;
  std::call_once(once, [] { (void)H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

std::string class_name(H5T_class_t c) {
  switch (c) {
  case H5T_INTEGER:
    return "an integer";
  case H5T_FLOAT:
    return "a float";
  case H5T_STRING:
    return "a string";
  case H5T_COMPOUND:
    return "a compound";
  case H5T_ARRAY:
    return "an array type";
  default:
    return "another type";
  }
}

// The memory type of a Chombo box: the file's compound converts to it by member name.
Id box_memory_type() {
  Id t(H5Tcreate(H5T_COMPOUND, 6 * sizeof(std::int64_t)), H5Tclose);
  static constexpr std::array<const char*, 6> names{"lo_i", "lo_j", "lo_k", "hi_i", "hi_j", "hi_k"};
  for (std::size_t i = 0; i < names.size(); ++i)
    (void)H5Tinsert(t.get(), names[i], i * sizeof(std::int64_t), H5T_NATIVE_INT64);
  return t;
}

bool is_box_type(hid_t type) {
  if (H5Tget_class(type) != H5T_COMPOUND || H5Tget_nmembers(type) != 6) return false;
  for (const char* n : {"lo_i", "lo_j", "lo_k", "hi_i", "hi_j", "hi_k"}) {
    const int i = H5Tget_member_index(type, n);
    if (i < 0 || H5Tget_member_class(type, static_cast<unsigned>(i)) != H5T_INTEGER) return false;
  }
  return true;
}

amr::Box box_of(const std::int64_t* v, const File& f, const std::string& object) {
  for (int d = 0; d < 6; ++d)
    if (v[d] < -(std::int64_t{1} << 30) || v[d] > (std::int64_t{1} << 30))
      f.fail(object, "expected box corners within ±2^30, got " + std::to_string(v[d]));
  amr::Box b;
  for (int d = 0; d < 3; ++d) {
    b.lo[d] = static_cast<int>(v[d]);
    b.hi[d] = static_cast<int>(v[d + 3]);
  }
  return b;
}

// Whether `object` exists; H5Lexists needs every parent to exist, so one component at a time.
// The caller holds the library lock.
bool exists(hid_t file, const std::string& object) {
  std::string prefix;
  std::size_t pos = 0;
  while (pos <= object.size()) {
    const std::size_t slash = object.find('/', pos);
    const std::string part =
        object.substr(pos, slash == std::string::npos ? std::string::npos : slash - pos);
    if (!part.empty()) {
      prefix += (prefix.empty() ? "" : "/") + part;
      if (H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    }
    if (slash == std::string::npos) break;
    pos = slash + 1;
  }
  return true;
}

// A string as HDF5 stores one: up to the first NUL, trailing blanks removed (Fortran pads).
std::string trimmed(const char* p, std::size_t max) {
  std::size_t n = 0;
  while (n < max && p[n] != '\0')
    ++n;
  while (n > 0 && p[n - 1] == ' ')
    --n;
  return {p, n};
}

// Reads `n` strings of `type` through `read` (an H5Aread or H5Dread into a buffer of the memory
// type given); the caller holds the lock.
template <class Read>
std::vector<std::string> read_string_elements(const File& f, const std::string& where, hid_t type,
                                              hsize_t n, Read read) {
  Id mem(H5Tcopy(H5T_C_S1), H5Tclose);
  // The file's character set: HDF5 does not convert UTF-8 (h5py's str) to ASCII.
  (void)H5Tset_cset(mem.get(), H5Tget_cset(type));
  std::vector<std::string> out;
  out.reserve(n);
  if (H5Tis_variable_str(type) > 0) {
    (void)H5Tset_size(mem.get(), H5T_VARIABLE);
    std::vector<char*> p(n, nullptr);
    if (n > 0 && read(mem.get(), static_cast<void*>(p.data())) < 0)
      f.fail(where, "expected readable strings, got a read error");
    for (char* s : p) {
      out.push_back(s == nullptr ? std::string() : trimmed(s, std::string::npos));
      if (s != nullptr) (void)H5free_memory(s);
    }
    return out;
  }
  const std::size_t size = H5Tget_size(type);
  if (size == 0 || size > 4096) f.fail(where, "expected strings of 1..4096 bytes");
  // One byte more than the file's: a null-terminated memory type of the same size would drop the
  // last character of a null-padded string (numpy's and Fortran's).
  const std::size_t stride = size + 1;
  (void)H5Tset_size(mem.get(), stride);
  std::vector<char> buf(n * stride);
  if (n > 0 && read(mem.get(), static_cast<void*>(buf.data())) < 0)
    f.fail(where, "expected readable strings, got a read error");
  for (hsize_t i = 0; i < n; ++i)
    out.push_back(trimmed(buf.data() + i * stride, stride));
  return out;
}

} // namespace

bool has_hdf5_signature(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<char, 8> sig{};
  if (!in.read(sig.data(), sig.size())) return false;
  return sig == std::array<char, 8>{'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
}

File::File(const std::filesystem::path& path) : path_(path) {
  const std::lock_guard lock(library_mutex());
  silence_library();
  if (!std::filesystem::is_regular_file(path_))
    throw DataError(path_.string() + ": expected an HDF5 file, got " +
                    (std::filesystem::exists(path_) ? "something else" : "no such file"));
  id_ = H5Fopen(path_.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id_ < 0)
    throw DataError(path_.string() + ": expected an HDF5 file, got one libhdf5 cannot open " +
                    "(truncated, or not HDF5)");
}

File::~File() {
  const std::lock_guard lock(library_mutex());
  if (id_ >= 0) (void)H5Fclose(id_);
}

void File::fail(const std::string& object, const std::string& what) const {
  throw DataError(path_.string() + ": " + object + ": " + what);
}

bool File::has(const std::string& object) const {
  const std::lock_guard lock(library_mutex());
  return exists(id_, object);
}

bool File::has_attribute(const std::string& object, const std::string& name) const {
  const std::lock_guard lock(library_mutex());
  if (object != "/" && !exists(id_, object)) return false;
  return H5Aexists_by_name(id_, object.c_str(), name.c_str(), H5P_DEFAULT) > 0;
}

namespace {

// An open attribute with its type class and element count; fails naming it when missing.
struct Attribute {
  Id attr, type, space;
  H5T_class_t cls;
  hssize_t points;
};

Attribute open_attribute(hid_t file, const File& f, const std::string& object,
                         const std::string& name) {
  const std::string where = object == "/" ? "attribute " + name : object + " attribute " + name;
  if ((object != "/" && !exists(file, object)) ||
      H5Aexists_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT) <= 0)
    f.fail(where, "expected it to exist, got none");
  Id a(H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) f.fail(where, "expected a readable attribute, got one libhdf5 cannot open");
  Id t(H5Aget_type(a.get()), H5Tclose);
  Id s(H5Aget_space(a.get()), H5Sclose);
  const H5T_class_t cls = H5Tget_class(t.get());
  const hssize_t n = H5Sget_simple_extent_npoints(s.get());
  return {std::move(a), std::move(t), std::move(s), cls, n};
}

} // namespace

std::int64_t File::attribute_int(const std::string& object, const std::string& name) const {
  const std::lock_guard lock(library_mutex());
  const Attribute a = open_attribute(id_, *this, object, name);
  if (a.cls != H5T_INTEGER || a.points != 1)
    fail(object + " attribute " + name,
         "expected one integer, got " + class_name(a.cls) + " of " + std::to_string(a.points));
  std::int64_t v = 0;
  if (H5Aread(a.attr.get(), H5T_NATIVE_INT64, &v) < 0)
    fail(object + " attribute " + name, "expected a readable integer, got a read error");
  return v;
}

double File::attribute_double(const std::string& object, const std::string& name) const {
  const std::lock_guard lock(library_mutex());
  const Attribute a = open_attribute(id_, *this, object, name);
  if ((a.cls != H5T_FLOAT && a.cls != H5T_INTEGER) || a.points != 1)
    fail(object + " attribute " + name,
         "expected one number, got " + class_name(a.cls) + " of " + std::to_string(a.points));
  double v = 0;
  if (H5Aread(a.attr.get(), H5T_NATIVE_DOUBLE, &v) < 0)
    fail(object + " attribute " + name, "expected a readable number, got a read error");
  return v;
}

std::string File::attribute_string(const std::string& object, const std::string& name) const {
  const std::lock_guard lock(library_mutex());
  const Attribute a = open_attribute(id_, *this, object, name);
  const std::string where = object + " attribute " + name;
  if (a.cls != H5T_STRING || a.points != 1)
    fail(where, "expected a string, got " + class_name(a.cls) + " of " + std::to_string(a.points));
  return read_string_elements(*this, where, a.type.get(), 1,
                              [&](hid_t mem, void* p) { return H5Aread(a.attr.get(), mem, p); })[0];
}

std::vector<std::int64_t> File::attribute_ints(const std::string& object, const std::string& name,
                                               std::size_t count) const {
  const std::lock_guard lock(library_mutex());
  const Attribute a = open_attribute(id_, *this, object, name);
  const std::string where = object + " attribute " + name;
  std::vector<std::int64_t> v(count);
  if (a.cls == H5T_INTEGER && a.points == static_cast<hssize_t>(count)) {
    if (H5Aread(a.attr.get(), H5T_NATIVE_INT64, v.data()) < 0)
      fail(where, "expected readable integers, got a read error");
    return v;
  }
  if (a.cls == H5T_COMPOUND && a.points == 1 &&
      H5Tget_nmembers(a.type.get()) == static_cast<int>(count)) {
    // Same member names, each as int64: HDF5 converts member by member.
    Id mem(H5Tcreate(H5T_COMPOUND, count * sizeof(std::int64_t)), H5Tclose);
    for (unsigned i = 0; i < count; ++i) {
      if (H5Tget_member_class(a.type.get(), i) != H5T_INTEGER)
        fail(where, "expected a compound of integers");
      char* n = H5Tget_member_name(a.type.get(), i);
      (void)H5Tinsert(mem.get(), n, i * sizeof(std::int64_t), H5T_NATIVE_INT64);
      (void)H5free_memory(n);
    }
    if (H5Aread(a.attr.get(), mem.get(), v.data()) < 0)
      fail(where, "expected readable integers, got a read error");
    return v;
  }
  fail(where, "expected " + std::to_string(count) + " integers, got " + class_name(a.cls) + " of " +
                  std::to_string(a.points));
}

std::vector<double> File::attribute_doubles(const std::string& object, const std::string& name,
                                            std::size_t count) const {
  const std::lock_guard lock(library_mutex());
  const Attribute a = open_attribute(id_, *this, object, name);
  const std::string where = object + " attribute " + name;
  if ((a.cls != H5T_FLOAT && a.cls != H5T_INTEGER) || a.points != static_cast<hssize_t>(count))
    fail(where, "expected " + std::to_string(count) + " numbers, got " + class_name(a.cls) +
                    " of " + std::to_string(a.points));
  std::vector<double> v(count);
  if (count > 0 && H5Aread(a.attr.get(), H5T_NATIVE_DOUBLE, v.data()) < 0)
    fail(where, "expected readable numbers, got a read error");
  return v;
}

std::vector<std::string> File::attribute_strings(const std::string& object,
                                                 const std::string& name) const {
  const std::lock_guard lock(library_mutex());
  const Attribute a = open_attribute(id_, *this, object, name);
  const std::string where = object + " attribute " + name;
  if (a.cls != H5T_STRING || a.points < 0 || a.points > (1 << 20))
    fail(where, "expected strings, got " + class_name(a.cls) + " of " + std::to_string(a.points));
  return read_string_elements(*this, where, a.type.get(), static_cast<hsize_t>(a.points),
                              [&](hid_t mem, void* p) { return H5Aread(a.attr.get(), mem, p); });
}

amr::Box File::attribute_box(const std::string& object, const std::string& name) const {
  const std::lock_guard lock(library_mutex());
  const Attribute a = open_attribute(id_, *this, object, name);
  const std::string where = object + " attribute " + name;
  if (a.points != 1 || !is_box_type(a.type.get()))
    fail(where, "expected a box {lo_i, lo_j, lo_k, hi_i, hi_j, hi_k}, got " + class_name(a.cls));
  const Id mem = box_memory_type();
  std::array<std::int64_t, 6> v{};
  if (H5Aread(a.attr.get(), mem.get(), v.data()) < 0)
    fail(where, "expected a readable box, got a read error");
  return box_of(v.data(), *this, where);
}

namespace {

struct Dataset {
  Id set, type, space;
  H5T_class_t cls;
  std::vector<hsize_t> dims;
  [[nodiscard]] hsize_t elements() const {
    hsize_t n = 1;
    for (const hsize_t d : dims)
      n *= d;
    return n;
  }
};

constexpr int kMaxRank = 8;

Dataset open_any_dataset(hid_t file, const File& f, const std::string& name) {
  if (!exists(file, name)) f.fail(name, "expected a dataset, got none");
  Id d(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.ok()) f.fail(name, "expected a dataset, got something libhdf5 cannot open as one");
  Id t(H5Dget_type(d.get()), H5Tclose);
  Id s(H5Dget_space(d.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(s.get());
  if (rank < 0 || rank > kMaxRank)
    f.fail(name, "expected a simple dataspace of rank 0.." + std::to_string(kMaxRank) + ", got " +
                     std::to_string(rank));
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) (void)H5Sget_simple_extent_dims(s.get(), dims.data(), nullptr);
  const H5T_class_t cls = H5Tget_class(t.get());
  return {std::move(d), std::move(t), std::move(s), cls, std::move(dims)};
}

Dataset open_dataset_1d(hid_t file, const File& f, const std::string& name) {
  Dataset d = open_any_dataset(file, f, name);
  if (d.dims.size() != 1)
    f.fail(name, "expected one dimension, got " + std::to_string(d.dims.size()));
  return d;
}

template <class Dims> std::string shape_text(const Dims& dims) {
  std::string s = "[";
  for (std::size_t i = 0; i < dims.size(); ++i) {
    if (i > 0) s += ", ";
    s += static_cast<std::int64_t>(dims[i]) < 0 ? "any" : std::to_string(dims[i]);
  }
  return s + "]";
}

// The rank and every extent that `expected` fixes (-1: any).
void check_extents(const File& f, const std::string& name, const Dataset& d,
                   const std::vector<std::int64_t>& expected) {
  bool ok = d.dims.size() == expected.size();
  for (std::size_t i = 0; ok && i < expected.size(); ++i)
    ok = expected[i] < 0 || static_cast<hsize_t>(expected[i]) == d.dims[i];
  if (!ok) f.fail(name, "expected shape " + shape_text(expected) + ", got " + shape_text(d.dims));
}

// check_extents, and a size metadata can have.
void check_shape(const File& f, const std::string& name, const Dataset& d,
                 const std::vector<std::int64_t>& expected) {
  check_extents(f, name, d, expected);
  if (d.elements() > kMaxMetadataElements)
    f.fail(name, "expected at most 2^27 entries, got " + std::to_string(d.elements()));
}

} // namespace

namespace {

// A selection of a float dataset into `out` (sized to it). float32 is read as float32 and widened
// here: libhdf5 converting it to double allocates and clears a 1 MiB conversion buffer on every
// call, which made reading a FLASH block of 8³ cells 20 times slower than reading it unconverted.
herr_t read_as_doubles(const Dataset& d, hid_t mem_space, hid_t file_space,
                       std::vector<double>& out) {
  if (d.cls == H5T_FLOAT && H5Tget_size(d.type.get()) == sizeof(float)) {
    std::vector<float> f(out.size());
    const herr_t e =
        H5Dread(d.set.get(), H5T_NATIVE_FLOAT, mem_space, file_space, H5P_DEFAULT, f.data());
    std::copy(f.begin(), f.end(), out.begin());
    return e;
  }
  return H5Dread(d.set.get(), H5T_NATIVE_DOUBLE, mem_space, file_space, H5P_DEFAULT, out.data());
}

} // namespace

std::int64_t File::length(const std::string& dataset) const {
  const std::lock_guard lock(library_mutex());
  return static_cast<std::int64_t>(open_dataset_1d(id_, *this, dataset).dims[0]);
}

bool File::is_float(const std::string& dataset) const {
  const std::lock_guard lock(library_mutex());
  return open_any_dataset(id_, *this, dataset).cls == H5T_FLOAT;
}

std::vector<std::int64_t> File::shape(const std::string& dataset) const {
  const std::lock_guard lock(library_mutex());
  const Dataset d = open_any_dataset(id_, *this, dataset);
  return {d.dims.begin(), d.dims.end()};
}

std::vector<std::int64_t> File::read_int_array(const std::string& dataset,
                                               const std::vector<std::int64_t>& expected) const {
  const std::lock_guard lock(library_mutex());
  const Dataset d = open_any_dataset(id_, *this, dataset);
  if (d.cls != H5T_INTEGER) fail(dataset, "expected integers, got " + class_name(d.cls));
  check_shape(*this, dataset, d, expected);
  std::vector<std::int64_t> v(d.elements());
  if (!v.empty() &&
      H5Dread(d.set.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    fail(dataset, "expected " + std::to_string(v.size()) + " readable integers, got a read error");
  return v;
}

std::vector<double> File::read_double_array(const std::string& dataset,
                                            const std::vector<std::int64_t>& expected) const {
  const std::lock_guard lock(library_mutex());
  const Dataset d = open_any_dataset(id_, *this, dataset);
  if (d.cls != H5T_FLOAT) fail(dataset, "expected floats, got " + class_name(d.cls));
  check_shape(*this, dataset, d, expected);
  std::vector<double> v(d.elements());
  if (!v.empty() &&
      H5Dread(d.set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    fail(dataset, "expected " + std::to_string(v.size()) + " readable values, got a read error");
  return v;
}

std::vector<double> File::read_block(const std::string& dataset,
                                     const std::vector<std::int64_t>& start,
                                     const std::vector<std::int64_t>& count) const {
  const std::lock_guard lock(library_mutex());
  const Dataset d = open_any_dataset(id_, *this, dataset);
  if (d.cls != H5T_FLOAT) fail(dataset, "expected floats, got " + class_name(d.cls));
  const std::size_t rank = d.dims.size();
  if (start.size() != rank || count.size() != rank)
    fail(dataset,
         "expected rank " + std::to_string(start.size()) + ", got shape " + shape_text(d.dims));
  std::vector<hsize_t> s(rank), n(rank);
  hsize_t total = 1;
  for (std::size_t i = 0; i < rank; ++i) {
    if (start[i] < 0 || count[i] < 0 || static_cast<hsize_t>(start[i]) > d.dims[i] ||
        static_cast<hsize_t>(count[i]) > d.dims[i] - static_cast<hsize_t>(start[i]))
      fail(dataset, "expected a block " + shape_text(count) + " at " + shape_text(start) +
                        " to lie inside, got shape " + shape_text(d.dims));
    s[i] = static_cast<hsize_t>(start[i]);
    n[i] = static_cast<hsize_t>(count[i]);
    total *= n[i];
  }
  std::vector<double> v(total);
  if (total == 0) return v;
  Id file_space(H5Dget_space(d.set.get()), H5Sclose);
  Id mem_space(H5Screate_simple(static_cast<int>(rank), n.data(), nullptr), H5Sclose);
  if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, s.data(), nullptr, n.data(), nullptr) <
          0 ||
      read_as_doubles(d, mem_space.get(), file_space.get(), v) < 0)
    fail(dataset, "expected a readable block " + shape_text(count) + " at " + shape_text(start) +
                      ", got a read error (a truncated file?)");
  return v;
}

std::vector<std::string> File::read_strings(const std::string& dataset) const {
  const std::lock_guard lock(library_mutex());
  const Dataset d = open_any_dataset(id_, *this, dataset);
  if (d.cls != H5T_STRING) fail(dataset, "expected strings, got " + class_name(d.cls));
  check_shape(*this, dataset, d, std::vector<std::int64_t>(d.dims.size(), -1));
  return read_string_elements(*this, dataset, d.type.get(), d.elements(), [&](hid_t mem, void* p) {
    return H5Dread(d.set.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, p);
  });
}

std::vector<std::pair<std::string, double>>
File::read_name_values(const std::string& dataset) const {
  const std::lock_guard lock(library_mutex());
  const Dataset d = open_dataset_1d(id_, *this, dataset);
  const hid_t t = d.type.get();
  const int name_i = d.cls == H5T_COMPOUND ? H5Tget_member_index(t, "name") : -1;
  const int value_i = d.cls == H5T_COMPOUND ? H5Tget_member_index(t, "value") : -1;
  if (name_i < 0 || value_i < 0 ||
      H5Tget_member_class(t, static_cast<unsigned>(name_i)) != H5T_STRING)
    fail(dataset, "expected a compound {name: string, value: number}, got " + class_name(d.cls));
  const H5T_class_t value_class = H5Tget_member_class(t, static_cast<unsigned>(value_i));
  if (value_class != H5T_INTEGER && value_class != H5T_FLOAT)
    fail(dataset + " member value", "expected a number, got " + class_name(value_class));
  check_shape(*this, dataset, d, {-1});
  Id name_type(H5Tget_member_type(t, static_cast<unsigned>(name_i)), H5Tclose);
  if (H5Tis_variable_str(name_type.get()) > 0)
    fail(dataset + " member name", "expected fixed-length strings, got variable-length ones");
  const std::size_t name_size = H5Tget_size(name_type.get());
  if (name_size == 0 || name_size > 4096)
    fail(dataset + " member name", "expected strings of 1..4096 bytes");
  // The records as {char[name_size + 1], double} (one byte more, as in read_string_elements):
  // HDF5 converts each member by name.
  Id str(H5Tcopy(H5T_C_S1), H5Tclose);
  const std::size_t name_bytes = name_size + 1;
  (void)H5Tset_size(str.get(), name_bytes);
  const std::size_t record = name_bytes + sizeof(double);
  Id mem(H5Tcreate(H5T_COMPOUND, record), H5Tclose);
  (void)H5Tinsert(mem.get(), "name", 0, str.get());
  (void)H5Tinsert(mem.get(), "value", name_bytes, H5T_NATIVE_DOUBLE);
  std::vector<char> buf(d.elements() * record);
  if (!buf.empty() &&
      H5Dread(d.set.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    fail(dataset, "expected readable records, got a read error");
  std::vector<std::pair<std::string, double>> out;
  out.reserve(d.elements());
  for (hsize_t i = 0; i < d.elements(); ++i) {
    const char* r = buf.data() + i * record;
    double v = 0;
    std::memcpy(&v, r + name_bytes, sizeof v);
    out.emplace_back(trimmed(r, name_bytes), v);
  }
  return out;
}

std::vector<std::pair<std::string, std::string>>
File::read_name_strings(const std::string& dataset) const {
  const std::lock_guard lock(library_mutex());
  const Dataset d = open_dataset_1d(id_, *this, dataset);
  const hid_t t = d.type.get();
  std::array<std::size_t, 2> sizes{};
  std::array<const char*, 2> members{"name", "value"};
  for (std::size_t m = 0; m < 2; ++m) {
    const int i = d.cls == H5T_COMPOUND ? H5Tget_member_index(t, members[m]) : -1;
    if (i < 0 || H5Tget_member_class(t, static_cast<unsigned>(i)) != H5T_STRING)
      fail(dataset, "expected a compound {name: string, value: string}, got " + class_name(d.cls));
    Id mt(H5Tget_member_type(t, static_cast<unsigned>(i)), H5Tclose);
    if (H5Tis_variable_str(mt.get()) > 0)
      fail(dataset + " member " + members[m],
           "expected fixed-length strings, got variable-length ones");
    sizes[m] = H5Tget_size(mt.get()) + 1; // one byte more, as in read_string_elements
    if (sizes[m] < 2 || sizes[m] > 4097)
      fail(dataset + " member " + members[m], "expected strings of 1..4096 bytes");
  }
  check_shape(*this, dataset, d, {-1});
  Id mem(H5Tcreate(H5T_COMPOUND, sizes[0] + sizes[1]), H5Tclose);
  for (std::size_t m = 0; m < 2; ++m) {
    Id str(H5Tcopy(H5T_C_S1), H5Tclose);
    (void)H5Tset_size(str.get(), sizes[m]);
    (void)H5Tinsert(mem.get(), members[m], m == 0 ? 0 : sizes[0], str.get());
  }
  const std::size_t record = sizes[0] + sizes[1];
  std::vector<char> buf(d.elements() * record);
  if (!buf.empty() &&
      H5Dread(d.set.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    fail(dataset, "expected readable records, got a read error");
  std::vector<std::pair<std::string, std::string>> out;
  out.reserve(d.elements());
  for (hsize_t i = 0; i < d.elements(); ++i) {
    const char* r = buf.data() + i * record;
    out.emplace_back(trimmed(r, sizes[0]), trimmed(r + sizes[0], sizes[1]));
  }
  return out;
}

void File::require_shape(const std::string& dataset,
                         const std::vector<std::int64_t>& expected) const {
  const std::lock_guard lock(library_mutex());
  check_extents(*this, dataset, open_any_dataset(id_, *this, dataset), expected);
}

std::vector<std::int64_t> File::read_ints(const std::string& dataset) const {
  return read_int_array(dataset, {-1});
}

std::vector<amr::Box> File::read_boxes(const std::string& dataset) const {
  const std::lock_guard lock(library_mutex());
  const Dataset d = open_dataset_1d(id_, *this, dataset);
  if (!is_box_type(d.type.get()))
    fail(dataset, "expected boxes {lo_i, lo_j, lo_k, hi_i, hi_j, hi_k}, got " + class_name(d.cls));
  if (d.dims[0] > kMaxMetadataElements)
    fail(dataset, "expected at most 2^27 boxes, got " + std::to_string(d.dims[0]));
  std::vector<std::int64_t> raw(d.dims[0] * 6);
  const Id mem = box_memory_type();
  if (d.dims[0] > 0 &&
      H5Dread(d.set.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0)
    fail(dataset, "expected " + std::to_string(d.dims[0]) + " readable boxes, got a read error");
  std::vector<amr::Box> boxes(d.dims[0]);
  for (std::size_t i = 0; i < boxes.size(); ++i)
    boxes[i] = box_of(raw.data() + 6 * i, *this, dataset + "[" + std::to_string(i) + "]");
  return boxes;
}

std::vector<double> File::read_doubles(const std::string& dataset, std::int64_t start,
                                       std::int64_t count) const {
  const std::lock_guard lock(library_mutex());
  const Dataset d = open_dataset_1d(id_, *this, dataset);
  if (d.cls != H5T_FLOAT) fail(dataset, "expected floats, got " + class_name(d.cls));
  if (start < 0 || count < 0 || static_cast<hsize_t>(start) > d.dims[0] ||
      static_cast<hsize_t>(count) > d.dims[0] - static_cast<hsize_t>(start))
    fail(dataset, "expected elements " + std::to_string(start) + ".." +
                      std::to_string(start + count) + " to exist, got " +
                      std::to_string(d.dims[0]) + " elements");
  std::vector<double> v(static_cast<std::size_t>(count));
  if (count == 0) return v;
  const hsize_t s = static_cast<hsize_t>(start), n = static_cast<hsize_t>(count);
  Id file_space(H5Dget_space(d.set.get()), H5Sclose);
  Id mem_space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &s, nullptr, &n, nullptr) < 0 ||
      read_as_doubles(d, mem_space.get(), file_space.get(), v) < 0)
    fail(dataset, "expected " + std::to_string(count) + " readable values from " +
                      std::to_string(start) + ", got a read error (a truncated file?)");
  return v;
}

namespace {

// A compound of int32 members, in memory and in the file alike.
Id int_compound(const std::vector<std::string>& members) {
  Id t(H5Tcreate(H5T_COMPOUND, members.size() * sizeof(std::int32_t)), H5Tclose);
  for (std::size_t i = 0; i < members.size(); ++i)
    (void)H5Tinsert(t.get(), members[i].c_str(), i * sizeof(std::int32_t), H5T_NATIVE_INT32);
  return t;
}

const std::vector<std::string>& box_members() {
  static const std::vector<std::string> m{"lo_i", "lo_j", "lo_k", "hi_i", "hi_j", "hi_k"};
  return m;
}

} // namespace

Writer::Writer(const std::filesystem::path& path) : path_(path) {
  const std::lock_guard lock(library_mutex());
  silence_library();
  id_ = H5Fcreate(path_.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (id_ < 0) throw DataError(path_.string() + ": cannot create the HDF5 file");
}

Writer::~Writer() {
  const std::lock_guard lock(library_mutex());
  if (id_ >= 0) (void)H5Fclose(id_);
}

void Writer::group(const std::string& name) {
  const std::lock_guard lock(library_mutex());
  Id g(H5Gcreate2(id_, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!g.ok()) throw DataError(path_.string() + ": " + name + ": cannot create the group");
}

namespace {

// `count` elements, or a scalar when count is 0.
void write_attribute(hid_t file, const std::filesystem::path& path, const std::string& object,
                     const std::string& name, hid_t file_type, hid_t mem_type, const void* data,
                     hsize_t count = 0) {
  Id space(count == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &count, nullptr), H5Sclose);
  Id a(H5Acreate_by_name(file, object.c_str(), name.c_str(), file_type, space.get(), H5P_DEFAULT,
                         H5P_DEFAULT, H5P_DEFAULT),
       H5Aclose);
  if (!a.ok() || H5Awrite(a.get(), mem_type, data) < 0)
    throw DataError(path.string() + ": " + object + " attribute " + name + ": cannot write it");
}

// Dimensions `shape` (slowest first), or one dimension of n elements when shape is empty.
void write_dataset(hid_t file, const std::filesystem::path& path, const std::string& name,
                   const std::vector<hsize_t>& dims, hid_t file_type, hid_t mem_type,
                   const void* data) {
  hsize_t n = 1;
  for (const hsize_t d : dims)
    n *= d;
  Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Id d(
      H5Dcreate2(file, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      H5Dclose);
  if (!d.ok() || (n > 0 && H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0))
    throw DataError(path.string() + ": " + name + ": cannot write the dataset");
}

// The dimensions of `shape`, or one of `count` when it is empty; the values must fill them.
std::vector<hsize_t> dims_of(const std::filesystem::path& path, const std::string& name,
                             const std::vector<std::int64_t>& shape, std::size_t count) {
  if (shape.empty()) return {count};
  std::vector<hsize_t> dims;
  hsize_t n = 1;
  for (const std::int64_t e : shape) {
    dims.push_back(static_cast<hsize_t>(std::max<std::int64_t>(e, 0)));
    n *= dims.back();
  }
  if (n != count)
    throw DataError(path.string() + ": " + name + ": expected " + std::to_string(n) +
                    " values for its shape, got " + std::to_string(count));
  return dims;
}

constexpr std::size_t kNameBytes = 80; // FLASH's parameter names and string values

} // namespace

void Writer::attribute(const std::string& object, const std::string& name, std::int64_t v) {
  const std::lock_guard lock(library_mutex());
  const auto i = static_cast<std::int32_t>(v);
  write_attribute(id_, path_, object, name, H5T_STD_I32LE, H5T_NATIVE_INT32, &i);
}

void Writer::attribute(const std::string& object, const std::string& name, double v) {
  const std::lock_guard lock(library_mutex());
  write_attribute(id_, path_, object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v);
}

void Writer::attribute(const std::string& object, const std::string& name, const std::string& v) {
  const std::lock_guard lock(library_mutex());
  // Fixed length, as Chombo writes its component names.
  Id t(H5Tcopy(H5T_C_S1), H5Tclose);
  (void)H5Tset_size(t.get(), std::max<std::size_t>(1, v.size()));
  write_attribute(id_, path_, object, name, t.get(), t.get(), v.data());
}

void Writer::attribute(const std::string& object, const std::string& name,
                       const std::vector<std::int64_t>& v) {
  const std::lock_guard lock(library_mutex());
  const std::vector<std::int32_t> i(v.begin(), v.end());
  write_attribute(id_, path_, object, name, H5T_STD_I32LE, H5T_NATIVE_INT32, i.data(), i.size());
}

void Writer::attribute(const std::string& object, const std::string& name,
                       const std::vector<double>& v) {
  const std::lock_guard lock(library_mutex());
  write_attribute(id_, path_, object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.data(), v.size());
}

void Writer::attribute(const std::string& object, const std::string& name,
                       const std::vector<std::string>& v) {
  const std::lock_guard lock(library_mutex());
  // Fixed length, the longest name's, null-padded (as h5py and Athena++ write name arrays).
  std::size_t width = 1;
  for (const auto& s : v)
    width = std::max(width, s.size());
  std::string packed(width * v.size(), '\0');
  for (std::size_t i = 0; i < v.size(); ++i)
    packed.replace(i * width, v[i].size(), v[i]);
  Id t(H5Tcopy(H5T_C_S1), H5Tclose);
  (void)H5Tset_size(t.get(), width);
  (void)H5Tset_strpad(t.get(), H5T_STR_NULLPAD);
  write_attribute(id_, path_, object, name, t.get(), t.get(), packed.data(), v.size());
}

void Writer::attribute_ints(const std::string& object, const std::string& name,
                            const std::vector<std::string>& members,
                            const std::vector<int>& values) {
  const std::lock_guard lock(library_mutex());
  const Id t = int_compound(members);
  const std::vector<std::int32_t> v(values.begin(), values.end());
  write_attribute(id_, path_, object, name, t.get(), t.get(), v.data());
}

void Writer::boxes(const std::string& dataset, const std::vector<amr::Box>& boxes) {
  const std::lock_guard lock(library_mutex());
  const Id t = int_compound(box_members());
  std::vector<std::int32_t> v;
  v.reserve(boxes.size() * 6);
  for (const amr::Box& b : boxes)
    v.insert(v.end(), {b.lo[0], b.lo[1], b.lo[2], b.hi[0], b.hi[1], b.hi[2]});
  write_dataset(id_, path_, dataset, {boxes.size()}, t.get(), t.get(), v.data());
}

void Writer::ints(const std::string& dataset, const std::vector<std::int64_t>& values,
                  const std::vector<std::int64_t>& shape) {
  const std::lock_guard lock(library_mutex());
  write_dataset(id_, path_, dataset, dims_of(path_, dataset, shape, values.size()), H5T_STD_I64LE,
                H5T_NATIVE_INT64, values.data());
}

void Writer::reals(const std::string& dataset, const std::vector<double>& values, bool as_float32,
                   const std::vector<std::int64_t>& shape) {
  const std::lock_guard lock(library_mutex());
  write_dataset(id_, path_, dataset, dims_of(path_, dataset, shape, values.size()),
                as_float32 ? H5T_IEEE_F32LE : H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data());
}

void Writer::strings(const std::string& dataset, const std::vector<std::string>& values,
                     const std::vector<std::int64_t>& shape) {
  const std::lock_guard lock(library_mutex());
  std::size_t size = 1;
  for (const std::string& v : values)
    size = std::max(size, v.size());
  std::vector<char> buf(values.size() * size, '\0');
  for (std::size_t i = 0; i < values.size(); ++i)
    std::memcpy(buf.data() + i * size, values[i].data(), values[i].size());
  Id t(H5Tcopy(H5T_C_S1), H5Tclose);
  (void)H5Tset_size(t.get(), size);
  (void)H5Tset_strpad(t.get(), H5T_STR_NULLPAD);
  write_dataset(id_, path_, dataset, dims_of(path_, dataset, shape, values.size()), t.get(),
                t.get(), buf.data());
}

namespace {

// {name: char[80], value: `value`} records of `value_size` bytes each after the name.
template <class Fill>
void write_table(hid_t file, const std::filesystem::path& path, const std::string& dataset,
                 std::size_t n, hid_t value_type, std::size_t value_size, Fill fill) {
  Id name(H5Tcopy(H5T_C_S1), H5Tclose);
  (void)H5Tset_size(name.get(), kNameBytes);
  (void)H5Tset_strpad(name.get(), H5T_STR_NULLPAD);
  Id t(H5Tcreate(H5T_COMPOUND, kNameBytes + value_size), H5Tclose);
  (void)H5Tinsert(t.get(), "name", 0, name.get());
  (void)H5Tinsert(t.get(), "value", kNameBytes, value_type);
  std::vector<char> buf(n * (kNameBytes + value_size), '\0');
  for (std::size_t i = 0; i < n; ++i)
    fill(i, buf.data() + i * (kNameBytes + value_size));
  write_dataset(file, path, dataset, {n}, t.get(), t.get(), buf.data());
}

void put_name(char* record, const std::string& s) {
  std::memcpy(record, s.data(), std::min(s.size(), kNameBytes));
}

} // namespace

void Writer::name_values(const std::string& dataset,
                         const std::vector<std::pair<std::string, double>>& values,
                         bool as_integers) {
  const std::lock_guard lock(library_mutex());
  if (as_integers)
    write_table(id_, path_, dataset, values.size(), H5T_NATIVE_INT32, sizeof(std::int32_t),
                [&](std::size_t i, char* r) {
                  put_name(r, values[i].first);
                  const auto v = static_cast<std::int32_t>(values[i].second);
                  std::memcpy(r + kNameBytes, &v, sizeof v);
                });
  else
    write_table(id_, path_, dataset, values.size(), H5T_NATIVE_DOUBLE, sizeof(double),
                [&](std::size_t i, char* r) {
                  put_name(r, values[i].first);
                  std::memcpy(r + kNameBytes, &values[i].second, sizeof(double));
                });
}

void Writer::name_strings(const std::string& dataset,
                          const std::vector<std::pair<std::string, std::string>>& values) {
  const std::lock_guard lock(library_mutex());
  Id value(H5Tcopy(H5T_C_S1), H5Tclose);
  (void)H5Tset_size(value.get(), kNameBytes);
  (void)H5Tset_strpad(value.get(), H5T_STR_NULLPAD);
  write_table(id_, path_, dataset, values.size(), value.get(), kNameBytes,
              [&](std::size_t i, char* r) {
                put_name(r, values[i].first);
                put_name(r + kNameBytes, values[i].second);
              });
}

} // namespace amrvr::io::hdf5
