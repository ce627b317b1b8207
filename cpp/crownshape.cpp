// The CGAL backend: the only translation unit that includes CGAL (each one costs 25-50 s to compile).
//
// Kernel: Exact_predicates_inexact_constructions_kernel (exact predicates, double constructions).
// Points go in as ONE range of (point, input index) pairs, so CGAL spatially sorts them and keeps the
// input index in the vertex info. CGAL would merge duplicate points silently, losing their indices;
// instead duplicates are found first (`first_occurrences`, one sort) and only the first occurrence of
// each distinct point is inserted, so every vertex's info is the smallest input index on it and every
// duplicate maps to its first occurrence's vertex. The triangulation is the same: CGAL's symbolic
// perturbation makes it a function of the point set, not of the insertion order or multiplicity.
//
// With more than one thread the points go into CGAL's parallel triangulation (TBB, a Parallel_tag
// data structure and a Spatial_lock_grid_3 over the bounding box; without the lock grid CGAL would
// insert sequentially, silently). Its cells and vertices come out in an order that depends on the
// thread schedule, so the export is canonical (`export_canonical`): the same triangulation gives the
// same arrays, bit for bit, for any thread count.

#include "crownshape/cpp/crownshape.h"

#include <CGAL/Alpha_shape_3.h>
#include <CGAL/Alpha_shape_cell_base_3.h>
#include <CGAL/Alpha_shape_vertex_base_3.h>
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Delaunay_triangulation_cell_base_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Fixed_alpha_shape_3.h>
#include <CGAL/Fixed_alpha_shape_cell_base_3.h>
#include <CGAL/Fixed_alpha_shape_vertex_base_3.h>
#include <CGAL/Spatial_lock_grid_3.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_data_structure_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace crownshape {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Index = std::uint32_t;
// Rust's `NO_CELL` (u32::MAX): the neighbour across a hull facet; also "not yet assigned" below.
constexpr Index kNone = std::numeric_limits<Index>::max();

// For `triangulate`: the vertex info first holds the input index (set by the range insertion), then
// the vertex id. Cells carry nothing extra: their ids come from where they lie (`CellRuns`).
using Vb = CGAL::Triangulation_vertex_base_with_info_3<Index, K>;
using Cb = CGAL::Delaunay_triangulation_cell_base_3<K>;
using Delaunay = CGAL::Delaunay_triangulation_3<K, CGAL::Triangulation_data_structure_3<Vb, Cb>>;

// The same over TBB: a concurrent data structure and a grid of locks over the bounding box.
using LockGrid = CGAL::Spatial_lock_grid_3<CGAL::Tag_priority_blocking>;
using ParallelDelaunay =
    CGAL::Delaunay_triangulation_3<K, CGAL::Triangulation_data_structure_3<Vb, Cb, CGAL::Parallel_tag>,
                                   CGAL::Default, LockGrid>;
// Lock cells per axis of the bounding box, CGAL's own default (Mesh_3 and its examples).
constexpr int kLockGridCellsPerAxis = 50;

// For the alpha-shape oracle: the alpha-shape bases layered over the same info vertex base.
using AlphaVb = CGAL::Alpha_shape_vertex_base_3<K, Vb>;
using AlphaCb = CGAL::Alpha_shape_cell_base_3<K>;
using AlphaDelaunay =
    CGAL::Delaunay_triangulation_3<K, CGAL::Triangulation_data_structure_3<AlphaVb, AlphaCb>>;
using AlphaShape = CGAL::Alpha_shape_3<AlphaDelaunay>;
// The oracle compares alpha values exactly (lazy exact numbers), so its classification is the
// true one, independent of the order in which a cell's radius would be computed in doubles.
using ExactAlphaVb = CGAL::Alpha_shape_vertex_base_3<K, Vb, CGAL::Tag_true>;
using ExactAlphaCb =
    CGAL::Alpha_shape_cell_base_3<K, CGAL::Delaunay_triangulation_cell_base_3<K>, CGAL::Tag_true>;
