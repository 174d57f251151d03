#include "io/hdf5/hdf5_file.hpp"

#include "core/error.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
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
  Id mem(H5Tcopy(H5T_C_S1), H5Tclose);
  if (H5Tis_variable_str(a.type.get()) > 0) {
    (void)H5Tset_size(mem.get(), H5T_VARIABLE);
    char* p = nullptr;
    if (H5Aread(a.attr.get(), mem.get(), static_cast<void*>(&p)) < 0 || p == nullptr)
      fail(where, "expected a readable string, got a read error");
    std::string s(p);
    (void)H5free_memory(p);
    return s;
  }
  const std::size_t size = H5Tget_size(a.type.get());
  if (size == 0 || size > 4096) fail(where, "expected a string of 1..4096 bytes");
  (void)H5Tset_size(mem.get(), size + 1);
  std::string s(size + 1, '\0');
  if (H5Aread(a.attr.get(), mem.get(), s.data()) < 0)
    fail(where, "expected a readable string, got a read error");
  s.resize(s.find('\0') == std::string::npos ? size : s.find('\0'));
  return s;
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
  hsize_t length;
};

Dataset open_dataset_1d(hid_t file, const File& f, const std::string& name) {
  if (!exists(file, name)) f.fail(name, "expected a dataset, got none");
  Id d(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.ok()) f.fail(name, "expected a dataset, got something libhdf5 cannot open as one");
  Id t(H5Dget_type(d.get()), H5Tclose);
  Id s(H5Dget_space(d.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(s.get());
  if (rank != 1) f.fail(name, "expected one dimension, got " + std::to_string(rank));
  hsize_t n = 0;
  (void)H5Sget_simple_extent_dims(s.get(), &n, nullptr);
  const H5T_class_t cls = H5Tget_class(t.get());
  return {std::move(d), std::move(t), std::move(s), cls, n};
}

} // namespace

std::int64_t File::length(const std::string& dataset) const {
  const std::lock_guard lock(library_mutex());
  return static_cast<std::int64_t>(open_dataset_1d(id_, *this, dataset).length);
}

bool File::is_float(const std::string& dataset) const {
  const std::lock_guard lock(library_mutex());
  return open_dataset_1d(id_, *this, dataset).cls == H5T_FLOAT;
}

std::vector<std::int64_t> File::read_ints(const std::string& dataset) const {
  const std::lock_guard lock(library_mutex());
  const Dataset d = open_dataset_1d(id_, *this, dataset);
  if (d.cls != H5T_INTEGER) fail(dataset, "expected integers, got " + class_name(d.cls));
  if (d.length > kMaxMetadataElements)
    fail(dataset, "expected at most 2^27 entries, got " + std::to_string(d.length));
  std::vector<std::int64_t> v(d.length);
  if (d.length > 0 &&
      H5Dread(d.set.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    fail(dataset, "expected " + std::to_string(d.length) + " readable integers, got a read error");
  return v;
}

std::vector<amr::Box> File::read_boxes(const std::string& dataset) const {
  const std::lock_guard lock(library_mutex());
  const Dataset d = open_dataset_1d(id_, *this, dataset);
  if (!is_box_type(d.type.get()))
    fail(dataset, "expected boxes {lo_i, lo_j, lo_k, hi_i, hi_j, hi_k}, got " + class_name(d.cls));
  if (d.length > kMaxMetadataElements)
    fail(dataset, "expected at most 2^27 boxes, got " + std::to_string(d.length));
  std::vector<std::int64_t> raw(d.length * 6);
  const Id mem = box_memory_type();
  if (d.length > 0 &&
      H5Dread(d.set.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0)
    fail(dataset, "expected " + std::to_string(d.length) + " readable boxes, got a read error");
  std::vector<amr::Box> boxes(d.length);
  for (std::size_t i = 0; i < boxes.size(); ++i)
    boxes[i] = box_of(raw.data() + 6 * i, *this, dataset + "[" + std::to_string(i) + "]");
  return boxes;
}

std::vector<double> File::read_doubles(const std::string& dataset, std::int64_t start,
                                       std::int64_t count) const {
  const std::lock_guard lock(library_mutex());
  const Dataset d = open_dataset_1d(id_, *this, dataset);
  if (d.cls != H5T_FLOAT) fail(dataset, "expected floats, got " + class_name(d.cls));
  if (start < 0 || count < 0 || static_cast<hsize_t>(start) > d.length ||
      static_cast<hsize_t>(count) > d.length - static_cast<hsize_t>(start))
    fail(dataset, "expected elements " + std::to_string(start) + ".." +
                      std::to_string(start + count) + " to exist, got " + std::to_string(d.length) +
                      " elements");
  std::vector<double> v(static_cast<std::size_t>(count));
  if (count == 0) return v;
  const hsize_t s = static_cast<hsize_t>(start), n = static_cast<hsize_t>(count);
  Id file_space(H5Dget_space(d.set.get()), H5Sclose);
  Id mem_space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &s, nullptr, &n, nullptr) < 0 ||
      H5Dread(d.set.get(), H5T_NATIVE_DOUBLE, mem_space.get(), file_space.get(), H5P_DEFAULT,
              v.data()) < 0)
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

void write_attribute(hid_t file, const std::filesystem::path& path, const std::string& object,
                     const std::string& name, hid_t file_type, hid_t mem_type, const void* data) {
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(H5Acreate_by_name(file, object.c_str(), name.c_str(), file_type, space.get(), H5P_DEFAULT,
                         H5P_DEFAULT, H5P_DEFAULT),
       H5Aclose);
  if (!a.ok() || H5Awrite(a.get(), mem_type, data) < 0)
    throw DataError(path.string() + ": " + object + " attribute " + name + ": cannot write it");
}

void write_dataset(hid_t file, const std::filesystem::path& path, const std::string& name,
                   hsize_t n, hid_t file_type, hid_t mem_type, const void* data) {
  Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Id d(
      H5Dcreate2(file, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      H5Dclose);
  if (!d.ok() || (n > 0 && H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0))
    throw DataError(path.string() + ": " + name + ": cannot write the dataset");
}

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
  write_dataset(id_, path_, dataset, boxes.size(), t.get(), t.get(), v.data());
}

void Writer::ints(const std::string& dataset, const std::vector<std::int64_t>& values) {
  const std::lock_guard lock(library_mutex());
  write_dataset(id_, path_, dataset, values.size(), H5T_STD_I64LE, H5T_NATIVE_INT64, values.data());
}

void Writer::reals(const std::string& dataset, const std::vector<double>& values, bool as_float32) {
  const std::lock_guard lock(library_mutex());
  write_dataset(id_, path_, dataset, values.size(), as_float32 ? H5T_IEEE_F32LE : H5T_IEEE_F64LE,
                H5T_NATIVE_DOUBLE, values.data());
}

} // namespace amrvr::io::hdf5
