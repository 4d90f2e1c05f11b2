// host/output.cpp -- result files (HDF5 + XDMF), checkpoints, atomic text output. See output.hpp.
#include "output.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <hdf5.h>

namespace cakeflow::io {

// The header stores the file handle without including <hdf5.h>.
static_assert(std::is_same<hid_t, std::int64_t>::value, "hid_t must be int64_t (HDF5 >= 1.10)");

namespace {

namespace fs = std::filesystem;

// ---- errors ------------------------------------------------------------------------------------

// HDF5 prints its whole error stack to stderr by default; we report one message instead.
void quiet_hdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// The most specific message on the HDF5 error stack (e.g. "... errno = 2, error message = 'No such
// file or directory'"), which says more than the API-level one; clears the stack.
std::string hdf5_detail()
{
  std::string out;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* e, void* data) -> herr_t {
        if (n == 0 && e->desc) *static_cast<std::string*>(data) = e->desc;
        return 0;
      },
      &out);
  H5Eclear2(H5E_DEFAULT);
  return out;
}

[[noreturn]] void fail(const std::string& file, const std::string& what)
{
  const std::string detail = hdf5_detail();
  throw std::runtime_error(file + ": " + what + (detail.empty() ? "" : " (" + detail + ")"));
}

[[noreturn]] void fail_errno(const std::string& file, const std::string& what, int err)
{
  throw std::runtime_error(file + ": " + what + ": " + std::strerror(err));
}

hid_t check_id(hid_t id, const std::string& file, const std::string& what)
{
  if (id < 0) fail(file, what);
  return id;
}

void check(herr_t r, const std::string& file, const std::string& what)
{
  if (r < 0) fail(file, what);
}

// Owns one HDF5 identifier, so early exits (throws) never leak handles: a leaked dataset handle
// would keep the file open after H5Fclose and break the rename that follows.
class Handle {
 public:
  Handle(hid_t id, herr_t (*closer)(hid_t)) : id_(id), closer_(closer) {}
  ~Handle()
  {
    if (id_ >= 0) closer_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  // Closes now and reports the result (H5Fclose does the real writing, so it can fail).
  herr_t close()
  {
    const herr_t r = id_ >= 0 ? closer_(id_) : 0;
    id_ = -1;
    return r;
  }

 private:
  hid_t id_;
  herr_t (*closer_)(hid_t);
};

// ---- files on disk -----------------------------------------------------------------------------

// Data must be on disk before the rename makes it visible, or a crash could expose an empty file.
void fsync_file(const std::string& path)
{
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail_errno(path, "cannot open for fsync", errno);
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    fail_errno(path, "fsync failed", err);
  }
  ::close(fd);
}

// Makes the rename itself durable. Best effort: some file systems cannot fsync a directory.
void fsync_parent_dir(const std::string& path)
{
  fs::path dir = fs::path(path).parent_path();
  if (dir.empty()) dir = ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

void rename_over(const std::string& from, const std::string& to)
{
  if (std::rename(from.c_str(), to.c_str()) != 0)
    fail_errno(to, "cannot rename " + from + " to it", errno);
  fsync_parent_dir(to);
}

// ---- HDF5 writing ------------------------------------------------------------------------------

// File types are fixed little-endian so files are identical on every machine; memory types native.
template <class T>
struct H5Types;
template <>
struct H5Types<double> {
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
  static H5T_class_t cls() { return H5T_FLOAT; }
};
template <>
struct H5Types<std::int64_t> {
  static hid_t mem() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
  static H5T_class_t cls() { return H5T_INTEGER; }
};
template <>
struct H5Types<int> {
  static_assert(sizeof(int) == 4, "int must be 32-bit");
  static hid_t mem() { return H5T_NATIVE_INT; }
  static hid_t file() { return H5T_STD_I32LE; }
  static H5T_class_t cls() { return H5T_INTEGER; }
};

// Writes one dataset of rank 1 (cols == 0) or 2 (n x cols) from a contiguous buffer.
template <class T>
void write_dataset(hid_t loc, const std::string& name, const std::vector<T>& data, hsize_t n,
                   hsize_t cols, const std::string& file)
{
  const hsize_t expected = cols == 0 ? n : n * cols;
  if (data.size() != expected)
    throw std::runtime_error(file + ": dataset " + name + ": has " + std::to_string(data.size()) +
                             " values, expected " + std::to_string(expected));
  const hsize_t dims[2] = {n, cols};
  Handle space(check_id(H5Screate_simple(cols == 0 ? 1 : 2, dims, nullptr), file,
                        "cannot create dataspace for " + name),
               H5Sclose);
  Handle dset(check_id(H5Dcreate2(loc, name.c_str(), H5Types<T>::file(), space.get(), H5P_DEFAULT,
                                  H5P_DEFAULT, H5P_DEFAULT),
                       file, "cannot create dataset " + name),
              H5Dclose);
  // Nothing to write for an empty array (and HDF5 rejects a null buffer).
  if (expected > 0)
    check(H5Dwrite(dset.get(), H5Types<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), file,
          "cannot write dataset " + name);
  check(dset.close(), file, "cannot close dataset " + name);
}

template <class T>
void write_scalar_attr(hid_t obj, const std::string& name, T value, const std::string& file)
{
  Handle space(check_id(H5Screate(H5S_SCALAR), file, "cannot create dataspace for " + name),
               H5Sclose);
  Handle attr(check_id(H5Acreate2(obj, name.c_str(), H5Types<T>::file(), space.get(), H5P_DEFAULT,
                                  H5P_DEFAULT),
                       file, "cannot create attribute " + name),
              H5Aclose);
  check(H5Awrite(attr.get(), H5Types<T>::mem(), &value), file, "cannot write attribute " + name);
}

// A fixed-length, null-terminated UTF-8 string: the form h5dump, h5py and ParaView all read.
void write_string_attr(hid_t obj, const std::string& name, const std::string& value,
                       const std::string& file)
{
  Handle type(check_id(H5Tcopy(H5T_C_S1), file, "cannot create string type"), H5Tclose);
  check(H5Tset_size(type.get(), value.size() + 1), file, "cannot size string type");
  check(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), file, "cannot set string padding");
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), file, "cannot set string character set");
  Handle space(check_id(H5Screate(H5S_SCALAR), file, "cannot create dataspace for " + name),
               H5Sclose);
  Handle attr(
      check_id(H5Acreate2(obj, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
               file, "cannot create attribute " + name),
      H5Aclose);
  check(H5Awrite(attr.get(), type.get(), value.c_str()), file, "cannot write attribute " + name);
}

hid_t create_group(hid_t loc, const std::string& name, const std::string& file)
{
  return check_id(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), file,
                  "cannot create group " + name);
}

// n x 3 row-major buffer from three component arrays, rows taken in `order`.
void interleave3(const std::vector<double>& a, const std::vector<double>& b,
                 const std::vector<double>& c, const std::vector<Index>& order,
                 std::vector<double>& out)
{
  out.resize(order.size() * 3);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const auto i = static_cast<std::size_t>(order[k]);
    out[3 * k] = a[i];
    out[3 * k + 1] = b[i];
    out[3 * k + 2] = c[i];
  }
}

template <class T>
void gather(const std::vector<T>& src, const std::vector<Index>& order, std::vector<T>& out)
{
  out.resize(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) out[k] = src[static_cast<std::size_t>(order[k])];
}