using ExactAlphaDelaunay = CGAL::Delaunay_triangulation_3<
    K, CGAL::Triangulation_data_structure_3<ExactAlphaVb, ExactAlphaCb>>;
using ExactAlphaShape = CGAL::Alpha_shape_3<ExactAlphaDelaunay, CGAL::Tag_true>;
// The second oracle, for one alpha only: CGAL's Fixed_alpha_shape_3 classifies each simplex with the
// kernel's exact predicate (is its squared radius <= alpha?) and builds no spectrum of radii. On the
// 1.5M-point forest plot the exact Alpha_shape_3 above took 497 s on this machine; the test file that
// checks it went from 696 s to 129 s with this one instead.
using FixedAlphaVb = CGAL::Fixed_alpha_shape_vertex_base_3<K, Vb>;
using FixedAlphaCb = CGAL::Fixed_alpha_shape_cell_base_3<K>;
using FixedAlphaDelaunay =
    CGAL::Delaunay_triangulation_3<K, CGAL::Triangulation_data_structure_3<FixedAlphaVb, FixedAlphaCb>>;
using FixedAlphaShape = CGAL::Fixed_alpha_shape_3<FixedAlphaDelaunay>;

using IndexedPoints = std::vector<std::pair<Point, Index>>;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Frees a vector's memory now (clear() keeps the capacity).
template <class T>
void release(std::vector<T>& v) {
  std::vector<T>().swap(v);
}

// Checks the interleaved coordinates and pairs every point with its input index.
IndexedPoints read_points(rust::Slice<const double> xyz) {
  if (xyz.size() % 3 != 0) {
    throw std::runtime_error("the coordinate array has " + std::to_string(xyz.size()) +
                             " values, not a multiple of 3");
  }
  const std::size_t n = xyz.size() / 3;
  // Indices are u32 and u32::MAX is reserved as a sentinel.
  if (n >= static_cast<std::size_t>(kNone)) {
    throw std::runtime_error("too many points for 32-bit indices: " + std::to_string(n));
  }
  IndexedPoints points;
  points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
      throw std::runtime_error("point " + std::to_string(i) + " has a non-finite coordinate");
    }
    points.emplace_back(Point(x, y, z), static_cast<Index>(i));
  }
  return points;
}

// Runs `f` in a TBB arena of `threads` threads. The global_control lets TBB start that many workers
// even beyond the core count (its default); concurrent calls share the smallest active cap.
template <class F>
void run_with_threads(std::uint32_t threads, F&& f) {
  const tbb::global_control cap(tbb::global_control::max_allowed_parallelism, threads);
  tbb::task_arena arena(static_cast<int>(threads));
  arena.execute(std::forward<F>(f));
}

// The duplicates: first_of[i] is the smallest input index whose point equals point i (i itself for
// a first occurrence). Exact comparison of doubles, as CGAL's predicates compare them. Found by one
// lexicographic sort (of the coordinates themselves, not of indices into them, and in parallel with
// `threads` > 1), so duplicates cost no geometric search however far apart they are in the file.
// Ties are broken by index, so the order is total and the result the same for any thread count.
std::vector<Index> first_occurrences(const IndexedPoints& points, std::uint32_t threads = 1) {
  const std::size_t n = points.size();
  struct Keyed {
    double x, y, z;
    Index i;
  };
  std::vector<Keyed> keyed(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Point& p = points[i].first;
    keyed[i] = Keyed{p.x(), p.y(), p.z(), static_cast<Index>(i)};
  }
  const auto less = [](const Keyed& a, const Keyed& b) {
    return std::tie(a.x, a.y, a.z, a.i) < std::tie(b.x, b.y, b.z, b.i);
  };
  if (threads > 1) {
    run_with_threads(threads, [&] { tbb::parallel_sort(keyed.begin(), keyed.end(), less); });
  } else {
    std::sort(keyed.begin(), keyed.end(), less);
  }
  const auto same = [](const Keyed& a, const Keyed& b) {
    return a.x == b.x && a.y == b.y && a.z == b.z;
  };
  std::vector<Index> first_of(n);
  for (std::size_t k = 0; k < n; ++k) {
    // The first of a run of equal points is its first occurrence.
    first_of[keyed[k].i] =
        (k > 0 && same(keyed[k - 1], keyed[k])) ? first_of[keyed[k - 1].i] : keyed[k].i;
  }
  return first_of;
}

