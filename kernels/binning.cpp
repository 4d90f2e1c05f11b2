// kernels/binning.cpp -- counting sort of particles into bins and the full neighbour list.
//
// Bins are at least one interaction range wide, so every partner of a particle lies in its own bin
// or one of the 26 around it (periodic axes wrap). The sort is a stable counting sort, serial and
// O(n + bins), so the particle order -- and with it every later summation order -- is the same for
// any thread count. The neighbour passes are gathers: particle i writes only its own entries.
// sort_by_key is the same sort in parallel passes (host threads or a device, no atomics), and
// permute_in_place applies its order to a resident array.
#include <cmath>

#include "cakeflow/kernels.hpp"
#include "geometry.hpp"

namespace cakeflow::kernels {

CAKEFLOW_KERNEL_BEGIN
namespace {

inline int clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

inline int bin_coord(double x, const BinGrid& g, int d)
{
  return clampi(static_cast<int>(std::floor((x - g.lo[d]) * g.inv_h[d])), 0, g.n[d] - 1);
}

// Unique neighbour-bin offsets along one axis (1, 2 or 3 of them when the axis has < 3 bins).
inline int axis_stencil(const BinGrid& g, int d, int c, int* out)
{
  int m = 0;
  for (int o = -1; o <= 1; ++o) {
    int q = c + o;
    if (g.periodic[d]) {
      q = (q + g.n[d]) % g.n[d];
    } else if (q < 0 || q >= g.n[d]) {
      continue;
    }
    bool dup = false;
    for (int k = 0; k < m; ++k) dup = dup || (out[k] == q);
    if (!dup) out[m++] = q;
  }
  return m;
}

// The candidates j != i in the stencil of i's bin within r_i + r_j + skin: counted, and written
// to out[0 ..) unless out is null. Plain locals, no lambda capturing one by reference (clang 14's
// device optimizer miscompiles that; kernels/contact_list.cpp).
inline Index candidates(const ParticleView& p, const Box& box, const BinGrid& g,
                        const Index* cell_start, double skin, Index i, Index* out)
{
  const double xi = p.x[i], yi = p.y[i], zi = p.z[i], ri = p.radius[i];
  const Id idi = p.id[i];
  const int bi = p.body != nullptr ? p.body[i] : -1;  // sub-spheres of one body never interact
  int sx[3], sy[3], sz[3];
  const int mx = axis_stencil(g, 0, bin_coord(xi, g, 0), sx);
  const int my = axis_stencil(g, 1, bin_coord(yi, g, 1), sy);
  const int mz = axis_stencil(g, 2, bin_coord(zi, g, 2), sz);
  Index m = 0;
  for (int c = 0; c < mz; ++c)
    for (int b = 0; b < my; ++b)
      for (int a = 0; a < mx; ++a) {
        const Index cell = g.bin(sx[a], sy[b], sz[c]);
        for (Index j = cell_start[cell]; j < cell_start[cell + 1]; ++j) {
          if (p.id[j] <= idi) continue;  // half list: the lower id owns the pair
          if (bi >= 0 && p.body[j] == bi) continue;
          const double dx = min_image(xi - p.x[j], box, 0);
          const double dy = min_image(yi - p.y[j], box, 1);
          const double dz = min_image(zi - p.z[j], box, 2);
          const double cut = ri + p.radius[j] + skin;
          if (dx * dx + dy * dy + dz * dz < cut * cut) {
            if (out) out[m] = j;
            ++m;
          }
        }
      }
  return m;
}

}  // namespace
CAKEFLOW_KERNEL_END

void bin_particles(const ParticleView& p, const BinGrid& g, int* cell_of)
{
  const Index n = p.n;
  parallel_for(n, [=](Index i) {
    const int a = bin_coord(p.x[i], g, 0), b = bin_coord(p.y[i], g, 1), c = bin_coord(p.z[i], g, 2);
    cell_of[i] = g.bin(a, b, c);
  });
}

void counting_sort(const int* cell_of, Index n, Index ncell, Index* cell_start, Index* order)
{
  for (Index c = 0; c <= ncell; ++c) cell_start[c] = 0;
  for (Index i = 0; i < n; ++i) ++cell_start[cell_of[i] + 1];
  for (Index c = 0; c < ncell; ++c) cell_start[c + 1] += cell_start[c];
  // Stable placement: particles keep their relative order inside a bin. cell_start[c] is used as
  // a running cursor and restored afterwards.
  for (Index i = 0; i < n; ++i) order[cell_start[cell_of[i]]++] = i;
  for (Index c = ncell; c > 0; --c) cell_start[c] = cell_start[c - 1];
  cell_start[0] = 0;
}

// --- the device-capable stable sort ---------------------------------------------------------
// An LSD radix sort over 8-bit digits of the key: per digit, every block of kSortBlock positions
// counts its digits into its own column of the histogram (one writer per block), an exclusive scan
// over the histogram in (digit, block) order gives each block its first position per digit, and
// each block scatters its elements in position order from there (one writer per block: the
// positions of distinct blocks are disjoint). Each pass is a stable sort by its digit, so the
// result is the stable sort by key: exactly counting_sort's order, on any device and any thread
// count. No atomics.

namespace {
constexpr int kRadixBits = 8;
constexpr Index kRadix = Index(1) << kRadixBits;
constexpr Index kSortBlock = 1024;

inline Index sort_blocks(Index n) { return (n + kSortBlock - 1) / kSortBlock; }

// 8-bit digits needed for keys in [0, nkey), at least one.
inline int radix_passes(Index nkey)
{
  int p = 1;
  for (Index v = (nkey - 1) >> kRadixBits; v > 0; v >>= kRadixBits) ++p;
  return p;
}
}  // namespace

Index exclusive_scan_scratch(Index m) { return reduction_blocks(m) + 1; }

void exclusive_scan(const Index* in, Index m, Index* out, Index* scratch)
{
  const Index nb = reduction_blocks(m);
  Index* sums = scratch;
  parallel_for(nb, [=](Index b) {
    const Index i1 = (b + 1) * kReductionBlock < m ? (b + 1) * kReductionBlock : m;
    Index s = 0;
    for (Index i = b * kReductionBlock; i < i1; ++i) s += in[i];
    sums[b] = s;
  });
  // The block totals in block order: one pass (serial, a few thousand blocks at most per 10^6).
  parallel_for(1, [=](Index) {
    Index run = 0;
    for (Index b = 0; b < nb; ++b) {
      const Index s = sums[b];
      sums[b] = run;
      run += s;
    }
    sums[nb] = run;
    out[m] = run;
  });
  parallel_for(nb, [=](Index b) {
    const Index i1 = (b + 1) * kReductionBlock < m ? (b + 1) * kReductionBlock : m;
    Index run = sums[b];
    for (Index i = b * kReductionBlock; i < i1; ++i) {
      const Index v = in[i];
      out[i] = run;
      run += v;
    }
  });
}

Index sort_by_key_scratch(Index n)
{
  const Index hist = kRadix * sort_blocks(n) + 1;
  return 3 * n + hist + exclusive_scan_scratch(hist);
}

void sort_by_key(const int* key, Index n, Index nkey, Index* start, Index* order, Index* scratch)
{
  const Index nb = sort_blocks(n);
  const Index nh = kRadix * nb;
  Index* const ka = scratch;
  Index* const kb = scratch + n;
  Index* const ia = scratch + 2 * n;
  Index* const hist = scratch + 3 * n;
  Index* const scan = hist + nh + 1;
  const int passes = radix_passes(nkey);
  const Index* skey = nullptr;  // the keys in the order of the last pass (ka or kb)
  for (int pass = 0; pass < passes; ++pass) {
    const int shift = kRadixBits * pass;
    // Sources: the input (pass 0: key[i], index i), else the previous pass's output.
    const Index* src_k = pass == 0 ? nullptr : (pass % 2 == 1 ? ka : kb);
    const Index* src_i = pass == 0 ? nullptr : ((passes - pass) % 2 == 0 ? order : ia);
    Index* dst_k = pass % 2 == 0 ? ka : kb;
    Index* dst_i = (passes - 1 - pass) % 2 == 0 ? order : ia;  // the last pass writes order
    parallel_for(nb, [=](Index b) {
      for (Index d = 0; d < kRadix; ++d) hist[d * nb + b] = 0;
      const Index i1 = (b + 1) * kSortBlock < n ? (b + 1) * kSortBlock : n;
      for (Index i = b * kSortBlock; i < i1; ++i) {
        const Index k = src_k ? src_k[i] : static_cast<Index>(key[i]);
        ++hist[((k >> shift) & (kRadix - 1)) * nb + b];
      }
    });
    exclusive_scan(hist, nh, hist, scan);
    parallel_for(nb, [=](Index b) {
      const Index i1 = (b + 1) * kSortBlock < n ? (b + 1) * kSortBlock : n;
      for (Index i = b * kSortBlock; i < i1; ++i) {
        const Index k = src_k ? src_k[i] : static_cast<Index>(key[i]);
        const Index at = hist[((k >> shift) & (kRadix - 1)) * nb + b]++;
        dst_k[at] = k;
        dst_i[at] = src_i ? src_i[i] : i;
      }
    });
    skey = dst_k;
  }
  // start[c]: the first position with a key >= c. Position q (q = n: past the end) writes the
  // keys (key[q-1], key[q]], so every c in [0, nkey] is written once.
  parallel_for(n + 1, [=](Index q) {
    const Index lo = q > 0 ? skey[q - 1] + 1 : 0;
    const Index hi = q < n ? skey[q] : nkey;
    for (Index c = lo; c <= hi; ++c) start[c] = q;
  });
}

void neighbor_count(const ParticleView& p, const Box& box, const BinGrid& g,
                    const Index* cell_start, double skin, Index* count)
{
  const Index n = p.n;
  parallel_for(n, [=](Index i) { count[i] = candidates(p, box, g, cell_start, skin, i, nullptr); });
}

void neighbor_fill(const ParticleView& p, const Box& box, const BinGrid& g, const Index* cell_start,
                   double skin, const Index* offset, Index* j_out)
{
  const Index n = p.n;
  parallel_for(n, [=](Index i) { candidates(p, box, g, cell_start, skin, i, j_out + offset[i]); });
}

namespace {
// a[k * per + s] = a[order[k] * per + s] for k < n, s < per, through scratch (n * per entries).
template <class T>
void permute_through(T* a, const Index* order, Index n, int per, T* scratch)
{
  parallel_for(n, [=](Index k) {
    const Index from = order[k] * per;
    for (int s = 0; s < per; ++s) scratch[k * per + s] = a[from + s];
  });
  parallel_for(n, [=](Index k) {
    for (int s = 0; s < per; ++s) a[k * per + s] = scratch[k * per + s];
  });
}
}  // namespace

void permute_in_place(double* a, const Index* order, Index n, int per, double* scratch)
{
  permute_through(a, order, n, per, scratch);
}
void permute_in_place(Id* a, const Index* order, Index n, int per, Id* scratch)
{
  permute_through(a, order, n, per, scratch);
}
void permute_in_place(int* a, const Index* order, Index n, int per, int* scratch)
{
  permute_through(a, order, n, per, scratch);
}

void copy_values(const double* src, Index n, double* dst)
{
  parallel_for(n, [=](Index i) { dst[i] = src[i]; });
}

void fill_values(double* dst, Index n, double value)
{
  parallel_for(n, [=](Index i) { dst[i] = value; });
}

}  // namespace cakeflow::kernels