// Every per-particle vector must have n entries; a mismatch is a caller bug that would otherwise
// read out of bounds.
void check_sizes(const ParticleSoA& p, const std::string& file)
{
  const auto n = static_cast<std::size_t>(p.size());
  bool ok = p.species.size() == n && p.body.size() == n;
  for (const auto* v :
       {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx,
        &p.ty, &p.tz, &p.radius, &p.mass, &p.inv_mass, &p.inv_inertia})
    ok = ok && v->size() == n;
  if (!ok) throw std::runtime_error(file + ": particle arrays have inconsistent sizes");
}

std::string snapshot_name(std::size_t k)
{
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06zu", k);
  return buf;
}

// Shortest text that reads back as the same double, so XDMF times match the HDF5 attributes.
std::string fmt_double(double v)
{
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// ---- HDF5 reading ------------------------------------------------------------------------------

// Reads a whole dataset after checking its shape ({n} or {n, cols}) and its kind of number, so a
// file from another program or version fails with a message instead of being misread.
template <class T>
void read_dataset(hid_t loc, const std::string& name, hsize_t n, hsize_t cols, std::vector<T>& out,
                  const std::string& file)
{
  Handle dset(check_id(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), file, "missing dataset " + name),
              H5Dclose);
  Handle type(check_id(H5Dget_type(dset.get()), file, "cannot get type of " + name), H5Tclose);
  if (H5Tget_class(type.get()) != H5Types<T>::cls() || H5Tget_size(type.get()) != sizeof(T))
    throw std::runtime_error(file + ": dataset " + name + " has the wrong number type");
  Handle space(check_id(H5Dget_space(dset.get()), file, "cannot get dataspace of " + name),
               H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  hsize_t dims[2] = {0, 0};
  if (rank != (cols == 0 ? 1 : 2) || H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 0 ||
      dims[0] != n || (cols != 0 && dims[1] != cols))
    throw std::runtime_error(file + ": dataset " + name + " has the wrong shape");
  const hsize_t count = cols == 0 ? n : n * cols;
  out.resize(count);
  if (count > 0)
    check(H5Dread(dset.get(), H5Types<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), file,
          "cannot read dataset " + name);
}

template <class T>
T read_scalar_attr(hid_t obj, const std::string& name, const std::string& file)
{
  Handle attr(check_id(H5Aopen(obj, name.c_str(), H5P_DEFAULT), file, "missing attribute " + name),
              H5Aclose);
  Handle type(check_id(H5Aget_type(attr.get()), file, "cannot get type of " + name), H5Tclose);
  if (H5Tget_class(type.get()) != H5Types<T>::cls())
    throw std::runtime_error(file + ": attribute " + name + " has the wrong number type");
  Handle space(check_id(H5Aget_space(attr.get()), file, "cannot get dataspace of " + name),
               H5Sclose);
  if (H5Sget_simple_extent_npoints(space.get()) != 1)
    throw std::runtime_error(file + ": attribute " + name + " is not a scalar");
  T value{};
  check(H5Aread(attr.get(), H5Types<T>::mem(), &value), file, "cannot read attribute " + name);
  return value;
}

// A fixed- or variable-length string attribute; empty if there is none.
std::string read_string_attr(hid_t obj, const std::string& name, const std::string& file)
{
  if (H5Aexists(obj, name.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return "";
  }
  Handle attr(check_id(H5Aopen(obj, name.c_str(), H5P_DEFAULT), file, "cannot open " + name),
              H5Aclose);
  Handle type(check_id(H5Aget_type(attr.get()), file, "cannot get type of " + name), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING)
    throw std::runtime_error(file + ": attribute " + name + " is not a string");
  if (H5Tis_variable_str(type.get()) > 0) {
    char* v = nullptr;
    check(H5Aread(attr.get(), type.get(), &v), file, "cannot read attribute " + name);
    std::string out = v ? v : "";
    H5free_memory(v);
    return out;
  }
  std::string buf(H5Tget_size(type.get()), '\0');
  check(H5Aread(attr.get(), type.get(), buf.data()), file, "cannot read attribute " + name);
  return buf.substr(0, buf.find('\0'));
}

void split3(const std::vector<double>& in, std::vector<double>& a, std::vector<double>& b,
            std::vector<double>& c)
{
  const std::size_t n = in.size() / 3;
  a.resize(n);
  b.resize(n);
  c.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = in[3 * i];
    b[i] = in[3 * i + 1];
    c[i] = in[3 * i + 2];
  }
}

// The bodies of a multisphere run (BodySoA), as a group `name` of `loc`: position, velocity,
// angular_velocity, angular_momentum, force, torque (nb x 3), orientation (nb x 4, the unit
// quaternion q0 q1 q2 q3, body -> space), moments (nb x 3, principal), inv_mass (nb), species
// (nb int32), member_offset (nb + 1 int64), member (particle indices in the array order of the
// file it is written with, int64) and offsets (members x 3, body frame) [SI].
void write_bodies(hid_t loc, const std::string& name, const BodySoA& b, const std::string& file)
{
  const auto nb = static_cast<hsize_t>(b.size());
  Handle group(create_group(loc, name, file), H5Gclose);
  const hid_t g = group.get();
  std::vector<Index> order(static_cast<std::size_t>(nb));
  std::iota(order.begin(), order.end(), Index(0));
  std::vector<double> d;
  interleave3(b.x, b.y, b.z, order, d);
  write_dataset(g, "position", d, nb, 3, file);
  interleave3(b.vx, b.vy, b.vz, order, d);
  write_dataset(g, "velocity", d, nb, 3, file);
  interleave3(b.wx, b.wy, b.wz, order, d);
  write_dataset(g, "angular_velocity", d, nb, 3, file);
  interleave3(b.lx, b.ly, b.lz, order, d);
  write_dataset(g, "angular_momentum", d, nb, 3, file);
  interleave3(b.fx, b.fy, b.fz, order, d);
  write_dataset(g, "force", d, nb, 3, file);
  interleave3(b.tx, b.ty, b.tz, order, d);
  write_dataset(g, "torque", d, nb, 3, file);
  interleave3(b.i1, b.i2, b.i3, order, d);
  write_dataset(g, "moments", d, nb, 3, file);
  d.resize(4 * nb);
  for (std::size_t k = 0; k < nb; ++k) {
    d[4 * k] = b.q0[k];
    d[4 * k + 1] = b.q1[k];
    d[4 * k + 2] = b.q2[k];
    d[4 * k + 3] = b.q3[k];
  }
  write_dataset(g, "quaternion", d, nb, 4, file);
  write_dataset(g, "inv_mass", b.inv_mass, nb, 0, file);
  write_dataset(g, "species", b.species, nb, 0, file);
  write_dataset(g, "member_offset", b.member_offset, nb + 1, 0, file);
  const auto nm = static_cast<hsize_t>(b.member.size());
  write_dataset(g, "member", b.member, nm, 0, file);
  std::vector<Index> morder(static_cast<std::size_t>(nm));
  std::iota(morder.begin(), morder.end(), Index(0));
  interleave3(b.bx, b.by, b.bz, morder, d);
  write_dataset(g, "offsets", d, nm, 3, file);
  check(group.close(), file, "cannot close group " + name);
}

}  // namespace

// ---- write_text_atomic -------------------------------------------------------------------------

void write_text_atomic(const std::string& path, const std::string& text)
{
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail_errno(path, "cannot create " + tmp, errno);
  // Any failure from here on removes the temporary; `path` itself is only touched by the rename.
  auto abort_with = [&](const std::string& what, int err, bool fd_open) {
    if (fd_open) ::close(fd);
    ::unlink(tmp.c_str());
    fail_errno(path, what, err);
  };
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t w = ::write(fd, text.data() + done, text.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      abort_with("cannot write " + tmp, errno, true);
    }
    done += static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0) abort_with("fsync of " + tmp + " failed", errno, true);
  // close() can report a deferred write error (e.g. on NFS), so it is checked too.
  if (::close(fd) != 0) abort_with("cannot close " + tmp, errno, false);
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    abort_with("cannot rename " + tmp + " to it", errno, false);
  fsync_parent_dir(path);
}