// Keeps the first occurrence of every distinct point, in input order, and frees the rest.
void keep_distinct(IndexedPoints& points, const std::vector<Index>& first_of) {
  std::size_t kept = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (first_of[i] == i) points[kept++] = points[i];
  }
  points.resize(kept);
  points.shrink_to_fit();
}

// Inserts `points` (distinct, see `keep_distinct`) as one range of (point, input index) pairs, so
// every vertex's info is the first input index on it and CGAL merges nothing.
template <class Dt>
void insert_all(Dt& dt, const IndexedPoints& points) {
  dt.insert(points.begin(), points.end());
  if (dt.number_of_vertices() != points.size()) {
    throw std::runtime_error("CGAL kept " + std::to_string(dt.number_of_vertices()) + " of " +
                             std::to_string(points.size()) + " distinct points");
  }
}

template <class Dt>
void insert_distinct(Dt& dt, IndexedPoints& points, const std::vector<Index>& first_of) {
  keep_distinct(points, first_of);
  insert_all(dt, points);
}

// The bounding box the parallel triangulation's lock grid covers.
template <class Range>
CGAL::Bbox_3 bounding_box(const Range& points) {
  CGAL::Bbox_3 box;
  for (const auto& p : points) box += p.first.bbox();
  return box;
}

// An even permutation of a cell's vertices (and, with them, its neighbours) that puts the smallest
// vertex id first and the smallest of the other three second. Even, so the cell stays positively
// oriented; unique, because the last two places are then fixed by the parity.
void canonical_order(std::array<Index, 4>& v, std::array<Index, 4>& nb) {
  // Double transpositions taking position m to the front.
  static constexpr int kToFront[4][4] = {{0, 1, 2, 3}, {1, 0, 3, 2}, {2, 3, 0, 1}, {3, 2, 1, 0}};
  const auto apply = [&](const int* p) {
    const std::array<Index, 4> v0 = v, nb0 = nb;
    for (int k = 0; k < 4; ++k) {
      v[k] = v0[p[k]];
      nb[k] = nb0[p[k]];
    }
  };
  const int m = static_cast<int>(std::min_element(v.begin(), v.end()) - v.begin());
  if (m != 0) apply(kToFront[m]);
  // 3-cycles of the last three places taking place 2 or 3 to place 1.
  static constexpr int kRotate[2][4] = {{0, 2, 3, 1}, {0, 3, 1, 2}};
  const int m2 = static_cast<int>(std::min_element(v.begin() + 1, v.end()) - v.begin());
  if (m2 != 1) apply(kRotate[m2 - 2]);
}

// Runs body(begin, end) over [0, n): in parallel chunks inside a TBB arena when threads > 1.
template <class F>
void for_range(std::uint32_t threads, std::size_t n, const F& body) {
  if (threads <= 1) {
    body(std::size_t{0}, n);
    return;
  }
  run_with_threads(threads, [&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n),
                      [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
  });
}

