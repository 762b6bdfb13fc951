// Broad phase for particles: a hashed uniform grid with multi-cell insertion.
//
// Polydisperse material (60-700 mm, a size ratio above 10) defeats a grid
// whose cell fits the largest particle: hundreds of small particles would
// share a cell. Here the cell is sized for the typical particle and every
// particle is entered in all the cells its bounding box touches. A pair is
// tested only in the cell that holds the lower corner of the intersection
// of the two boxes, so each pair is found once. Work is split into a fixed
// number of chunks independent of the thread count, and the output is sorted,
// so results do not depend on the number of threads.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "berm_sim/core/math.h"

namespace berm_sim {

class ParticleGrid {
 public:
  /// x, r: (n) centres and radii; a particle's box is inflated by margin/2 so
  /// that pairs closer than `margin` are found. cell_size <= 0: automatic
  /// (twice the mean radius plus the margin).
  void build(const std::vector<Vec3>& x, const std::vector<double>& r, double margin,
             double cell_size, int threads);

  /// Pairs (i < j) with |x_i - x_j| < r_i + r_j + margin, sorted by (i, j).
  void findPairs(const std::vector<Vec3>& x, const std::vector<double>& r, double margin,
                 std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs, int threads);

  /// Particles whose (inflated) boxes of the last build() overlap `box`,
  /// sorted and unique. Uses scratch space of the grid: one query at a time.
  void query(const Aabb& box, std::vector<std::uint32_t>& out) const;

  double cellSize() const { return cell_; }
  std::size_t entries() const { return entry_particle_.size(); }
  /// Heap bytes held (memory_use.h).
  std::size_t heapBytes() const;

 private:
  std::uint32_t bucketOf(std::int64_t ix, std::int64_t iy, std::int64_t iz) const;
  void cellRange(const Vec3& lo, const Vec3& hi, std::int64_t c0[3], std::int64_t c1[3]) const;

  double cell_ = 1.0;
  std::uint32_t mask_ = 0;
  std::vector<std::uint32_t> bucket_begin_;    // (nbuckets + 1)
  std::vector<std::uint32_t> entry_particle_;  // (entries) sorted by bucket, then particle
  std::vector<Vec3> lo_, hi_;                  // (n) inflated boxes
  mutable std::vector<std::uint32_t> stamp_;   // (n) query(): the last query that listed the particle
  mutable std::uint32_t stamp_id_ = 0;
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> chunk_pairs_;
  std::vector<std::uint32_t> pair_start_;  // (n + 1) scratch of findPairs: where each particle's pairs start
};

}  // namespace berm_sim