// ---- FileSet -----------------------------------------------------------------------------------

FileSet::FileSet(const std::string& dir) : dir_(dir.empty() ? "." : dir) {}

FileSet::~FileSet()
{
  if (committed_) return;
  for (const auto& f : files_)
    if (!f.first.empty() && fs::path(f.first).extension() != ".part")
      ::unlink((fs::path(dir_) / f.first).c_str());
}

void FileSet::remove(const std::string& final_path)
{
  add(final_path, final_path);
  files_.back().first.clear();  // an empty staged name: remove the final file at commit()
}

void FileSet::add(const std::string& staged, const std::string& final_path)
{
  const fs::path a(staged), b(final_path);
  const auto folder = [](const fs::path& f) {
    return fs::absolute(f).parent_path().lexically_normal();
  };
  const fs::path dir = fs::absolute(fs::path(dir_) / "x").parent_path().lexically_normal();
  if (folder(a) != dir || folder(b) != dir)
    throw std::runtime_error(staged + ": not in the folder of its file set, " + dir_);
  files_.emplace_back(a.filename().string(), b.filename().string());
}

void FileSet::commit()
{
  if (committed_) return;
  const fs::path dir(dir_);
  // The journal makes the renames one step: if this process dies half-way, finish_commit() of the
  // next run completes them (every staged file is complete and synced before it is written).
  std::string journal;
  for (const auto& f : files_) journal += f.first + "\t" + f.second + "\n";
  const std::string jpath = (dir / "commit.journal").string();
  write_text_atomic(jpath, journal);
  for (const auto& f : files_) {
    const std::string from = (dir / f.first).string(), to = (dir / f.second).string();
    if (f.first.empty()) {
      if (::unlink(to.c_str()) != 0 && errno != ENOENT) fail_errno(to, "cannot remove it", errno);
      continue;
    }
    if (std::rename(from.c_str(), to.c_str()) != 0)
      fail_errno(to, "cannot rename " + from + " to it", errno);
  }
  fsync_parent_dir(jpath);
  ::unlink(jpath.c_str());
  fsync_parent_dir(jpath);
  committed_ = true;
}

bool finish_commit(const std::string& dir)
{
  const fs::path jpath = fs::path(dir) / "commit.journal";
  std::FILE* f = std::fopen(jpath.c_str(), "r");
  if (!f) return false;
  char line[4096];
  while (std::fgets(line, sizeof line, f)) {
    std::string l(line);
    while (!l.empty() && (l.back() == '\n' || l.back() == '\r')) l.pop_back();
    const auto tab = l.find('\t');
    if (tab == std::string::npos) continue;
    const fs::path from = fs::path(dir) / l.substr(0, tab), to = fs::path(dir) / l.substr(tab + 1);
    if (tab == 0) {  // a removal
      fs::remove(to);
      continue;
    }
    // Renamed already if the staged file is gone.
    if (fs::exists(from) && std::rename(from.c_str(), to.c_str()) != 0) {
      const int err = errno;
      std::fclose(f);
      fail_errno(to.string(), "cannot finish the interrupted commit, rename " + from.string(), err);
    }
  }
  std::fclose(f);
  fsync_parent_dir(jpath.string());
  ::unlink(jpath.c_str());
  fsync_parent_dir(jpath.string());
  return true;
}

// ---- ResultWriter ------------------------------------------------------------------------------

ResultWriter::ResultWriter(const std::string& dir) : dir_(dir.empty() ? "." : dir)
{
  quiet_hdf5();
  part_path_ = (fs::path(dir_) / "result.h5.part").string();
  final_path_ = (fs::path(dir_) / "result.h5").string();
  xdmf_path_ = (fs::path(dir_) / "result.xdmf").string();

  // The output folder is part of the run's request; create it rather than fail.
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw std::runtime_error(dir_ + ": cannot create directory: " + ec.message());

  // Truncates a .part left by a crashed run; the finished result.h5 is not touched.
  file_ = H5Fcreate(part_path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file_ < 0) fail(part_path_, "cannot create HDF5 file");
  try {
    Handle snaps(create_group(file_, "snapshots", part_path_), H5Gclose);
    Handle series(create_group(file_, "series", part_path_), H5Gclose);
  } catch (...) {
    H5Fclose(file_);
    file_ = -1;
    ::unlink(part_path_.c_str());
    throw;
  }
}

ResultWriter::~ResultWriter()
{
  // An unfinished run keeps its .part file for inspection; errors cannot be reported here.
  if (file_ >= 0) H5Fclose(file_);
}

void ResultWriter::require_open(const char* what) const
{
  if (file_ < 0) throw std::runtime_error(part_path_ + ": " + what + " on a closed ResultWriter");
}

void ResultWriter::snapshot(double time, long step, const ParticleSoA& p,
                            const std::vector<int>* coordination, const BodySoA* bodies)
{
  require_open("snapshot()");
  // The state at a step is written once: a run that ends on a snapshot step would otherwise give
  // two frames with one time, and ParaView's XDMF readers show the second of them empty.
  if (!snapshots_.empty() && snapshots_.back().step == step) return;
  quiet_hdf5();
  const std::string& file = part_path_;
  check_sizes(p, file);
  const Index n = p.size();
  if (coordination && coordination->size() != static_cast<std::size_t>(n))
    throw std::runtime_error(file + ": coordination has " + std::to_string(coordination->size()) +
                             " entries for " + std::to_string(n) + " particles");

  // Rows in id order, independent of the current (spatially sorted) array order.
  std::vector<Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Index(0));
  if (!std::is_sorted(p.id.begin(), p.id.end()))
    std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) {
      return p.id[static_cast<std::size_t>(a)] < p.id[static_cast<std::size_t>(b)];
    });

  const std::string name = snapshot_name(snapshots_.size());
  Handle group(create_group(file_, "snapshots/" + name, file), H5Gclose);
  const hid_t g = group.get();
  const auto un = static_cast<hsize_t>(n);

  // One scratch buffer per type, reused for every dataset of this snapshot.
  std::vector<double> d;
  interleave3(p.x, p.y, p.z, order, d);
  write_dataset(g, "position", d, un, 3, file);
  interleave3(p.vx, p.vy, p.vz, order, d);
  write_dataset(g, "velocity", d, un, 3, file);
  interleave3(p.wx, p.wy, p.wz, order, d);
  write_dataset(g, "angular_velocity", d, un, 3, file);
  interleave3(p.fx, p.fy, p.fz, order, d);
  write_dataset(g, "force", d, un, 3, file);
  gather(p.radius, order, d);
  write_dataset(g, "radius", d, un, 0, file);
  std::vector<Id> ids;
  gather(p.id, order, ids);
  write_dataset(g, "id", ids, un, 0, file);
  std::vector<int> ints;
  gather(p.species, order, ints);
  write_dataset(g, "species", ints, un, 0, file);
  if (coordination) {
    gather(*coordination, order, ints);
    write_dataset(g, "coordination", ints, un, 0, file);
  }
  if (bodies && bodies->size() > 0) {
    gather(p.body, order, ints);
    write_dataset(g, "body", ints, un, 0, file);
    // The members as rows of this snapshot (id order), not as the run's array indices.
    BodySoA b = *bodies;
    std::vector<Index> row(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) row[static_cast<std::size_t>(order[k])] = k;
    for (Index& m : b.member) m = row[static_cast<std::size_t>(m)];
    write_bodies(g, "bodies", b, file);
  }
  write_scalar_attr<double>(g, "time", time, file);
  write_scalar_attr<std::int64_t>(g, "step", static_cast<std::int64_t>(step), file);
  check(group.close(), file, "cannot close group snapshots/" + name);

  // A crash later in the run still leaves every snapshot so far readable in the .part file.
  check(H5Fflush(file_, H5F_SCOPE_LOCAL), file, "cannot flush");
  snapshots_.push_back({time, step, n, coordination != nullptr, -1});
}

