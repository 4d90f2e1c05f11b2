// host/output.hpp -- result files (HDF5 + XDMF for ParaView), checkpoints, atomic text output.
//
// Every file that another program may read is made visible only when it is complete: it is
// written under a temporary name, synced and renamed over the final name, so a crash or a full
// disk never leaves a half-written file where a finished one is expected.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "particles.hpp"

namespace cakeflow::io {

// Writes text to `path` atomically: writes path + ".tmp", fsyncs, renames over path. On any failure
// throws std::runtime_error("<path>: <why>") and leaves an existing `path` untouched, removes the tmp.
void write_text_atomic(const std::string& path, const std::string& text);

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
  void snapshot(double time, long step, const ParticleSoA& p,
                const std::vector<int>* coordination = nullptr);
  // One row of scalar time series; the names must be the same (same order) every call, the first
  // call fixes them. Names must be non-empty, unique, contain no '/' and not be "time".
  void series_row(double time, const std::vector<std::pair<std::string, double>>& values);
  // Run metadata as a string attribute on the root group (e.g. case path, kind, version).
  // Setting the same name again replaces the value.
  void attribute(const std::string& name, const std::string& value);
  // Writes /series/time and /series/<name> (1-D double datasets), closes the file, renames
  // .part -> result.h5, writes DIR/result.xdmf (removes it when there was no snapshot). Throws
  // std::runtime_error on failure.
  // A second call after a successful one does nothing.
  void close();

  const std::string& result_path() const { return final_path_; }
  const std::string& xdmf_path() const { return xdmf_path_; }

 private:
  // What the XDMF needs to know about each snapshot already written.
  struct SnapshotInfo {
    double time;
    long step;
    Index n;
    bool coordination;
  };

  std::string xdmf() const;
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
void write_checkpoint(const std::string& path, double time, long step, const ParticleSoA& p);
// Reads it back into p: every per-particle vector, hist_cur = 0, history buffer 0 from the file,
// buffer 1 sized the same and empty (counts and displacements 0, partner ids -1 as in add()).
// Throws std::runtime_error("<path>: <why>") on a missing/corrupt file or a hist_cap mismatch with
// p.hist_cap(); p is left unchanged then.
void read_checkpoint(const std::string& path, double& time, long& step, ParticleSoA& p);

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
void write_fluid_fields(const std::string& dir, double time, const int n[3], const double h[3],
                        const double origin[3], const std::vector<FluidField>& fields);

}  // namespace cakeflow::io
