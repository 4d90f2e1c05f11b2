// Multisphere clumps in the dry packing (issue 23, point 4): the bed measures count a clump's
// union volume once (lens_slab_volume, body_overlaps), a pour of clumps and spheres writes its
// bodies into result.h5 and its checkpoints, and a restart of it continues bit for bit.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cakeflow/parallel.hpp"
#include "clump_properties.hpp"
#include "output.hpp"
#include "packing_metrics.hpp"
#include "run.hpp"
#include "simulation.hpp"

using namespace cakeflow;

namespace {

std::string out(const std::string& rel) { return std::string(CAKEFLOW_TEST_OUT) + "/" + rel; }

// One body of two equal sub-spheres (radius r, centres l apart) at `c`, its axis along `axis`
// (unit), placed by hand: the members at c -+ l/2 axis.
void add_pair(ParticleSoA& p, BodySoA& b, Id& id, const double c[3], const double axis[3], double r,
              double l)
{
  const std::vector<SubSphere> sub = {{-0.5 * l, 0, 0, r}, {0.5 * l, 0, 0, r}};
  const ClumpProperties cp = clump_properties(sub, 2500.0);
  std::vector<std::array<double, 4>> off;
  for (const SubSphere& s : cp.body) off.push_back({s.x, s.y, s.z, s.r});
  const double q[4] = {1, 0, 0, 0};
  const Index first = p.size();
  b.add(p, id, 0, c, q, cp.mass, cp.moments.data(), off);
  for (int k = 0; k < 2; ++k) {
    const double s = k == 0 ? -0.5 : 0.5;
    p.x[first + k] = c[0] + s * l * axis[0];
    p.y[first + k] = c[1] + s * l * axis[1];
    p.z[first + k] = c[2] + s * l * axis[2];
  }
}

Box unit_box(double w, double h)
{
  Box box;
  for (int d = 0; d < 3; ++d) box.lo[d] = 0.0;
  box.len[0] = box.len[1] = w;
  box.len[2] = h;
  box.periodic[0] = box.periodic[1] = true;
  box.periodic[2] = false;
  return box;
}

}  // namespace

// The lens in closed form against its z integral: a lens cut by planes into pieces sums to the
// closed form within 1e-6 of the lens (the integration's stated error; measured about 1e-9).
TEST(ClumpPacking, LensSlabVolumesSumToTheClosedFormLens)
{
  const double r1 = 125e-6, r2 = 110e-6;
  for (const double d : {0.0, 30e-6, 141e-6, 226e-6}) {
    const double dx = 0.6 * d, dy = 0.0, dz = 0.8 * d;  // tilted against z
    const double whole = lens_volume(r1, r2, d);
    ASSERT_GT(whole, 0.0);
    double sum = 0.0;
    const double z1 = 1e-3;
    for (int k = -8; k < 8; ++k)
      sum += lens_slab_volume(z1, r1, dx, dy, dz, r2, z1 + k * 37e-6, z1 + (k + 1) * 37e-6);
    // The pieces cover [z1 - 296 um, z1 + 296 um], the whole lens.
    EXPECT_NEAR(sum / whole, 1.0, 1e-6) << "d = " << d;
  }
  // Two equal spheres d apart: pi (4r + d) (2r - d)^2 / 12.
  const double r = 120e-6, d = 226e-6;
  EXPECT_NEAR(lens_volume(r, r, d) / (M_PI * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12), 1.0,
              1e-12);
}