void ResultWriter::bodies(const Bodies& b)
{
  require_open("bodies()");
  if (snapshots_.empty() || snapshots_.back().bodies >= 0) return;
  quiet_hdf5();
  const std::string& file = part_path_;
  const auto nb = static_cast<hsize_t>(b.species.size());
  const std::string name = "snapshots/" + snapshot_name(snapshots_.size() - 1) + "/bodies";
  // The snapshot may already hold the group (snapshot() with a BodySoA: the full body state);
  // then only the descriptors it lacks are added, so one group describes each body.
  const bool exists = H5Lexists(file_, name.c_str(), H5P_DEFAULT) > 0;
  H5Eclear2(H5E_DEFAULT);
  Handle group(exists ? check_id(H5Gopen2(file_, name.c_str(), H5P_DEFAULT), file,
                                 "cannot open group " + name)
                      : create_group(file_, name, file),
               H5Gclose);
  const hid_t g = group.get();
  auto missing = [&](const char* d) {
    const bool has = H5Lexists(g, d, H5P_DEFAULT) > 0;
    H5Eclear2(H5E_DEFAULT);
    return !has;
  };
  if (missing("position")) write_dataset(g, "position", b.position, nb, 3, file);
  if (missing("velocity")) write_dataset(g, "velocity", b.velocity, nb, 3, file);
  write_dataset(g, "main_axis", b.main_axis, nb, 3, file);
  if (missing("quaternion")) write_dataset(g, "quaternion", b.quaternion, nb, 4, file);
  if (missing("species")) write_dataset(g, "species", b.species, nb, 0, file);
  write_dataset(g, "volume_diameter", b.volume_diameter, nb, 0, file);
  write_dataset(g, "sphericity", b.sphericity, nb, 0, file);
  write_dataset(g, "projected_diameter", b.projected_diameter, nb, 0, file);
  write_dataset(g, "crosswise_sphericity", b.crosswise_sphericity, nb, 0, file);
  check(group.close(), file, "cannot close group " + name);
  check(H5Fflush(file_, H5F_SCOPE_LOCAL), file, "cannot flush");
  snapshots_.back().bodies = static_cast<Index>(nb);
}

void ResultWriter::series_row(double time,
                              const std::vector<std::pair<std::string, double>>& values)
{
  require_open("series_row()");
  const std::string& file = part_path_;
  if (series_time_.empty() && series_names_.empty()) {
    // The first row fixes the columns; each becomes the dataset /series/<name>.
    for (const auto& value : values) {
      const std::string& name = value.first;
      if (name.empty() || name == "time" || name.find('/') != std::string::npos || name == "." ||
          std::find(series_names_.begin(), series_names_.end(), name) != series_names_.end()) {
        series_names_.clear();
        throw std::runtime_error(file + ": series_row: invalid or duplicate series name '" + name +
                                 "'");
      }
      series_names_.push_back(name);
    }
    series_values_.assign(series_names_.size(), {});
  } else {
    bool same = values.size() == series_names_.size();
    for (std::size_t i = 0; same && i < values.size(); ++i)
      same = values[i].first == series_names_[i];
    if (!same) throw std::runtime_error(file + ": series_row: names differ from the first row's");
  }
  series_time_.push_back(time);
  for (std::size_t i = 0; i < values.size(); ++i) series_values_[i].push_back(values[i].second);
}

void ResultWriter::attribute(const std::string& name, const std::string& value)
{
  require_open("attribute()");
  quiet_hdf5();
  const std::string& file = part_path_;
  if (name.empty()) throw std::runtime_error(file + ": attribute name is empty");
  // Attributes cannot be overwritten in place (the size may differ): replace it.
  const htri_t exists = H5Aexists(file_, name.c_str());
  check(exists, file, "cannot look up attribute " + name);
  if (exists > 0) check(H5Adelete(file_, name.c_str()), file, "cannot replace attribute " + name);
  write_string_attr(file_, name, value, file);
}

void ResultWriter::profile(const std::string& name, const std::vector<double>& values, double z_lo,
                           double bin, const std::string& units, const std::string& description)
{
  require_open("profile()");
  quiet_hdf5();
  const std::string& file = part_path_;
  if (name.empty() || name.find('/') != std::string::npos || name == ".")
    throw std::runtime_error(file + ": profile: invalid name '" + name + "'");
  const htri_t has = H5Lexists(file_, "profiles", H5P_DEFAULT);
  check(has, file, "cannot look up group profiles");
  Handle g(has > 0 ? check_id(H5Gopen2(file_, "profiles", H5P_DEFAULT), file,
                              "cannot open group profiles")
                   : create_group(file_, "profiles", file),
           H5Gclose);
  const htri_t exists = H5Lexists(g.get(), name.c_str(), H5P_DEFAULT);
  check(exists, file, "cannot look up profiles/" + name);
  if (exists > 0) throw std::runtime_error(file + ": profile '" + name + "' written twice");
  write_dataset(g.get(), name, values, static_cast<hsize_t>(values.size()), 0, file);
  Handle d(
      check_id(H5Dopen2(g.get(), name.c_str(), H5P_DEFAULT), file, "cannot open profiles/" + name),
      H5Dclose);
  write_string_attr(d.get(), "units", units, file);
  write_string_attr(d.get(), "z_units", "m", file);
  write_string_attr(d.get(), "description", description, file);
  write_scalar_attr<double>(d.get(), "z_lo", z_lo, file);
  write_scalar_attr<double>(d.get(), "bin_width", bin, file);
  check(H5Fflush(file_, H5F_SCOPE_LOCAL), file, "cannot flush");
}

void ResultWriter::close(FileSet* set)
{
  if (closed_) return;
  require_open("close()");
  quiet_hdf5();
  const std::string& file = part_path_;
  try {
    // Time series, buffered during the run, go into the file before it is finished.
    {
      Handle series(
          check_id(H5Gopen2(file_, "series", H5P_DEFAULT), file, "cannot open group series"),
          H5Gclose);
      const auto rows = static_cast<hsize_t>(series_time_.size());
      write_dataset(series.get(), "time", series_time_, rows, 0, file);
      for (std::size_t i = 0; i < series_names_.size(); ++i)
        write_dataset(series.get(), series_names_[i], series_values_[i], rows, 0, file);
      write_scalar_attr<std::int64_t>(file_, "snapshot_count",
                                      static_cast<std::int64_t>(snapshots_.size()), file);
    }
    // ParaView's Xdmf3 reader makes no cells for a Polyvertex topology without connectivity (the
    // default Surface view then shows nothing), so the XDMF points every snapshot at a slice of
    // one shared 0..max_n-1 index array instead of storing connectivity per snapshot.
    {
      Index max_n = 0;
      for (const SnapshotInfo& sn : snapshots_) max_n = std::max({max_n, sn.n, sn.bodies});
      std::vector<Id> index(static_cast<std::size_t>(max_n));
      std::iota(index.begin(), index.end(), Id(0));
      Handle g(create_group(file_, "xdmf", file), H5Gclose);
      write_dataset(g.get(), "vertex_index", index, static_cast<hsize_t>(max_n), 0, file);
    }
    const hid_t f = file_;
    file_ = -1;
    check(H5Fclose(f), file, "cannot close HDF5 file");
  } catch (...) {
    if (file_ >= 0) H5Fclose(file_);
    file_ = -1;
    throw;
  }
  // Only a complete file replaces an older result.h5.
  fsync_file(part_path_);
  // No snapshots, no XDMF: an empty temporal collection shows nothing in the Xdmf3 readers and
  // crashes the legacy XDMF reader; a result.xdmf of an earlier run would describe another file.
  if (set) {
    set->add(part_path_, final_path_);
    if (snapshots_.empty()) {
      set->remove(xdmf_path_);
    } else {
      const std::string xdmf_staged = FileSet::staged_name(xdmf_path_);
      write_text_atomic(xdmf_staged, xdmf());
      set->add(xdmf_staged, xdmf_path_);
    }
  } else {
    rename_over(part_path_, final_path_);
    if (snapshots_.empty()) std::filesystem::remove(xdmf_path_);
    else write_text_atomic(xdmf_path_, xdmf());
  }
  closed_ = true;
}

