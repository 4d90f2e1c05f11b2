// host/projection.hpp -- the pressure step of the fluid solver: PressureSolver, a matrix-free
// preconditioned conjugate-gradient solve of -div(K grad p) = b on the 7-point stencil with a
// Jacobi or geometric-multigrid preconditioner (DESIGN sec. 4; issue 3), implemented in
// host/projection.cpp.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cakeflow/fluid_kernels.hpp"
#include "cakeflow/grid.hpp"
#include "cakeflow/parallel.hpp"

namespace cakeflow {

// Host vectors made resident on the offload device (device::enter) for the life of this object.
// A copy holds none (the copied vectors have buffers of their own); a move takes them over.
class DeviceMirror {
 public:
  DeviceMirror() = default;
  DeviceMirror(const DeviceMirror&) {}
  DeviceMirror(DeviceMirror&& o) noexcept : v_(std::move(o.v_)) { o.v_.clear(); }
  DeviceMirror& operator=(const DeviceMirror&) = delete;
  DeviceMirror& operator=(DeviceMirror&&) = delete;
  ~DeviceMirror() { release(); }
  void add(std::vector<double>& a)
  {
    device::enter(a.data(), static_cast<Index>(a.size()));
    v_.emplace_back(a.data(), static_cast<Index>(a.size()));
  }
  void release()
  {
    for (auto& e : v_) device::exit(e.first, e.second);
    v_.clear();
  }
  bool empty() const { return v_.empty(); }

 private:
  std::vector<std::pair<double*, Index>> v_;
};

enum class Preconditioner { Jacobi, Multigrid };

struct CgOptions {
  Preconditioner precond = Preconditioner::Multigrid;
  double tolerance = 1e-10;  // on ||r|| / ||b||
  int max_iterations = 1000;
  int pre_smooth = 2,
      post_smooth = 2;     // smoothing sweeps per V-cycle level (red-black Gauss-Seidel)
  int coarse_sweeps = 30;  // symmetric sweep pairs on the coarsest level
  int slabs =
      0;  // Jacobi path: z slabs of the one-pass CG (0: one per thread); results do not depend on it
};

struct CgStats {
  int iterations = 0;
  double relative_residual = 0.0;
  bool converged = false;
  std::vector<double> history;  // ||r|| / ||b|| after each iteration
};

// CG that did not reach its tolerance: the run stops with the residual history (issue 3).
class CgNotConverged : public std::runtime_error {
 public:
  CgNotConverged(const std::string& what, CgStats s) : std::runtime_error(what), stats(std::move(s))
  {
  }
  CgStats stats;
};

// Matrix-free PCG on a 7-point stencil with a Jacobi or geometric-multigrid (V-cycle) preconditioner.
class PressureSolver {
 public:
  // Sets the operator -div(K grad .) from face coefficients K (kernels::poisson_face_coefficients)
  // and builds the multigrid hierarchy.
  void set_operator(const FluidGrid& g, const double* kx, const double* ky, const double* kz,
                    const CgOptions& opt);
  // Solves A x = b from the initial guess in x. Throws CgNotConverged.
  CgStats solve(const double* b, double* x);
  // The physical operator of the finest level (for tests and benchmarks).
  StencilView stencil() const { return level_view(0); }
  StencilView scaled_stencil() const;
  int levels() const { return static_cast<int>(levels_.size()); }
  const CgOptions& options() const { return opt_; }
  // True when the operator has a null space (no outlet face): solutions are fixed to zero mean.
  bool singular() const { return singular_; }
  // Device path (FluidSolver::use_device): the hierarchy is built once and resident on the device;
  // set_operator and solve then take device addresses and run every kernel there; the Jacobi path
  // is a plain Jacobi-PCG there (the host's slab wavefront needs host threads and barriers).
  void use_device() { dev_ = true; }
  // Block partials copied down for the inner products (device path).
  long reduction_copies() const { return reduction_copies_; }

 private:
  struct Level {
    FluidGrid g;
    int f[3] = {1, 1, 1};  // coarsening factors from the level above to this one
    bool rb = true;        // red-black smoothing possible (even counts along periodic axes)
    std::vector<double> ax, ay, az, diag, x, b, r;
  };
  StencilView level_view(int l) const;
  void build_levels(const FluidGrid& g);
  void map_levels();
  void vcycle(int l);
  double sum_blocks(const std::vector<double>& blocks, Index n) const;
  double block_sum(Index n);
  void remove_mean(Index n, double* x);
  CgStats solve_jacobi(const double* b, double* x);
  CgStats solve_jacobi_device(const double* b, double* x);
  CgStats solve_multigrid(const double* b, double* x);
  // The opening of the block-reduction CG paths (multigrid, device Jacobi): |b|, r = b - A x and
  // (r, r), the stopping target, the first relative residual into st, and p0 = 0.
  struct CgStart {
    double bnorm, rr, target;
  };
  CgStart cg_start(const StencilView& a, const double* b, const double* x, CgStats& st);
  // The address kernels use: the device's on the device path, else the host's.
  double* dp(const std::vector<double>& v) const;
  // The device path, and kernels called now run on the device (not inside a HostScope).
  bool on_dev() const { return dev_ && device::active(); }

  CgOptions opt_;
  bool singular_ = false;
  std::vector<Level> levels_;
  std::vector<double> sx_, sy_, sz_, sqrt_d_;  // Jacobi-scaled operator
  std::vector<double> r_, z_, p0_, p1_, q_, blocks_;
  std::vector<double> pub_, scratch_, plane_sums_;  // one-pass CG (kernels/pressure_cg.cpp)
  std::vector<double> bb_;                          // device path: the right-hand side copy
  bool dev_ = false;
  long reduction_copies_ = 0;
  DeviceMirror mirror_;  // last: released before the arrays
};

}  // namespace cakeflow