// A vertical two-sphere clump cut by the bulk slab: the union's volume in [a, b] is sphere 1's
// below the mid-plane and sphere 2's above it (the larger cross-section), exact; the measures of
// bed_metrics and the profile agree with it to the lens integral's stated error (1e-6 of the
// lens), and without the overlaps they would count the lens twice.
TEST(ClumpPacking, BedMeasuresCountAClumpsUnionVolumeOnce)
{
  const double r = 125e-6, l = 141e-6, w = 1e-3;
  const Box box = unit_box(w, 2e-3);
  ParticleSoA p(16);
  BodySoA b;
  Id id = 0;
  const double c[3] = {0.5e-3, 0.5e-3, 0.5e-3}, up[3] = {0, 0, 1};
  add_pair(p, b, id, c, up, r, l);
  const BodyOverlaps o = body_overlaps(p, b);
  ASSERT_EQ(o.lenses.size(), 1u);
  const std::vector<SubSphere> sub = {{-0.5 * l, 0, 0, r}, {0.5 * l, 0, 0, r}};
  const double v_union = clump_properties(sub, 2500.0).volume;
  std::vector<int> coord(2, 0);
  std::vector<double> ovl(2, 0.0);
  // The top-particle measure: H = the upper centre, solid = the union.
  const double margin = 0.1e-3;
  const BedMetrics m = bed_metrics(p, box, coord, ovl, margin, &o);
  const double h = 0.5e-3 + 0.5 * l;
  EXPECT_NEAR((1.0 - m.void_fraction_top) * w * w * h / v_union, 1.0, 1e-12);
  // The bulk slab [0.1 mm, H - 0.1 mm] cuts the lower sphere and the lens.
  const double a = margin, top = h - margin, zm = 0.5e-3;
  const double exact = sphere_slab_volume(zm - 0.5 * l, r, a, std::min(top, zm)) +
                       sphere_slab_volume(zm + 0.5 * l, r, std::max(a, zm), top);
  // The lens is 14 % of the clump: 1e-6 of it is 1.4e-7 of the clump.
  const double tol = 1e-6 * lens_volume(r, r, l) / v_union;
  EXPECT_NEAR((1.0 - m.void_fraction_bulk) * w * w * (top - a) / exact, 1.0, tol);
  const BedMetrics twice = bed_metrics(p, box, coord, ovl, margin);
  EXPECT_GT((1.0 - twice.void_fraction_bulk) / (1.0 - m.void_fraction_bulk), 1.03);  // 1.038
  // The profile over the whole clump sums to the union volume.
  const double bin = 23e-6;
  const VoidProfile pr = particle_void_profile(p, box, bin, 60, &o);
  double vs = 0.0;
  for (double e : pr.eps) vs += (1.0 - e) * w * w * bin;
  EXPECT_NEAR(vs / v_union, 1.0, tol);  // measured 4.3e-8
}

// A clump across the periodic x face: the lens is found by the minimum image (else the far
// image would give no lens and count it twice).
TEST(ClumpPacking, ALensAcrossAPeriodicFaceIsCountedOnce)
{
  const double r = 120e-6, l = 226e-6, w = 1e-3;
  const Box box = unit_box(w, 2e-3);
  ParticleSoA p(16);
  BodySoA b;
  Id id = 0;
  const double c[3] = {0.0, 0.5e-3, 0.5e-3}, ax[3] = {1, 0, 0};
  add_pair(p, b, id, c, ax, r, l);
  p.x[0] += w;  // the lower member wrapped into the box
  const BodyOverlaps o = body_overlaps(p, b);
  std::vector<int> coord(2, 0);
  std::vector<double> ovl(2, 0.0);
  const BedMetrics m = bed_metrics(p, box, coord, ovl, 0.0, &o);
  const std::vector<SubSphere> sub = {{-0.5 * l, 0, 0, r}, {0.5 * l, 0, 0, r}};
  const double v_union = clump_properties(sub, 2500.0).volume;
  EXPECT_NEAR((1.0 - m.void_fraction_top) * w * w * 0.5e-3 / v_union, 1.0, 1e-12);
}

