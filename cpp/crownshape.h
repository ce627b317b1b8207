// The C++ side of the CGAL bridge (`src/triangulation/cgal.rs`).
//
// This header hides CGAL: it names only cxx's types and the shared struct, so the cxx-generated shim
// compiles in a second and only `crownshape.cpp` pays CGAL's compile time. Every function builds its
// CGAL triangulation as a local, copies the result into Rust-owned vectors and frees it before
// returning; failures are thrown as `std::exception`s, which cxx hands to Rust as `Err`.
#pragma once

#include <cstdint>

#include "rust/cxx.h"

namespace crownshape {

// Defined by the cxx-generated header below; declared first so that this header also works when the
// generated header is the one included first (it includes this one at its top).
struct CgalTriangulation;

// The 3D Delaunay triangulation of the n points `xyz` (interleaved x, y, z; 3n values).
// See `CgalTriangulation` in cgal.rs for the layout of the result.
CgalTriangulation triangulate(rust::Slice<const double> xyz);

// The REGULAR facets of CGAL's own alpha shape (REGULARIZED mode) at squared alpha `sq_alpha`, as
// triples of input indices (first occurrence of each point), ascending within, triples sorted,
// flattened: 3 values per facet. A test and benchmark oracle.
rust::Vec<std::uint32_t> alpha_shape_regular_facets(rust::Slice<const double> xyz, double sq_alpha);

// The squared alpha of `Alpha_shape_3::find_optimal_alpha(1)`: the smallest alpha at which the
// alpha solid is one component and contains every point. A benchmark reference.
double alpha_shape_optimal(rust::Slice<const double> xyz);

}  // namespace crownshape

#include "crownshape/src/triangulation/cgal.rs.h"