void ResultWriter::preload_series(const Series& s)
{
  require_open("preload_series()");
  if (!series_time_.empty() || !series_names_.empty())
    throw std::runtime_error(part_path_ + ": preload_series() after the first series row");
  if (s.values.size() != s.names.size())
    throw std::runtime_error(part_path_ + ": preload_series(): names and columns differ");
  for (const auto& col : s.values)
    if (col.size() != s.time.size())
      throw std::runtime_error(part_path_ + ": preload_series(): columns of unequal length");
  series_names_ = s.names;
  series_time_ = s.time;
  series_values_ = s.values;
}

// The bodies' temporal collection (ResultWriter::bodies), beside the particles': the snapshots
// that have bodies, each a Polyvertex over a slice of /xdmf/vertex_index (max_n long).
void ResultWriter::bodies_xdmf(std::ostream& s, const std::string& h5, Index max_n) const
{
  bool any = false;
  for (const SnapshotInfo& sn : snapshots_) any = any || sn.bodies > 0;
  if (!any) return;
  s << "    <Grid Name=\"bodies\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < snapshots_.size(); ++k) {
    const SnapshotInfo& sn = snapshots_[k];
    if (sn.bodies <= 0) continue;
    const std::string where = h5 + ":/snapshots/" + snapshot_name(k) + "/bodies/";
    const std::string n = std::to_string(sn.bodies);
    auto item = [&](const std::string& dims, const char* type, int precision,
                    const std::string& dataset) {
      s << "          <DataItem Dimensions=\"" << dims << "\" NumberType=\"" << type
        << "\" Precision=\"" << precision << "\" Format=\"HDF\">" << where << dataset
        << "</DataItem>\n";
    };
    auto attribute = [&](const char* aname, const char* atype, const std::string& dims,
                         const char* type, int precision) {
      s << "        <Attribute Name=\"" << aname << "\" AttributeType=\"" << atype
        << "\" Center=\"Node\">\n";
      item(dims, type, precision, aname);
      s << "        </Attribute>\n";
    };
    s << "      <Grid Name=\"bodies_" << snapshot_name(k) << "\" GridType=\"Uniform\">\n"
      << "        <Time Value=\"" << fmt_double(sn.time) << "\"/>\n"
      << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
      << "\" NodesPerElement=\"1\">\n"
      << "          <DataItem ItemType=\"HyperSlab\" Type=\"HyperSlab\" Dimensions=\"" << n
      << "\">\n"
      << "            <DataItem Dimensions=\"3 1\" Format=\"XML\">0 1 " << n << "</DataItem>\n"
      << "            <DataItem Dimensions=\"" << max_n
      << "\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">" << h5
      << ":/xdmf/vertex_index</DataItem>\n"
      << "          </DataItem>\n"
      << "        </Topology>\n"
      << "        <Geometry GeometryType=\"XYZ\">\n";
    item(n + " 3", "Float", 8, "position");
    s << "        </Geometry>\n";
    attribute("main_axis", "Vector", n + " 3", "Float", 8);
    attribute("velocity", "Vector", n + " 3", "Float", 8);
    attribute("quaternion", "Matrix", n + " 4", "Float", 8);
    attribute("species", "Scalar", n, "Int", 4);
    attribute("volume_diameter", "Scalar", n, "Float", 8);
    attribute("sphericity", "Scalar", n, "Float", 8);
    attribute("projected_diameter", "Scalar", n, "Float", 8);
    attribute("crosswise_sphericity", "Scalar", n, "Float", 8);
    s << "      </Grid>\n";
  }
  s << "    </Grid>\n";
}

std::string ResultWriter::xdmf() const
{
  // Paths are relative to the XDMF file, so the output folder can be moved or copied.
  const std::string h5 = fs::path(final_path_).filename().string();
  Index max_n = 0;
  for (const SnapshotInfo& sn : snapshots_) max_n = std::max({max_n, sn.n, sn.bodies});
  std::ostringstream s;
  s << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
       "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
       "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n"
       "  <Domain>\n"
       "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < snapshots_.size(); ++k) {
    const SnapshotInfo& sn = snapshots_[k];
    const std::string name = snapshot_name(k);
    const std::string where = h5 + ":/snapshots/" + name + "/";
    const std::string n = std::to_string(sn.n);
    auto item = [&](const std::string& dims, const char* type, int precision,
                    const std::string& dataset) {
      s << "          <DataItem Dimensions=\"" << dims << "\" NumberType=\"" << type
        << "\" Precision=\"" << precision << "\" Format=\"HDF\">" << where << dataset
        << "</DataItem>\n";
    };
    auto attribute = [&](const char* aname, const char* atype, const std::string& dims,
                         const char* type, int precision) {
      s << "        <Attribute Name=\"" << aname << "\" AttributeType=\"" << atype
        << "\" Center=\"Node\">\n";
      item(dims, type, precision, aname);
      s << "        </Attribute>\n";
    };
    s << "      <Grid Name=\"snapshot_" << name << "\" GridType=\"Uniform\">\n"
      << "        <Time Value=\"" << fmt_double(sn.time) << "\"/>\n"
      << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
      << "\" NodesPerElement=\"1\">\n";
    // Connectivity: elements 0..n-1 (start 0, stride 1, count n) of /xdmf/vertex_index.
    if (sn.n > 0)
      s << "          <DataItem ItemType=\"HyperSlab\" Type=\"HyperSlab\" Dimensions=\"" << n
        << "\">\n"
        << "            <DataItem Dimensions=\"3 1\" Format=\"XML\">0 1 " << n << "</DataItem>\n"
        << "            <DataItem Dimensions=\"" << max_n
        << "\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">" << h5
        << ":/xdmf/vertex_index</DataItem>\n"
        << "          </DataItem>\n";
    s << "        </Topology>\n"
      << "        <Geometry GeometryType=\"XYZ\">\n";
    item(n + " 3", "Float", 8, "position");
    s << "        </Geometry>\n";
    attribute("radius", "Scalar", n, "Float", 8);
    attribute("velocity", "Vector", n + " 3", "Float", 8);
    attribute("angular_velocity", "Vector", n + " 3", "Float", 8);
    attribute("force", "Vector", n + " 3", "Float", 8);
    attribute("species", "Scalar", n, "Int", 4);
    attribute("id", "Scalar", n, "Int", 8);
    if (sn.coordination) attribute("coordination", "Scalar", n, "Int", 4);
    s << "      </Grid>\n";
  }
  s << "    </Grid>\n";
  bodies_xdmf(s, h5, max_n);
  s << "  </Domain>\n"
       "</Xdmf>\n";
  return s.str();
}

