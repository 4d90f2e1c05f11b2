// host/output.hpp -- result files (HDF5 + XDMF for ParaView), checkpoints, atomic text output.
//
// Every file that another program may read is made visible only when it is complete: it is
// written under a temporary name, synced and renamed over the final name, so a crash or a full
// disk never leaves a half-written file where a finished one is expected.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

#include "particles.hpp"

namespace cakeflow::io {

// Writes text to `path` atomically: writes path + ".tmp", fsyncs, renames over path. On any failure
// throws std::runtime_error("<path>: <why>") and leaves an existing `path` untouched, removes the tmp.
void write_text_atomic(const std::string& path, const std::string& text);

// Files that become visible together: a run's result set (result.h5, result.xdmf, checkpoint.h5,
// fluid.h5, fluid.xdmf, summary.json), so that a folder never holds a summary of one run beside
// the checkpoint of another. Each file is first written complete and synced under a staged name
// (add() records it); commit() writes DIR/commit.journal (the renames to do, atomically), renames
// every staged file over its final name in the order added, syncs the folder and removes the
// journal. A process killed inside those renames leaves the journal; finish_commit(DIR), run at
// the start of the next run into DIR, completes them. Destroyed without commit(): removes the
// staged files, except a result.h5.part (kept for inspection, as ResultWriter does).
class FileSet {
 public:
  explicit FileSet(const std::string& dir);
  ~FileSet();
  FileSet(const FileSet&) = delete;
  FileSet& operator=(const FileSet&) = delete;
  // `staged` and `final_path` must be in DIR. The staged name of FINAL for writers: FINAL + ".new".
  void add(const std::string& staged, const std::string& final_path);
  // `final_path` (in DIR) is removed at commit(), if it exists.
  void remove(const std::string& final_path);
  static std::string staged_name(const std::string& final_path) { return final_path + ".new"; }
  // Throws std::runtime_error("<path>: <why>"); a second call does nothing.
  void commit();

 private:
  std::string dir_;
  std::vector<std::pair<std::string, std::string>> files_;  // names inside dir_
  bool committed_ = false;
};
// Completes a commit that a killed process left half done (DIR/commit.journal): renames the staged
// files still there and removes the journal. Returns whether there was one.
bool finish_commit(const std::string& dir);

// Time-resolved results of one run: DIR/result.h5 plus DIR/result.xdmf for ParaView (one frame
// per snapshot).
// While the run is going the HDF5 file is DIR/result.h5.part; close() finishes it and renames it to
// DIR/result.h5 (an older result.h5 stays intact until then), and writes result.xdmf atomically.
// DIR is created if it does not exist.
class ResultWriter {
 public:
  // Throws std::runtime_error if it can't create DIR or the file.
  explicit ResultWriter(const std::string& dir);
  // If close() was not called: closes the HDF5 handle, leaves the .part file.
  ~ResultWriter();
  ResultWriter(const ResultWriter&) = delete;
  ResultWriter& operator=(const ResultWriter&) = delete;

  // One particle snapshot: group /snapshots/NNNNNN (6 digits, counting from 0) with datasets
  // position, velocity, angular_velocity, force (n x 3 double), radius (n double), id (n int64),
  // species (n int32) and, if `coordination` is non-null, coordination (n int32, in p's array
  // order like every other field); attributes time (double) and step (int64) on the group.
  // Rows are in order of increasing id, so snapshots are comparable across the run.
  // Written and flushed immediately; only a few numbers per snapshot stay in memory (for the XDMF).
  // A second call for the step of the last snapshot does nothing (one frame per step and time).
  // With multisphere `bodies` also: body (n int32, the body of each row, -1 for a lone sphere) and
  // the group bodies (write_bodies in host/output.cpp: centre of mass, velocities, orientation
  // quaternion, angular momentum, species, members as rows of this snapshot, body-frame offsets).
  void snapshot(double time, long step, const ParticleSoA& p,
                const std::vector<int>* coordination = nullptr, const BodySoA* bodies = nullptr);
  // The multisphere bodies at the last snapshot (host/body_coupling.hpp `body_records`): group
  // /snapshots/NNNNNN/bodies with position, velocity, main_axis (nb x 3 double), quaternion
  // (nb x 4 double, body -> space, scalar first), species (nb int32), volume_diameter, sphericity,
  // projected_diameter and crosswise_sphericity (nb double; the last two normal to the body's
  // velocity, z at rest); in result.xdmf a second temporal collection "bodies" (main_axis a
  // Vector for ParaView's glyphs). Call after snapshot(); nothing if that snapshot was skipped. If snapshot() wrote the group
  // (a BodySoA), only the descriptors and main_axis are added to it.
  struct Bodies {
    std::vector<double> position, velocity, main_axis, quaternion;
    std::vector<int> species;
    std::vector<double> volume_diameter, sphericity, projected_diameter, crosswise_sphericity;
  };
  void bodies(const Bodies& b);
  // One row of scalar time series; the names must be the same (same order) every call, the first
  // call fixes them. Names must be non-empty, unique, contain no '/' and not be "time".
  void series_row(double time, const std::vector<std::pair<std::string, double>>& values);
  // Run metadata as a string attribute on the root group (e.g. case path, kind, version).
  // Setting the same name again replaces the value.
  void attribute(const std::string& name, const std::string& value);
  // A profile over height: the 1-D double dataset /profiles/<name> (bin k covers
  // [z_lo + k bin, z_lo + (k + 1) bin]) with the attributes units (of the values), z_lo and
  // bin_width (double, m), z_units ("m") and description. Not referenced by the XDMF. A second
  // profile of the same name throws std::runtime_error.
  void profile(const std::string& name, const std::vector<double>& values, double z_lo, double bin,
               const std::string& units, const std::string& description);
  // Writes /series/time and /series/<name> (1-D double datasets), closes the file, renames
  // .part -> result.h5, writes DIR/result.xdmf (removes it when there was no snapshot). Throws
  // std::runtime_error on failure.
  // A second call after a successful one does nothing. With a FileSet the finished .part and the
  // XDMF (as result.xdmf.new) are added to it instead and become visible at its commit().
  void close(FileSet* set = nullptr);