// Where CGAL's cells lie, noted by one walk of its container: runs of cells at consecutive
// addresses (its blocks are arrays of cells; treegraph's 615,000 cells lie in under 800 runs),
// finite or infinite. A finite cell's id is its place in the walk, so the id of the cell at an
// address is its run's first id plus its offset in the run, found through a table of pages. So
// the read-out needs no array of cell handles (8 bytes a cell, at the memory peak, while CGAL's
// structure is alive) and the walk writes nothing into CGAL's cells. Built from the addresses the
// walk meets, it is exact however CGAL lays its cells out (more runs only make it slower).
template <class Cell>
class CellRuns {
 public:
  // The next cell of the walk.
  void add(const Cell* c, bool infinite) {
    const auto a = reinterpret_cast<std::uintptr_t>(c);
    if (!runs_.empty() && runs_.back().infinite == infinite &&
        a == runs_.back().begin + runs_.back().count * sizeof(Cell)) {
      ++runs_.back().count;
    } else {
      runs_.push_back(Run{a, infinite ? kNone : cells_, 0, infinite, c});
      ++runs_.back().count;
    }
    if (!infinite) ++cells_;
  }

  // After the walk: the runs sorted by address for `id_of`, the finite ones in id order for
  // `for_each`.
  void finish() {
    for (const Run& r : runs_) {
      if (!r.infinite) finite_.push_back(r);
    }
    std::sort(runs_.begin(), runs_.end(),
              [](const Run& x, const Run& y) { return x.begin < y.begin; });
    if (runs_.empty()) return;
    // A table over the span of the runs: the first run ending after each page's start. The
    // pages are about a cell's size, so a lookup scans one or two runs (CGAL's free slots cut a
    // small triangulation's blocks into many: 144 runs for 793 cells, on average over the
    // lidR plot's trees, so pages of 4 KiB held about ten); from a million cells on, 4 KiB, so
    // the table stays small beside the cells. Larger if the span is much larger than the cells.
    page_bits_ = cells_ < (1u << 20) ? kSmallPageBits : kLargePageBits;
    base_ = runs_.front().begin;
    const std::uintptr_t span = end_of(runs_.back()) - base_;
    while ((span >> page_bits_) > 2 * static_cast<std::size_t>(cells_) + 1024) ++page_bits_;
    page_run_.resize((span >> page_bits_) + 1);
    std::size_t r = 0;
    for (std::size_t p = 0; p < page_run_.size(); ++p) {
      const std::uintptr_t a = base_ + (static_cast<std::uintptr_t>(p) << page_bits_);
      while (r + 1 < runs_.size() && end_of(runs_[r]) <= a) ++r;
      page_run_[p] = static_cast<Index>(r);
    }
  }

  std::size_t cells() const { return cells_; }

  // The id of the cell at `c` (kNone for an infinite one); every cell of the walk has one.
  Index id_of(const Cell* c) const {
    const auto a = reinterpret_cast<std::uintptr_t>(c);
    if (a >= base_ && ((a - base_) >> page_bits_) < page_run_.size()) {
      std::size_t r = page_run_[(a - base_) >> page_bits_];
      while (r < runs_.size() && end_of(runs_[r]) <= a) ++r;
      if (r < runs_.size() && a >= runs_[r].begin) return id_in(runs_[r], a);
    }
    throw std::runtime_error("a neighbour that CGAL's walk did not meet");
  }

  // f(cell, id) for the finite cells with ids in [begin, end), in id order.
  template <class F>
  void for_each(std::size_t begin, std::size_t end, const F& f) const {
    if (begin >= end) return;
    auto r = std::upper_bound(finite_.begin(), finite_.end(), begin,
                              [](std::size_t id, const Run& run) { return id < run.first; });
    for (--r; begin < end; ++r) {
      const std::size_t last = std::min<std::size_t>(end, r->first + r->count);
      for (; begin < last; ++begin) f(r->start + (begin - r->first), begin);
    }
  }

 private:
  struct Run {
    std::uintptr_t begin;  // the first cell's address
    Index first;           // its id (kNone for infinite cells)
    std::size_t count;
    bool infinite;
    const Cell* start;
  };
  static std::uintptr_t end_of(const Run& r) { return r.begin + r.count * sizeof(Cell); }
  static Index id_in(const Run& r, std::uintptr_t a) {
    return r.infinite ? kNone : r.first + static_cast<Index>((a - r.begin) / sizeof(Cell));
  }