// ---- checkpoints -------------------------------------------------------------------------------

namespace {
void write_checkpoint_meta(hid_t fid, const std::string& path, const CheckpointMeta& m);
void read_checkpoint_meta(hid_t fid, const std::string& path, CheckpointMeta& m);
}  // namespace

void write_checkpoint(const std::string& path, double time, long step, const ParticleSoA& p,
                      const CheckpointMeta* meta, const BodySoA* bodies)
{
  quiet_hdf5();
  check_sizes(p, path);
  const std::string tmp = path + ".tmp";
  const auto n = static_cast<hsize_t>(p.size());
  const int cap = p.hist_cap();
  const auto ucap = static_cast<hsize_t>(cap);
  const int c = p.hist_cur;
  if ((c != 0 && c != 1) || p.hist_n[c].size() != n || p.hist_id[c].size() != n * ucap ||
      p.hist_sx[c].size() != n * ucap || p.hist_sy[c].size() != n * ucap ||
      p.hist_sz[c].size() != n * ucap || p.hist_overflow.size() != n)
    throw std::runtime_error(path + ": contact history arrays have inconsistent sizes");

  const hid_t fid = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (fid < 0) fail(path, "cannot create " + tmp);
  Handle f(fid, H5Fclose);
  try {
    // Array order is kept: restart must reproduce the run bit for bit, including the sort order.
    const std::vector<Index> order = [&] {
      std::vector<Index> o(static_cast<std::size_t>(n));
      std::iota(o.begin(), o.end(), Index(0));
      return o;
    }();
    std::vector<double> d;
    interleave3(p.x, p.y, p.z, order, d);
    write_dataset(fid, "position", d, n, 3, path);
    interleave3(p.vx, p.vy, p.vz, order, d);
    write_dataset(fid, "velocity", d, n, 3, path);
    interleave3(p.wx, p.wy, p.wz, order, d);
    write_dataset(fid, "angular_velocity", d, n, 3, path);
    interleave3(p.fx, p.fy, p.fz, order, d);
    write_dataset(fid, "force", d, n, 3, path);
    interleave3(p.tx, p.ty, p.tz, order, d);
    write_dataset(fid, "torque", d, n, 3, path);
    write_dataset(fid, "radius", p.radius, n, 0, path);
    write_dataset(fid, "mass", p.mass, n, 0, path);
    write_dataset(fid, "inv_mass", p.inv_mass, n, 0, path);
    write_dataset(fid, "inv_inertia", p.inv_inertia, n, 0, path);
    write_dataset(fid, "id", p.id, n, 0, path);
    write_dataset(fid, "species", p.species, n, 0, path);
    write_dataset(fid, "body", p.body, n, 0, path);
    write_dataset(fid, "hist_overflow", p.hist_overflow, n, 0, path);
    // Only the current history buffer carries state into the next step.
    write_dataset(fid, "hist_n", p.hist_n[c], n, 0, path);
    write_dataset(fid, "hist_id", p.hist_id[c], n, ucap, path);
    write_dataset(fid, "hist_sx", p.hist_sx[c], n, ucap, path);
    write_dataset(fid, "hist_sy", p.hist_sy[c], n, ucap, path);
    write_dataset(fid, "hist_sz", p.hist_sz[c], n, ucap, path);
    write_scalar_attr<double>(fid, "time", time, path);
    write_scalar_attr<std::int64_t>(fid, "step", static_cast<std::int64_t>(step), path);
    write_scalar_attr<int>(fid, "hist_cap", cap, path);
    write_scalar_attr<std::int64_t>(fid, "n", static_cast<std::int64_t>(n), path);
    if (meta) write_checkpoint_meta(fid, path, *meta);
    if (bodies && bodies->size() > 0) write_bodies(fid, "bodies", *bodies, path);
    check(f.close(), path, "cannot close " + tmp);
    fsync_file(tmp);
    rename_over(tmp, path);
  } catch (...) {
    f.close();
    ::unlink(tmp.c_str());
    throw;
  }
}

namespace {

// Opens an HDF5 file read-only, with a clear message for the common failures (HDF5's own would be
// buried in driver details): "cannot read <what>", "not an HDF5 file<why>", "cannot open <what>".
Handle open_for_reading(const std::string& path, const char* what, const char* why)
{
  quiet_hdf5();
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) fail_errno(path, std::string("cannot read ") + what, errno);
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw std::runtime_error(path + ": not an HDF5 file" + why);
  }
  return Handle(check_id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), path,
                         std::string("cannot open ") + what),
                H5Fclose);
}

// A 1-D double dataset of any length.
std::vector<double> read_1d(hid_t loc, const std::string& ds, const std::string& path)
{
  Handle dset(check_id(H5Dopen2(loc, ds.c_str(), H5P_DEFAULT), path, "missing dataset " + ds),
              H5Dclose);
  Handle space(check_id(H5Dget_space(dset.get()), path, "cannot get dataspace of " + ds), H5Sclose);
  hsize_t n = 0;
  if (H5Sget_simple_extent_ndims(space.get()) != 1 ||
      H5Sget_simple_extent_dims(space.get(), &n, nullptr) < 0)
    throw std::runtime_error(path + ": dataset " + ds + " is not one-dimensional");
  std::vector<double> out;
  read_dataset(loc, ds, n, 0, out, path);
  return out;
}

std::vector<std::string> split_lines(const std::string& s)
{
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) out.push_back(l);
  return out;
}

void write_checkpoint_meta(hid_t fid, const std::string& path, const CheckpointMeta& m)
{
  write_string_attr(fid, "identity", m.identity, path);
  write_string_attr(fid, "run_id", m.run_id, path);
  std::string state;
  for (const auto& kv : m.state) state += kv.first + " " + fmt_double(kv.second) + "\n";
  write_string_attr(fid, "state", state, path);
  const ResultWriter::Series& s = m.series;
  Handle g(create_group(fid, "series", path), H5Gclose);
  std::string names;
  for (const std::string& n : s.names) names += n + "\n";
  write_string_attr(g.get(), "names", names, path);
  const auto rows = static_cast<hsize_t>(s.time.size());
  write_dataset(g.get(), "time", s.time, rows, 0, path);
  for (std::size_t i = 0; i < s.names.size() && i < s.values.size(); ++i)
    write_dataset(g.get(), s.names[i], s.values[i], rows, 0, path);
}