  // A resumed run: copies the snapshots of an earlier result file `src` (result.h5 or a killed
  // run's result.h5.part) whose time is below `before`, in order, as this file's first snapshots.
  // Returns how many. Stops at the first one it cannot read (a snapshot a kill cut short) and
  // reports why in `problem`; what was copied stays. Throws std::runtime_error if `src` cannot be
  // opened at all. Call before the first snapshot().
  std::size_t copy_snapshots(const std::string& src, double before, std::string& problem);
  // The series rows so far, and a resumed run's earlier rows (call before the first series_row()).
  struct Series {
    std::vector<std::string> names;
    std::vector<double> time;
    std::vector<std::vector<double>> values;  // one column per name
  };
  Series series() const { return {series_names_, series_time_, series_values_}; }
  void preload_series(const Series& s);

  const std::string& result_path() const { return final_path_; }
  const std::string& xdmf_path() const { return xdmf_path_; }

 private:
  // What the XDMF needs to know about each snapshot already written.
  struct SnapshotInfo {
    double time;
    long step;
    Index n;
    bool coordination;
    Index bodies = -1;  // bodies written with the snapshot; -1: none
  };

  std::string xdmf() const;
  void bodies_xdmf(std::ostream& s, const std::string& h5, Index max_n) const;
  void require_open(const char* what) const;

  std::string dir_, part_path_, final_path_, xdmf_path_;
  std::int64_t file_ = -1;  // hid_t of the open .part file (hid_t is int64_t in HDF5 >= 1.10)
  bool closed_ = false;
  std::vector<SnapshotInfo> snapshots_;
  std::vector<std::string> series_names_;
  std::vector<double> series_time_;
  std::vector<std::vector<double>> series_values_;  // one column per name
};

// Checkpoint of the particle state for restart: `path` (e.g. DIR/checkpoint.h5) is written as
// path + ".tmp", synced, then renamed. Datasets, in the current array order (no sorting):
// position, velocity, angular_velocity, force, torque (n x 3 double), radius, mass, inv_mass,
// inv_inertia (n double), id (n int64), species, body, hist_overflow, hist_n (n int32),
// hist_id (n x cap int64), hist_sx, hist_sy, hist_sz (n x cap double) -- the CURRENT history
// buffer only; attributes time (double), step (int64), hist_cap (int32), n (int64).
// With `meta` also: the string attributes `identity` (the case keys a restart must keep,
// "key = value" lines) and `run_id`, the group /series (the run's time series so far, names in the
// attribute `names`) and the attribute `state` ("name value" lines: an experiment's running values,
// e.g. the largest speed so far), so that a resumed run can describe the whole run.
struct CheckpointMeta {
  std::string identity, run_id;
  std::vector<std::pair<std::string, double>> state;
  ResultWriter::Series series;
};
// With multisphere `bodies`: their whole state in the group /bodies (members as array indices).
void write_checkpoint(const std::string& path, double time, long step, const ParticleSoA& p,
                      const CheckpointMeta* meta = nullptr, const BodySoA* bodies = nullptr);
// Reads it back into p: every per-particle vector, hist_cur = 0, history buffer 0 from the file,
// buffer 1 sized the same and empty (counts and displacements 0, partner ids -1 as in add()).
// Throws std::runtime_error("<path>: <why>") on a missing/corrupt file or a hist_cap mismatch with
// p.hist_cap(); p is left unchanged then.
// With `meta`: fills it from the file (empty strings and no series for a checkpoint without them).
// With `bodies`: the checkpoint's bodies (none for a sphere checkpoint); a checkpoint with
// sub-spheres read without `bodies`, or without a consistent /bodies group, throws.
void read_checkpoint(const std::string& path, double& time, long& step, ParticleSoA& p,
                     CheckpointMeta* meta = nullptr, BodySoA* bodies = nullptr);

// A string attribute of the root group of an HDF5 file (e.g. result.h5's "run_id"); empty if the
// file has none. Throws std::runtime_error if the file cannot be opened.
std::string read_root_string(const std::string& path, const std::string& name);
// The number of groups in /snapshots of a result file (0 if it has none). Throws
// std::runtime_error if the file cannot be opened.
std::size_t snapshot_count(const std::string& path);

// One time series of a finished result.h5: /series/<name> (1-D double), e.g. "time" or
// "velocity_z". Throws std::runtime_error("<path>: <why>") on a missing file or dataset.
std::vector<double> read_series(const std::string& path, const std::string& name);

// Cell-centred fluid fields of one moment: DIR/fluid.h5 (datasets NAME of shape nz x ny x nx,
// x fastest, attributes origin, spacing, time) and DIR/fluid.xdmf (a 3DCoRectMesh with the fields
// as cell data, for ParaView). Both written atomically (temporary name, then rename).
struct FluidField {
  std::string name;
  std::vector<double> values;  // nx ny nz values, x fastest
};
// With a FileSet both are staged (fluid.h5.new, fluid.xdmf.new) and added to it.
void write_fluid_fields(const std::string& dir, double time, const int n[3], const double h[3],
                        const double origin[3], const std::vector<FluidField>& fields,
                        FileSet* set = nullptr);

}  // namespace cakeflow::io
