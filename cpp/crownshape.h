// The C++ side of the CGAL bridge (`src/triangulation/cgal.rs`).
//
// This header hides CGAL: it names only cxx's types and the shared structs, so the cxx-generated
// shim compiles in a second and only `crownshape.cpp` pays CGAL's compile time. Every function builds
// its CGAL triangulation as a local, copies the result into Rust-owned vectors and frees it before
// returning; failures are thrown as `std::exception`s, which cxx hands to Rust as `Err`.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "rust/cxx.h"

namespace crownshape {

// Defined by the cxx-generated header below; declared first so that this header also works when the
// generated header is the one included first (it includes this one at its top).
struct AlphaShapeBench;
struct AlphaShapeSolid;

// A triangulation taken out of CGAL (which is freed by then) in canonical form, waiting for
// `export_into` to write it into arrays the Rust side allocated. Plain vectors: no CGAL type here.
class TriangulationExport {
 public:
  std::int32_t dimension() const { return dimension_; }
  std::size_t num_vertices() const { return point_of_vertex.size(); }
  std::size_t num_cells() const { return num_cells_; }

  std::int32_t dimension_ = 0;
  std::size_t num_cells_ = 0;
  std::uint32_t threads = 1;  // for export_into's parallel loops
  std::vector<std::uint32_t> vertex_of_point, point_of_vertex;
  // In CGAL's cell order: each cell's vertices in canonical order, and its neighbours (CGAL ids)
  // permuted with them.
  std::vector<std::array<std::uint32_t, 4>> cells, neighbors;
  // The counting sort on each cell's first vertex, counted: bucket v starts at start[v]; the
  // cells of slice p (`slice(p)`) go to next[p][v] on in bucket v.
  std::size_t chunk = 0;
  std::vector<std::uint32_t> start;
  std::vector<std::vector<std::uint32_t>> next;

  // The CGAL ids [begin, end) of slice p.
  std::pair<std::size_t, std::size_t> slice(std::size_t p) const {
    return {std::min(num_cells_, p * chunk), std::min(num_cells_, (p + 1) * chunk)};
  }
};

// The 3D Delaunay triangulation of the n points `xyz` (interleaved x, y, z; 3n values), built by
// CGAL's sequential triangulation when `insert_threads` <= 1 and by its parallel one (TBB) with
// `insert_threads` threads otherwise; the export (reading the cells out, sorting them) runs on
// `export_threads` threads. The export is canonical, the same for any thread counts; see
// `export` in cgal.rs for the layout.
std::unique_ptr<TriangulationExport> triangulate(rust::Slice<const double> xyz,
                                                 std::uint32_t insert_threads,
                                                 std::uint32_t export_threads);

// Writes `t` into the given arrays (sized by the Rust side from `t`'s counts; 4 ids per cell) and
// frees `t`'s vectors. The squared radii are not computed here: the Rust side computes them from
// these arrays (`radius::squared_circumradii`), for both backends alike.
void export_into(TriangulationExport& t, rust::Slice<std::uint32_t> vertex_of_point,
                 rust::Slice<std::uint32_t> point_of_vertex, rust::Slice<std::uint32_t> cells,
                 rust::Slice<std::uint32_t> neighbors);

// The REGULAR facets of CGAL's own alpha shape (REGULARIZED mode) at squared alpha `sq_alpha`, as
// triples of input indices (first occurrence of each point), ascending within, triples sorted,
// flattened: 3 values per facet. A test and benchmark oracle.
rust::Vec<std::uint32_t> alpha_shape_regular_facets(rust::Slice<const double> xyz, double sq_alpha);

// The same facets from CGAL's Fixed_alpha_shape_3, which classifies for the one alpha by exact
// predicates: far faster on big clouds, and a second, independent oracle.
rust::Vec<std::uint32_t> fixed_alpha_shape_regular_facets(rust::Slice<const double> xyz,
                                                           double sq_alpha);

// Seconds of CGAL's Delaunay_triangulation_3 build from the points as a plain range (CGAL merges
// duplicates), sequential for `threads` <= 1, parallel otherwise; copying in and out is not timed.
double bench_delaunay(rust::Slice<const double> xyz, std::uint32_t threads);

// CGAL's Alpha_shape_3 (REGULARIZED) over the sequential triangulation of the points and its
// find_optimal_alpha(1), each stage timed; also the reference for the optimal alpha.
AlphaShapeBench bench_alpha_shape(rust::Slice<const double> xyz);

// CGAL's own classification at find_optimal_alpha(1) (Alpha_shape_3, REGULARIZED, exact
// comparisons): the squared alpha, the number of INTERIOR cells and the sum of their volumes. A test
// oracle for the local method's volume.
AlphaShapeSolid alpha_shape_optimal_solid(rust::Slice<const double> xyz);

}  // namespace crownshape

#include "crownshape/src/triangulation/cgal.rs.h"