// The group written by write_bodies into b, checked against the n particles of the file: every
// member a sub-sphere whose `body` names its body.
void read_bodies(hid_t fid, const std::string& path, hsize_t n, BodySoA& b)
{
  if (H5Lexists(fid, "bodies", H5P_DEFAULT) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw std::runtime_error(path + ": sub-spheres without the group bodies");
  }
  Handle group(check_id(H5Gopen2(fid, "bodies", H5P_DEFAULT), path, "cannot open bodies"),
               H5Gclose);
  const hid_t g = group.get();
  const std::vector<double> im = read_1d(g, "inv_mass", path);
  const auto nb = static_cast<hsize_t>(im.size());
  b.inv_mass = im;
  std::vector<double> d;
  read_dataset(g, "position", nb, 3, d, path);
  split3(d, b.x, b.y, b.z);
  read_dataset(g, "velocity", nb, 3, d, path);
  split3(d, b.vx, b.vy, b.vz);
  read_dataset(g, "angular_velocity", nb, 3, d, path);
  split3(d, b.wx, b.wy, b.wz);
  read_dataset(g, "angular_momentum", nb, 3, d, path);
  split3(d, b.lx, b.ly, b.lz);
  read_dataset(g, "force", nb, 3, d, path);
  split3(d, b.fx, b.fy, b.fz);
  read_dataset(g, "torque", nb, 3, d, path);
  split3(d, b.tx, b.ty, b.tz);
  read_dataset(g, "moments", nb, 3, d, path);
  split3(d, b.i1, b.i2, b.i3);
  read_dataset(g, "quaternion", nb, 4, d, path);
  for (auto* v : {&b.q0, &b.q1, &b.q2, &b.q3}) v->resize(nb);
  for (std::size_t k = 0; k < nb; ++k) {
    b.q0[k] = d[4 * k];
    b.q1[k] = d[4 * k + 1];
    b.q2[k] = d[4 * k + 2];
    b.q3[k] = d[4 * k + 3];
  }
  read_dataset(g, "species", nb, 0, b.species, path);
  read_dataset(g, "member_offset", nb + 1, 0, b.member_offset, path);
  const auto nm = static_cast<hsize_t>(b.member_offset.back());
  bool ok = b.member_offset.front() == 0;
  for (hsize_t k = 0; k < nb; ++k) ok = ok && b.member_offset[k] < b.member_offset[k + 1];
  if (!ok) throw std::runtime_error(path + ": bodies/member_offset is not increasing from 0");
  read_dataset(g, "member", nm, 0, b.member, path);
  read_dataset(g, "offsets", nm, 3, d, path);
  split3(d, b.bx, b.by, b.bz);
  for (hsize_t k = 0; k < nm; ++k)
    if (b.member[k] < 0 || static_cast<hsize_t>(b.member[k]) >= n)
      throw std::runtime_error(path + ": bodies/member names no particle of the file");
}

void read_checkpoint_meta(hid_t fid, const std::string& path, CheckpointMeta& m)
{
  m.identity = read_string_attr(fid, "identity", path);
  m.run_id = read_string_attr(fid, "run_id", path);
  for (const std::string& l : split_lines(read_string_attr(fid, "state", path))) {
    const auto sp = l.rfind(' ');
    if (sp == std::string::npos) throw std::runtime_error(path + ": bad state line '" + l + "'");
    m.state.emplace_back(l.substr(0, sp), std::strtod(l.c_str() + sp + 1, nullptr));
  }
  if (H5Lexists(fid, "series", H5P_DEFAULT) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return;
  }
  Handle g(check_id(H5Gopen2(fid, "series", H5P_DEFAULT), path, "cannot open series"), H5Gclose);
  m.series.names = split_lines(read_string_attr(g.get(), "names", path));
  m.series.time = read_1d(g.get(), "time", path);
  for (const std::string& n : m.series.names) {
    m.series.values.push_back(read_1d(g.get(), n, path));
    if (m.series.values.back().size() != m.series.time.size())
      throw std::runtime_error(path + ": series " + n + " has another length than series/time");
  }
}

}  // namespace

std::vector<double> read_series(const std::string& path, const std::string& name)
{
  Handle f = open_for_reading(path, "result file", "");
  const std::string ds = "series/" + name;
  if (H5Lexists(f.get(), "series", H5P_DEFAULT) <= 0 ||
      H5Lexists(f.get(), ds.c_str(), H5P_DEFAULT) <= 0)
    throw std::runtime_error(path + ": no time series named " + name);
  return read_1d(f.get(), ds, path);
}

std::string read_root_string(const std::string& path, const std::string& name)
{
  Handle f = open_for_reading(path, "HDF5 file", "");
  return read_string_attr(f.get(), name, path);
}

std::size_t snapshot_count(const std::string& path)
{
  Handle f = open_for_reading(path, "result file", "");
  if (H5Lexists(f.get(), "snapshots", H5P_DEFAULT) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return 0;
  }
  Handle g(check_id(H5Gopen2(f.get(), "snapshots", H5P_DEFAULT), path, "cannot open snapshots"),
           H5Gclose);
  H5G_info_t info;
  check(H5Gget_info(g.get(), &info), path, "cannot list the snapshots");
  return static_cast<std::size_t>(info.nlinks);
}

std::size_t ResultWriter::copy_snapshots(const std::string& src, double before,
                                         std::string& problem)
{
  require_open("copy_snapshots()");
  if (!snapshots_.empty())
    throw std::runtime_error(part_path_ + ": copy_snapshots() after the first snapshot");
  problem.clear();
  Handle f = open_for_reading(src, "earlier result file", "");
  if (H5Lexists(f.get(), "snapshots", H5P_DEFAULT) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    problem = src + ": no group snapshots";
    return 0;
  }
  Handle g(check_id(H5Gopen2(f.get(), "snapshots", H5P_DEFAULT), src, "cannot open snapshots"),
           H5Gclose);
  H5G_info_t info;
  check(H5Gget_info(g.get(), &info), src, "cannot list the snapshots");
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    try {
      // By name, so in order of time (NNNNNN counts up).
      char name[64];
      if (H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name,
                             H5P_DEFAULT) < 0)
        fail(src, "cannot list snapshot " + std::to_string(i));
      Handle sg(check_id(H5Gopen2(g.get(), name, H5P_DEFAULT), src,
                         std::string("cannot open snapshot ") + name),
                H5Gclose);
      const double t = read_scalar_attr<double>(sg.get(), "time", src);
      const long step = static_cast<long>(read_scalar_attr<std::int64_t>(sg.get(), "step", src));
      if (!(t < before)) break;
      for (const char* d :
           {"position", "velocity", "angular_velocity", "force", "radius", "id", "species"})
        if (H5Lexists(sg.get(), d, H5P_DEFAULT) <= 0)
          throw std::runtime_error(src + ": snapshot " + name + " has no " + d);
      Handle d(check_id(H5Dopen2(sg.get(), "position", H5P_DEFAULT), src, "cannot open position"),
               H5Dclose);
      Handle sp(check_id(H5Dget_space(d.get()), src, "cannot get dataspace"), H5Sclose);
      hsize_t dims[2] = {0, 0};
      if (H5Sget_simple_extent_ndims(sp.get()) != 2 ||
          H5Sget_simple_extent_dims(sp.get(), dims, nullptr) < 0)
        throw std::runtime_error(src + ": snapshot " + name + ": position is not n x 3");
      const bool coordination = H5Lexists(sg.get(), "coordination", H5P_DEFAULT) > 0;
      const std::string to = "snapshots/" + snapshot_name(snapshots_.size());
      if (H5Ocopy(g.get(), name, file_, to.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0) {
        H5Ldelete(file_, to.c_str(), H5P_DEFAULT);  // no half copy stays
        fail(src, std::string("cannot copy snapshot ") + name);
      }
      snapshots_.push_back({t, step, static_cast<Index>(dims[0]), coordination});
    } catch (const std::runtime_error& e) {
      problem = e.what();
      H5Eclear2(H5E_DEFAULT);
      break;
    }
  }
  check(H5Fflush(file_, H5F_SCOPE_LOCAL), part_path_, "cannot flush");
  return snapshots_.size();
}