  std::vector<Run> runs_, finite_;
  Index cells_ = 0;
  std::uintptr_t base_ = 0;
  static constexpr int kSmallPageBits = 6, kLargePageBits = 12;
  int page_bits_ = kLargePageBits;
  std::vector<Index> page_run_;
};

// Takes `dt` (whose vertex infos are input indices) into `out` in canonical form and destroys it:
// - vertex ids ascend with the first input index on the vertex (`point_of_vertex` is sorted);
// - each cell's vertices are in `canonical_order`, its neighbours permuted with them;
// - the cells are to be sorted by that vertex tuple (a counting sort, prepared here).
// None of this depends on the order in which CGAL created or iterates its cells. `export_into`
// then sorts the cells into the Rust side's array and writes the rest in that order, renumbering
// the neighbours. (The radii are computed on the Rust side, from the exported arrays.)
template <class Dt>
void extract_canonical(std::unique_ptr<Dt> dt, std::vector<Index> first_of, std::uint32_t threads,
                       TriangulationExport& out) {
  const std::size_t n = first_of.size();
  out.threads = threads;
  out.dimension_ = dt->dimension();
  const int dimension = out.dimension_;
  // Lower-dimensional input has no finite cells; the Rust side turns this into an error.
  const std::size_t nc = dimension < 3 ? 0 : dt->number_of_finite_cells();
  if (nc >= static_cast<std::size_t>(kNone)) {
    throw std::runtime_error("too many cells for 32-bit ids: " + std::to_string(nc));
  }

  // Vertices: the k-th first occurrence in input order is vertex k; the vertex infos become ids.
  const auto number_vertices = [&] {
    out.vertex_of_point.reserve(n);
    out.point_of_vertex.reserve(dt->number_of_vertices());
    for (std::size_t i = 0; i < n; ++i) {
      if (first_of[i] == i) {
        out.vertex_of_point.push_back(static_cast<Index>(out.point_of_vertex.size()));
        out.point_of_vertex.push_back(static_cast<Index>(i));
      } else {
        out.vertex_of_point.push_back(out.vertex_of_point[first_of[i]]);  // first_of[i] < i
      }
    }
    release(first_of);
    if (dimension < 3 || out.point_of_vertex.size() != dt->number_of_vertices()) return;
    for (auto v : dt->finite_vertex_handles()) v->info() = out.vertex_of_point[v->info()];
  };
  // Cells: numbered in CGAL's order by one read-only walk that notes where they lie.
  CellRuns<typename Dt::Cell> runs;
  const auto number_cells = [&] {
    for (auto c : dt->all_cell_handles()) runs.add(&*c, dt->is_infinite(c));
    runs.finish();
  };
  // The two passes touch different records; the cell pass is the long one.
  if (threads > 1 && dimension == 3) {
    run_with_threads(threads, [&] { tbb::parallel_invoke(number_vertices, number_cells); });
  } else {
    number_vertices();
    if (dimension == 3) number_cells();
  }
  if (out.point_of_vertex.size() != dt->number_of_vertices()) {
    throw std::runtime_error("CGAL has " + std::to_string(dt->number_of_vertices()) +
                             " vertices for " + std::to_string(out.point_of_vertex.size()) +
                             " distinct points");
  }
  if (dimension < 3) return;
  if (runs.cells() != nc) {
    throw std::runtime_error("CGAL's walk met " + std::to_string(runs.cells()) + " of " +
                             std::to_string(nc) + " finite cells");
  }
  const std::size_t nv = out.point_of_vertex.size();

  // Canonical vertex order of every cell, by CGAL's cell id; neighbours still in CGAL's ids. Each
  // piece of ids reads its cells in memory order.
  out.num_cells_ = nc;
  out.cells.resize(nc);
  out.neighbors.resize(nc);
  for_range(threads, nc, [&](std::size_t begin, std::size_t end) {
    runs.for_each(begin, end, [&](const typename Dt::Cell* c, std::size_t id) {
      std::array<Index, 4> v, nb;
      for (int i = 0; i < 4; ++i) {
        v[i] = c->vertex(i)->info();
        nb[i] = runs.id_of(&*c->neighbor(i));  // kNone for an infinite cell
      }
      canonical_order(v, nb);
      out.cells[id] = v;
      out.neighbors[id] = nb;
    });
  });
  dt.reset();  // the largest structure by far: free it before the output arrays grow

  // The canonical order is a sort by vertex tuple: a counting sort on the smallest vertex over
  // `parts` slices of the cells at once (the counts here; `export_into` scatters the cells into
  // the Rust side's array and sorts each bucket, six or seven cells on average, on the rest).
  const std::size_t parts = std::min<std::size_t>(std::max<std::uint32_t>(threads, 1), 8);
  out.chunk = (nc + parts - 1) / parts;
  out.next.assign(parts, std::vector<Index>(nv, 0));
  for_range(threads, parts, [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      const auto [lo, hi] = out.slice(p);
      for (std::size_t c = lo; c < hi; ++c) ++out.next[p][out.cells[c][0]];
    }
  });
  // Each slice's counts become the places its cells take in each bucket.
  out.start.resize(nv + 1);
  Index place = 0;
  for (std::size_t v = 0; v < nv; ++v) {
    out.start[v] = place;
    for (auto& counts : out.next) {
      const Index size = counts[v];
      counts[v] = place;
      place += size;
    }
  }
  out.start[nv] = place;
}

