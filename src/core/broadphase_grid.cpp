#include "berm_sim/core/broadphase_grid.h"
#include "berm_sim/core/memory_use.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace berm_sim {
namespace {
constexpr int kChunks = 64;  // fixed work split: results independent of threads

/// The counting sorts' offsets serve as their own fill cursors: offsets[k]
/// starts at k's start and counts up to k's end, which is k + 1's start.
/// After the fill this moves them up a slot, so offsets[k] is k's start again.
void startsFromEnds(std::vector<std::uint32_t>& offsets) {
  std::copy_backward(offsets.begin(), offsets.end() - 1, offsets.end());
  offsets[0] = 0;
}
}

std::uint32_t ParticleGrid::bucketOf(std::int64_t ix, std::int64_t iy, std::int64_t iz) const {
  const std::uint64_t h = static_cast<std::uint64_t>(ix) * 73856093ull ^
                          static_cast<std::uint64_t>(iy) * 19349663ull ^
                          static_cast<std::uint64_t>(iz) * 83492791ull;
  return static_cast<std::uint32_t>((h ^ (h >> 29)) & mask_);
}

void ParticleGrid::cellRange(const Vec3& lo, const Vec3& hi, std::int64_t c0[3],
                             std::int64_t c1[3]) const {
  for (int k = 0; k < 3; ++k) {
    c0[k] = static_cast<std::int64_t>(std::floor(lo[k] / cell_));
    c1[k] = static_cast<std::int64_t>(std::floor(hi[k] / cell_));
  }
}

void ParticleGrid::build(const std::vector<Vec3>& x, const std::vector<double>& r, double margin,
                         double cell_size, int threads) {
  const std::size_t n = x.size();
  lo_.resize(n);
  hi_.resize(n);
  double rsum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double e = r[i] + 0.5 * margin;
    lo_[i] = x[i].array() - e;
    hi_[i] = x[i].array() + e;
    rsum += r[i];
  }
  cell_ = cell_size > 0.0 ? cell_size : (n ? 2.0 * rsum / n + margin : 1.0);

  // Count entries per particle to size the table.
  std::size_t total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t c0[3], c1[3];
    cellRange(lo_[i], hi_[i], c0, c1);
    total += (c1[0] - c0[0] + 1) * (c1[1] - c0[1] + 1) * (c1[2] - c0[2] + 1);
  }
  // About one bucket per entry (at least as many): a full table of
  // 4-byte offsets costs 4 bytes an entry, and the pair test's extra work
  // from the colliding cells stays small (issue #10's memory: twice as many
  // buckets, plus a copy of the offsets, took about 140 bytes a particle in
  // a berm of 60-700 mm rock, with about 8 entries a particle). Which
  // buckets collide changes no result: pairs are sorted, queries tested.
  std::uint32_t nb = 1024;
  while (nb < total) nb <<= 1;
  mask_ = nb - 1;

  // Counting sort of (bucket, particle) entries; particles enter in index
  // order, so each bucket lists its particles ascending; the offsets are
  // the fill cursors (startsFromEnds).
  bucket_begin_.assign(nb + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t c0[3], c1[3];
    cellRange(lo_[i], hi_[i], c0, c1);
    for (auto ix = c0[0]; ix <= c1[0]; ++ix)
      for (auto iy = c0[1]; iy <= c1[1]; ++iy)
        for (auto iz = c0[2]; iz <= c1[2]; ++iz) ++bucket_begin_[bucketOf(ix, iy, iz) + 1];
  }
  std::partial_sum(bucket_begin_.begin(), bucket_begin_.end(), bucket_begin_.begin());
  entry_particle_.resize(total);
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t c0[3], c1[3];
    cellRange(lo_[i], hi_[i], c0, c1);
    for (auto ix = c0[0]; ix <= c1[0]; ++ix)
      for (auto iy = c0[1]; iy <= c1[1]; ++iy)
        for (auto iz = c0[2]; iz <= c1[2]; ++iz)
          entry_particle_[bucket_begin_[bucketOf(ix, iy, iz)]++] = static_cast<std::uint32_t>(i);
  }
  startsFromEnds(bucket_begin_);
  (void)threads;
}