void read_checkpoint(const std::string& path, double& time, long& step, ParticleSoA& p,
                     CheckpointMeta* meta, BodySoA* bodies)
{
  Handle f = open_for_reading(path, "checkpoint", " (corrupt or truncated checkpoint)");
  const hid_t fid = f.get();

  const int cap = read_scalar_attr<int>(fid, "hist_cap", path);
  if (cap != p.hist_cap())
    throw std::runtime_error(path + ": checkpoint has hist_cap " + std::to_string(cap) +
                             ", this build/case uses " + std::to_string(p.hist_cap()));
  const auto n64 = read_scalar_attr<std::int64_t>(fid, "n", path);
  if (n64 < 0) throw std::runtime_error(path + ": negative particle count");
  const auto n = static_cast<hsize_t>(n64);
  const auto ucap = static_cast<hsize_t>(cap);
  const double t = read_scalar_attr<double>(fid, "time", path);
  const auto s = read_scalar_attr<std::int64_t>(fid, "step", path);

  // Everything goes into a fresh object first, so a failure half-way leaves p unchanged.
  ParticleSoA q(cap);
  std::vector<double> d;
  read_dataset(fid, "position", n, 3, d, path);
  split3(d, q.x, q.y, q.z);
  read_dataset(fid, "velocity", n, 3, d, path);
  split3(d, q.vx, q.vy, q.vz);
  read_dataset(fid, "angular_velocity", n, 3, d, path);
  split3(d, q.wx, q.wy, q.wz);
  read_dataset(fid, "force", n, 3, d, path);
  split3(d, q.fx, q.fy, q.fz);
  read_dataset(fid, "torque", n, 3, d, path);
  split3(d, q.tx, q.ty, q.tz);
  read_dataset(fid, "radius", n, 0, q.radius, path);
  read_dataset(fid, "mass", n, 0, q.mass, path);
  read_dataset(fid, "inv_mass", n, 0, q.inv_mass, path);
  read_dataset(fid, "inv_inertia", n, 0, q.inv_inertia, path);
  read_dataset(fid, "id", n, 0, q.id, path);
  read_dataset(fid, "species", n, 0, q.species, path);
  read_dataset(fid, "body", n, 0, q.body, path);
  read_dataset(fid, "hist_overflow", n, 0, q.hist_overflow, path);
  read_dataset(fid, "hist_n", n, 0, q.hist_n[0], path);
  read_dataset(fid, "hist_id", n, ucap, q.hist_id[0], path);
  read_dataset(fid, "hist_sx", n, ucap, q.hist_sx[0], path);
  read_dataset(fid, "hist_sy", n, ucap, q.hist_sy[0], path);
  read_dataset(fid, "hist_sz", n, ucap, q.hist_sz[0], path);
  CheckpointMeta m;
  if (meta) read_checkpoint_meta(fid, path, m);
  BodySoA b;
  const bool has_bodies = std::any_of(q.body.begin(), q.body.end(), [](int k) { return k >= 0; });
  if (has_bodies && !bodies)
    throw std::runtime_error(path +
                             ": the checkpoint holds multisphere bodies, which this run "
                             "does not take");
  if (has_bodies) read_bodies(fid, path, n, b);
  check(f.close(), path, "cannot close checkpoint");

  // The other buffer is written by the next force pass before it is read; empty slots as add().
  q.hist_n[1].assign(n, 0);
  q.hist_id[1].assign(n * ucap, Id(-1));
  q.hist_sx[1].assign(n * ucap, 0.0);
  q.hist_sy[1].assign(n * ucap, 0.0);
  q.hist_sz[1].assign(n * ucap, 0.0);
  q.hist_cur = 0;

  p = std::move(q);
  if (bodies) *bodies = std::move(b);
  time = t;
  step = static_cast<long>(s);
  if (meta) *meta = std::move(m);
}

// ---- fluid fields -------------------------------------------------------------------------------

void write_fluid_fields(const std::string& dir, double time, const int n[3], const double h[3],
                        const double origin[3], const std::vector<FluidField>& fields, FileSet* set)
{
  quiet_hdf5();
  fs::create_directories(dir);
  const std::string final_path = dir + "/fluid.h5", xdmf_path = dir + "/fluid.xdmf";
  const std::string path = set ? FileSet::staged_name(final_path) : final_path;
  const std::string tmp = path + ".tmp";
  const hsize_t count = static_cast<hsize_t>(n[0]) * n[1] * n[2];
  const hid_t fid = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (fid < 0) fail(path, "cannot create " + tmp);
  Handle f(fid, H5Fclose);
  try {
    for (const FluidField& fld : fields) {
      if (fld.values.size() != count)
        throw std::runtime_error(path + ": field " + fld.name + " has the wrong size");
      const hsize_t dims[3] = {static_cast<hsize_t>(n[2]), static_cast<hsize_t>(n[1]),
                               static_cast<hsize_t>(n[0])};
      Handle space(check_id(H5Screate_simple(3, dims, nullptr), path, "cannot create dataspace"),
                   H5Sclose);
      Handle dset(check_id(H5Dcreate2(fid, fld.name.c_str(), H5T_IEEE_F64LE, space.get(),
                                      H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                           path, "cannot create dataset " + fld.name),
                  H5Dclose);
      check(
          H5Dwrite(dset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, fld.values.data()),
          path, "cannot write dataset " + fld.name);
      check(dset.close(), path, "cannot close dataset " + fld.name);
    }
    write_scalar_attr<double>(fid, "time", time, path);
    for (int d = 0; d < 3; ++d) {
      write_scalar_attr<double>(fid, std::string("spacing_") + "xyz"[d], h[d], path);
      write_scalar_attr<double>(fid, std::string("origin_") + "xyz"[d], origin[d], path);
    }
    check(f.close(), path, "cannot close " + tmp);
    fsync_file(tmp);
    rename_over(tmp, path);
  } catch (...) {
    f.close();
    ::unlink(tmp.c_str());
    throw;
  }
  // XDMF: node counts and spacing in z, y, x order (XDMF's ORIGIN_DXDYDZ convention).
  // A temporal collection of one grid: the Xdmf3 readers ignore the time of a lone grid.
  std::string x =
      "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
      "  <Grid Name=\"fluid_series\" GridType=\"Collection\" CollectionType=\"Temporal\">\n"
      "  <Grid Name=\"fluid\" GridType=\"Uniform\">\n";
  x += "   <Time Value=\"" + fmt_double(time) + "\"/>\n";
  const std::string dims =
      std::to_string(n[2] + 1) + " " + std::to_string(n[1] + 1) + " " + std::to_string(n[0] + 1);
  x += "   <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" + dims + "\"/>\n";
  x += "   <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n";
  x += "    <DataItem Format=\"XML\" Dimensions=\"3\">" + fmt_double(origin[2]) + " " +
       fmt_double(origin[1]) + " " + fmt_double(origin[0]) + "</DataItem>\n";
  x += "    <DataItem Format=\"XML\" Dimensions=\"3\">" + fmt_double(h[2]) + " " +
       fmt_double(h[1]) + " " + fmt_double(h[0]) + "</DataItem>\n   </Geometry>\n";
  const std::string cdims =
      std::to_string(n[2]) + " " + std::to_string(n[1]) + " " + std::to_string(n[0]);
  for (const FluidField& fld : fields)
    x += "   <Attribute Name=\"" + fld.name +
         "\" Center=\"Cell\" AttributeType=\"Scalar\">\n"
         "    <DataItem Format=\"HDF\" NumberType=\"Float\" Precision=\"8\" Dimensions=\"" +
         cdims + "\">fluid.h5:/" + fld.name + "</DataItem>\n   </Attribute>\n";
  x += "  </Grid>\n  </Grid>\n </Domain>\n</Xdmf>\n";
  if (set) {
    write_text_atomic(FileSet::staged_name(xdmf_path), x);
    set->add(path, final_path);
    set->add(FileSet::staged_name(xdmf_path), xdmf_path);
  } else {
    write_text_atomic(xdmf_path, x);
  }
}

}  // namespace cakeflow::io