void require_3d(int dimension, std::size_t vertices) {
  if (dimension < 3) {
    throw std::runtime_error("the alpha shape needs a 3D triangulation; the " +
                             std::to_string(vertices) + " distinct points span dimension " +
                             std::to_string(dimension));
  }
}

}  // namespace

std::unique_ptr<TriangulationExport> triangulate(rust::Slice<const double> xyz,
                                                 std::uint32_t insert_threads,
                                                 std::uint32_t export_threads) {
  auto out = std::make_unique<TriangulationExport>();
  IndexedPoints points = read_points(xyz);
  std::vector<Index> first_of =
      first_occurrences(points, std::max(insert_threads, export_threads));
  keep_distinct(points, first_of);

  if (insert_threads <= 1) {
    auto dt = std::make_unique<Delaunay>();
    insert_all(*dt, points);
    release(points);  // CGAL has its own copy; free ours before the cell arrays grow
    // Reading a finished triangulation from several threads is safe, and pays below the size
    // where the parallel insertion does.
    extract_canonical(std::move(dt), std::move(first_of), export_threads, *out);
    return out;
  }
  // The lock grid must outlive every use of the triangulation, its destruction included.
  LockGrid locks(bounding_box(points), kLockGridCellsPerAxis);
  auto dt = std::make_unique<ParallelDelaunay>(&locks);
  run_with_threads(insert_threads, [&] { insert_all(*dt, points); });
  release(points);
  extract_canonical(std::move(dt), std::move(first_of), export_threads, *out);
  return out;
}