// A pour of 60 clumps (particle D of Table 4.14) and 40 spheres: result.h5 holds every
// sub-sphere as a sphere row plus the bodies, the checkpoint holds the bodies, and a run resumed
// from its checkpoint at 4 ms ends at 8 ms with the same particles and bodies, bit for bit, as
// the run that went through. One thread (a unit test on a shared machine; the bodies' kernels are
// checked 1 against 2 threads in tests/test_clump.cpp).
TEST(ClumpPacking, AMixedClumpPourRestartsBitForBit)
{
  // DemSystem::place_bodies: multisphere bodies run on the host only in this version
  if (cakeflow::device::present()) GTEST_SKIP() << "multisphere bodies are not on the device yet";
  const std::string file = out("clump_pour.toml");
  std::filesystem::create_directories(CAKEFLOW_TEST_OUT);
  std::ofstream(file) << R"([experiment]
kind = "packing"
min_time = 1.0
[domain]
size = [1.8e-3, 1.8e-3, 4e-3]
periodic = [true, true, false]
top_wall = false
[time]
dt = 5e-7
end = 0.008
[species.pair]
shape = { sub_diameter = 250e-6, center_distance = 141e-6 }
count = 60
[species.ball]
diameter = 250e-6
count = 40
[interaction]
sliding_friction = 0.6
[insertion]
region_min = [0.0, 0.0, 0.05e-3]
region_max = [1.8e-3, 1.8e-3, 2.2e-3]
[output]
snapshot_interval = 0.004
checkpoint_interval = 0.004
)";
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  RunOptions o;
  o.quiet = true;
  o.out_dir = out("clump_pour/through");
  std::filesystem::remove_all(out("clump_pour"));
  const ExperimentResult full = run_packing(load_case(file), o);
  EXPECT_EQ(full.n_particles, 160);  // 60 x 2 sub-spheres + 40 spheres
  RunOptions h = o;
  h.out_dir = out("clump_pour/half");
  run_packing(load_case(file, {"time.end=0.004"}), h);
  RunOptions r = o;
  r.out_dir = out("clump_pour/resumed");
  r.restart = h.out_dir + "/checkpoint.h5";
  run_packing(load_case(file), r);
  omp_set_num_threads(threads);

  ParticleSoA a(16), c(16);
  BodySoA ba, bc;
  double ta, tc;
  long sa, sc;
  io::read_checkpoint(o.out_dir + "/checkpoint.h5", ta, sa, a, nullptr, &ba);
  io::read_checkpoint(r.out_dir + "/checkpoint.h5", tc, sc, c, nullptr, &bc);
  EXPECT_EQ(sa, 16000);
  EXPECT_EQ(sc, sa);
  ASSERT_EQ(ba.size(), 60);
  ASSERT_EQ(bc.size(), 60);
  EXPECT_EQ(a.id, c.id);
  EXPECT_EQ(a.x, c.x);
  EXPECT_EQ(a.z, c.z);
  EXPECT_EQ(a.vz, c.vz);
  EXPECT_EQ(a.wx, c.wx);
  EXPECT_EQ(ba.x, bc.x);
  EXPECT_EQ(ba.z, bc.z);
  EXPECT_EQ(ba.vz, bc.vz);
  EXPECT_EQ(ba.q0, bc.q0);
  EXPECT_EQ(ba.q3, bc.q3);
  EXPECT_EQ(ba.lx, bc.lx);
  EXPECT_EQ(ba.member, bc.member);
  // The pour moved: the bodies fell (not a trivially equal state at rest).
  double fall = 0.0;
  for (double v : ba.vz) fall = std::min(fall, v);
  EXPECT_LT(fall, -0.01);

  // result.h5: the last snapshot has 160 sphere rows with their body and the 60 bodies.
  const std::string res = o.out_dir + "/result.h5";
  ASSERT_EQ(io::snapshot_count(res), 3u);
  const hid_t f = H5Fopen(res.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  auto rows = [&](const char* ds) {
    const hid_t d = H5Dopen2(f, ds, H5P_DEFAULT);
    if (d < 0) return hsize_t(0);
    const hid_t s = H5Dget_space(d);
    hsize_t dims[2] = {0, 0};
    H5Sget_simple_extent_dims(s, dims, nullptr);
    H5Sclose(s);
    H5Dclose(d);
    return dims[0];
  };
  EXPECT_EQ(rows("snapshots/000002/radius"), 160u);
  EXPECT_EQ(rows("snapshots/000002/body"), 160u);
  EXPECT_EQ(rows("snapshots/000002/bodies/quaternion"), 60u);
  EXPECT_EQ(rows("snapshots/000002/bodies/position"), 60u);
  H5Fclose(f);
}