void ParticleGrid::findPairs(const std::vector<Vec3>& x, const std::vector<double>& r,
                             double margin,
                             std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs,
                             int threads) {
  const std::uint32_t nb = mask_ + 1;
  chunk_pairs_.resize(kChunks);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int chunk = 0; chunk < kChunks; ++chunk) {
    auto& out = chunk_pairs_[chunk];
    out.clear();
    const std::uint32_t b0 = static_cast<std::uint32_t>(std::uint64_t(nb) * chunk / kChunks);
    const std::uint32_t b1 = static_cast<std::uint32_t>(std::uint64_t(nb) * (chunk + 1) / kChunks);
    for (std::uint32_t bucket = b0; bucket < b1; ++bucket) {
      const std::uint32_t e0 = bucket_begin_[bucket], e1 = bucket_begin_[bucket + 1];
      for (std::uint32_t p = e0; p < e1; ++p) {
        const std::uint32_t i = entry_particle_[p];
        if (p > e0 && entry_particle_[p - 1] == i) continue;  // same particle, colliding cells
        for (std::uint32_t q = p + 1; q < e1; ++q) {
          const std::uint32_t j = entry_particle_[q];
          if (j == entry_particle_[q - 1]) continue;
          const double reach = r[i] + r[j] + margin;
          if ((x[i] - x[j]).squaredNorm() >= reach * reach) continue;
          // Owner cell: lower corner of the boxes' intersection.
          const Vec3 corner = lo_[i].cwiseMax(lo_[j]);
          const std::uint32_t owner =
              bucketOf(static_cast<std::int64_t>(std::floor(corner.x() / cell_)),
                       static_cast<std::int64_t>(std::floor(corner.y() / cell_)),
                       static_cast<std::int64_t>(std::floor(corner.z() / cell_)));
          if (owner != bucket) continue;
          out.emplace_back(i, j);
        }
      }
    }
  }
  // Concatenate in chunk order, then counting-sort by i and sort each i's
  // short list by j.
  std::size_t total = 0;
  for (auto& c : chunk_pairs_) total += c.size();
  const std::size_t n = x.size();
  pair_start_.assign(n + 1, 0);
  for (auto& c : chunk_pairs_)
    for (auto& pr : c) ++pair_start_[pr.first + 1];
  std::partial_sum(pair_start_.begin(), pair_start_.end(), pair_start_.begin());
  pairs.resize(total);
  for (auto& c : chunk_pairs_)
    for (auto& pr : c) pairs[pair_start_[pr.first]++] = pr;
  startsFromEnds(pair_start_);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
    std::sort(pairs.begin() + pair_start_[i], pairs.begin() + pair_start_[i + 1]);
  }
}

void ParticleGrid::query(const Aabb& box, std::vector<std::uint32_t>& out) const {
  out.clear();
  const std::size_t n = lo_.size();
  auto overlaps = [&](std::uint32_t i) {
    return (lo_[i].array() <= box.hi.array()).all() && (hi_[i].array() >= box.lo.array()).all();
  };
  std::int64_t c0[3], c1[3];
  cellRange(box.lo, box.hi, c0, c1);
  const std::int64_t cells = (c1[0] - c0[0] + 1) * (c1[1] - c0[1] + 1) * (c1[2] - c0[2] + 1);
  if (cells > static_cast<std::int64_t>(n / 4)) {
    // A box of many cells (a truck body over a small berm): testing every
    // particle's box is cheaper than walking the cells, and gives the index
    // order directly. (This also covers a box of more cells than the table
    // has buckets: the table has at least as many buckets as entries.)
    for (std::uint32_t i = 0; i < n; ++i)
      if (overlaps(i)) out.push_back(i);
    return;
  }
  // Each particle once (a particle spans several cells): a stamp per
  // particle instead of sorting every entry, then the (shorter) list of
  // distinct particles whose boxes overlap, sorted into index order.
  if (stamp_.size() != n || ++stamp_id_ == 0) {
    stamp_.assign(n, 0);
    stamp_id_ = 1;
  }
  for (auto ix = c0[0]; ix <= c1[0]; ++ix)
    for (auto iy = c0[1]; iy <= c1[1]; ++iy)
      for (auto iz = c0[2]; iz <= c1[2]; ++iz) {
        const std::uint32_t b = bucketOf(ix, iy, iz);
        for (std::uint32_t p = bucket_begin_[b]; p < bucket_begin_[b + 1]; ++p) {
          const std::uint32_t i = entry_particle_[p];
          if (stamp_[i] == stamp_id_) continue;
          stamp_[i] = stamp_id_;
          if (overlaps(i)) out.push_back(i);
        }
      }
  std::sort(out.begin(), out.end());
}

std::size_t ParticleGrid::heapBytes() const {
  std::size_t b = berm_sim::heapBytes(bucket_begin_) + berm_sim::heapBytes(entry_particle_) +
                  berm_sim::heapBytes(lo_) + berm_sim::heapBytes(hi_) + berm_sim::heapBytes(stamp_) +
                  berm_sim::heapBytes(chunk_pairs_) + berm_sim::heapBytes(pair_start_);
  for (const auto& c : chunk_pairs_) b += berm_sim::heapBytes(c);
  return b;
}

}  // namespace berm_sim