void export_into(TriangulationExport& t, rust::Slice<std::uint32_t> vertex_of_point,
                 rust::Slice<std::uint32_t> point_of_vertex, rust::Slice<std::uint32_t> cells,
                 rust::Slice<std::uint32_t> neighbors) {
  const std::size_t nc = t.num_cells_;
  const std::size_t nv = t.point_of_vertex.size();
  if (vertex_of_point.size() != t.vertex_of_point.size() || point_of_vertex.size() != nv ||
      cells.size() != 4 * nc || neighbors.size() != 4 * nc) {
    throw std::runtime_error("export_into: the output arrays do not have the triangulation's sizes");
  }
  std::copy(t.vertex_of_point.begin(), t.vertex_of_point.end(), vertex_of_point.begin());
  release(t.vertex_of_point);

  // The counting sort's scatter, straight into the output: a record is the cell's other three
  // vertices and its CGAL id (the bucket is the first vertex).
  const auto sorted = reinterpret_cast<std::array<Index, 4>*>(cells.data());
  for_range(t.threads, t.next.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      const auto [lo, hi] = t.slice(p);
      for (std::size_t c = lo; c < hi; ++c) {
        const std::array<Index, 4>& v = t.cells[c];
        sorted[t.next[p][v[0]]++] = {v[1], v[2], v[3], static_cast<Index>(c)};
      }
    }
  });
  release(t.next);
  release(t.cells);
  // Each bucket sorted on adjacent memory; no two cells have the same vertices, so the CGAL id
  // never decides. order[k] is the CGAL id of cell k.
  std::vector<Index> order(nc);
  for_range(t.threads, nv, [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) {
      std::sort(sorted + t.start[v], sorted + t.start[v + 1],
                [](const std::array<Index, 4>& a, const std::array<Index, 4>& b) {
                  return std::tie(a[0], a[1], a[2]) < std::tie(b[0], b[1], b[2]);
                });
      for (std::size_t k = t.start[v]; k < t.start[v + 1]; ++k) {
        const std::array<Index, 4> r = sorted[k];
        order[k] = r[3];
        sorted[k] = {static_cast<Index>(v), r[0], r[1], r[2]};
      }
    }
  });
  release(t.start);

  // The new id of CGAL's cell c is its place in `order` (distinct places: written in parallel).
  std::vector<Index> new_id(nc);
  for_range(t.threads, nc, [&](std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k) new_id[order[k]] = static_cast<Index>(k);
  });
  // In canonical order: the neighbours renumbered.
  for_range(t.threads, nc, [&](std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k) {
      const std::array<Index, 4>& nb = t.neighbors[order[k]];
      for (int i = 0; i < 4; ++i) neighbors[4 * k + i] = nb[i] == kNone ? kNone : new_id[nb[i]];
    }
  });
  release(t.neighbors);
  std::copy(t.point_of_vertex.begin(), t.point_of_vertex.end(), point_of_vertex.begin());
  release(t.point_of_vertex);
}

// The REGULAR facets of an alpha shape as sorted triples of input indices, flattened.
template <class Shape>
rust::Vec<std::uint32_t> regular_facet_triples(const Shape& shape) {
  std::vector<typename Shape::Facet> facets;
  shape.get_alpha_shape_facets(std::back_inserter(facets), Shape::REGULAR);

  std::vector<std::array<Index, 3>> triples;
  triples.reserve(facets.size());
  for (const auto& [cell, i] : facets) {
    std::array<Index, 3> t{};
    for (int k = 0; k < 3; ++k) {
      const auto v = cell->vertex(Shape::vertex_triple_index(i, k));
      if (shape.is_infinite(v)) throw std::runtime_error("a regular facet has the infinite vertex");
      t[k] = v->info();  // the first input index on the vertex
    }
    std::sort(t.begin(), t.end());
    triples.push_back(t);
  }
  std::sort(triples.begin(), triples.end());

  rust::Vec<std::uint32_t> out;
  out.reserve(3 * triples.size());
  for (const auto& t : triples) {
    for (Index v : t) out.push_back(v);
  }
  return out;
}

// The points' Delaunay triangulation as a `Dt`, handed to a `Shape` at `sq_alpha` (the alpha shape
// takes the triangulation over: dt is left empty), and its REGULAR facets.
template <class Dt, class Shape, class... Mode>
rust::Vec<std::uint32_t> shape_regular_facets(rust::Slice<const double> xyz, double sq_alpha,
                                              Mode... mode) {
  IndexedPoints points = read_points(xyz);
  Dt dt;
  insert_distinct(dt, points, first_occurrences(points));
  require_3d(dt.dimension(), dt.number_of_vertices());
  const Shape shape(dt, sq_alpha, mode...);
  return regular_facet_triples(shape);
}

rust::Vec<std::uint32_t> alpha_shape_regular_facets(rust::Slice<const double> xyz,
                                                     double sq_alpha) {
  return shape_regular_facets<ExactAlphaDelaunay, ExactAlphaShape>(xyz, sq_alpha,
                                                                   ExactAlphaShape::REGULARIZED);
}

rust::Vec<std::uint32_t> fixed_alpha_shape_regular_facets(rust::Slice<const double> xyz,
                                                           double sq_alpha) {
  return shape_regular_facets<FixedAlphaDelaunay, FixedAlphaShape>(xyz, sq_alpha);
}

double bench_delaunay(rust::Slice<const double> xyz, std::uint32_t threads) {
  const IndexedPoints indexed = read_points(xyz);
  std::vector<Point> points;
  points.reserve(indexed.size());
  for (const auto& p : indexed) points.push_back(p.first);

  double seconds = 0;
  if (threads <= 1) {
    Delaunay dt;
    const auto start = Clock::now();
    dt.insert(points.begin(), points.end());
    seconds = seconds_since(start);
  } else {
    LockGrid locks(bounding_box(indexed), kLockGridCellsPerAxis);
    ParallelDelaunay dt(&locks);
    run_with_threads(threads, [&] {
      const auto start = Clock::now();
      dt.insert(points.begin(), points.end());
      seconds = seconds_since(start);
    });
  }
  return seconds;
}

AlphaShapeBench bench_alpha_shape(rust::Slice<const double> xyz) {
  IndexedPoints points = read_points(xyz);
  keep_distinct(points, first_occurrences(points));

  AlphaShapeBench bench{};
  auto start = Clock::now();
  AlphaDelaunay dt;
  insert_all(dt, points);
  bench.triangulation_s = seconds_since(start);
  require_3d(dt.dimension(), dt.number_of_vertices());

  // The alpha shape takes the triangulation over (dt is left empty).
  start = Clock::now();
  const AlphaShape shape(dt, 0, AlphaShape::REGULARIZED);
  bench.alpha_shape_s = seconds_since(start);

  start = Clock::now();
  const auto optimal = shape.find_optimal_alpha(1);
  bench.optimal_alpha_s = seconds_since(start);
  if (optimal == shape.alpha_end()) {
    throw std::runtime_error("CGAL found no alpha giving one solid component");
  }
  bench.optimal_sq_alpha = *optimal;
  bench.seconds = bench.triangulation_s + bench.alpha_shape_s + bench.optimal_alpha_s;
  return bench;
}

AlphaShapeSolid alpha_shape_optimal_solid(rust::Slice<const double> xyz) {
  IndexedPoints points = read_points(xyz);
  ExactAlphaDelaunay dt;
  insert_distinct(dt, points, first_occurrences(points));
  require_3d(dt.dimension(), dt.number_of_vertices());

  ExactAlphaShape shape(dt, 0, ExactAlphaShape::REGULARIZED);
  const auto optimal = shape.find_optimal_alpha(1);
  if (optimal == shape.alpha_end()) {
    throw std::runtime_error("CGAL found no alpha giving one solid component");
  }
  shape.set_alpha(*optimal);
  AlphaShapeSolid solid{};
  solid.sq_alpha = CGAL::to_double(*optimal);
  for (auto c = shape.finite_cells_begin(); c != shape.finite_cells_end(); ++c) {
    if (shape.classify(c) != ExactAlphaShape::INTERIOR) continue;
    solid.interior_cells += 1;
    solid.volume += std::abs(CGAL::volume(c->vertex(0)->point(), c->vertex(1)->point(),
                                          c->vertex(2)->point(), c->vertex(3)->point()));
  }
  return solid;
}

}  // namespace crownshape
