// The CGAL backend: the only translation unit that includes CGAL (each one costs 25-50 s to compile).
//
// Kernel: Exact_predicates_inexact_constructions_kernel (exact predicates, double constructions).
// Points go in as ONE range of (point, input index) pairs, so CGAL spatially sorts them and keeps the
// input index in the vertex info. CGAL would merge duplicate points silently, losing their indices;
// instead duplicates are found first (`first_occurrences`, one sort) and only the first occurrence of
// each distinct point is inserted, so every vertex's info is the smallest input index on it and every
// duplicate maps to its first occurrence's vertex. The triangulation is the same: CGAL's symbolic
// perturbation makes it a function of the point set, not of the insertion order or multiplicity.

#include "crownshape/cpp/crownshape.h"

#include <CGAL/Alpha_shape_3.h>
#include <CGAL/Alpha_shape_cell_base_3.h>
#include <CGAL/Alpha_shape_vertex_base_3.h>
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Delaunay_triangulation_cell_base_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_data_structure_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <limits>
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
// the vertex id; the cell info holds the cell id, so no hashing is needed to number neighbours.
using Vb = CGAL::Triangulation_vertex_base_with_info_3<Index, K>;
using Cb = CGAL::Triangulation_cell_base_with_info_3<Index, K,
                                                     CGAL::Delaunay_triangulation_cell_base_3<K>>;
using Delaunay = CGAL::Delaunay_triangulation_3<K, CGAL::Triangulation_data_structure_3<Vb, Cb>>;

// For the alpha-shape oracle: the alpha-shape bases layered over the same info vertex base.
using AlphaVb = CGAL::Alpha_shape_vertex_base_3<K, Vb>;
using AlphaCb = CGAL::Alpha_shape_cell_base_3<K>;
using AlphaDelaunay =
    CGAL::Delaunay_triangulation_3<K, CGAL::Triangulation_data_structure_3<AlphaVb, AlphaCb>>;
using AlphaShape = CGAL::Alpha_shape_3<AlphaDelaunay>;

using IndexedPoints = std::vector<std::pair<Point, Index>>;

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

// The duplicates: first_of[i] is the smallest input index whose point equals point i (i itself for
// a first occurrence). Exact comparison of doubles, as CGAL's predicates compare them. Found by one
// lexicographic sort, so duplicates cost no geometric search however far apart they are in the file.
std::vector<Index> first_occurrences(const IndexedPoints& points) {
  const std::size_t n = points.size();
  std::vector<Index> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<Index>(i);
  const auto key = [&](Index i) {
    const Point& p = points[i].first;
    return std::make_tuple(p.x(), p.y(), p.z());
  };
  // Ties by index, so the first of a run of equal points is its first occurrence.
  std::sort(order.begin(), order.end(),
            [&](Index a, Index b) { return std::make_pair(key(a), a) < std::make_pair(key(b), b); });
  std::vector<Index> first_of(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Index i = order[k];
    first_of[i] = (k > 0 && key(order[k - 1]) == key(i)) ? first_of[order[k - 1]] : i;
  }
  return first_of;
}

// Inserts the first occurrence of every distinct point as one range of (point, input index) pairs,
// so every vertex's info is the first input index on it and CGAL merges nothing.
template <class Dt>
void insert_distinct(Dt& dt, IndexedPoints& points, const std::vector<Index>& first_of) {
  std::size_t kept = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (first_of[i] == i) points[kept++] = points[i];
  }
  points.resize(kept);
  dt.insert(points.begin(), points.end());
  if (dt.number_of_vertices() != kept) {
    throw std::runtime_error("CGAL kept " + std::to_string(dt.number_of_vertices()) + " of " +
                             std::to_string(kept) + " distinct points");
  }
}

void require_3d(int dimension, std::size_t vertices) {
  if (dimension < 3) {
    throw std::runtime_error("the alpha shape needs a 3D triangulation; the " +
                             std::to_string(vertices) + " distinct points span dimension " +
                             std::to_string(dimension));
  }
}

}  // namespace

CgalTriangulation triangulate(rust::Slice<const double> xyz) {
  IndexedPoints points = read_points(xyz);
  const std::size_t n = points.size();
  const std::vector<Index> first_of = first_occurrences(points);

  Delaunay dt;
  insert_distinct(dt, points, first_of);
  IndexedPoints().swap(points);  // CGAL has its own copy; free ours before the cell arrays grow

  CgalTriangulation out;
  out.dimension = dt.dimension();

  // Vertices: ids in CGAL's finite-vertex order. The info turns from the input index into the id.
  {
    std::vector<Index> vertex_of_first(n, kNone);
    out.point_of_vertex.reserve(dt.number_of_vertices());
    Index id = 0;
    for (auto v : dt.finite_vertex_handles()) {
      out.point_of_vertex.push_back(v->info());
      vertex_of_first[v->info()] = id;
      v->info() = id++;
    }
    out.vertex_of_point.reserve(n);
    for (std::size_t i = 0; i < n; ++i) out.vertex_of_point.push_back(vertex_of_first[first_of[i]]);
  }

  // Lower-dimensional input has no finite cells; the Rust side turns this into an error.
  if (out.dimension < 3) return out;

  // Cells: ids in CGAL's finite-cell order, stored in the cell info.
  const std::size_t nc = dt.number_of_finite_cells();
  if (nc >= static_cast<std::size_t>(kNone)) {
    throw std::runtime_error("too many cells for 32-bit ids: " + std::to_string(nc));
  }
  Index id = 0;
  for (auto c : dt.finite_cell_handles()) c->info() = id++;

  out.cells.reserve(4 * nc);
  out.neighbors.reserve(4 * nc);
  out.sq_circumradius.reserve(nc);
  for (auto c : dt.finite_cell_handles()) {
    for (int i = 0; i < 4; ++i) out.cells.push_back(c->vertex(i)->info());
    for (int i = 0; i < 4; ++i) {
      const auto nb = c->neighbor(i);
      out.neighbors.push_back(dt.is_infinite(nb) ? kNone : nb->info());
    }
    // The kernel's double construction. For a nearly flat cell (four points of a decimal grid on
    // one plane, only non-coplanar after rounding to binary) its determinant can round to zero: the
    // result is then +inf, the true radius being astronomically large; 0/0 (NaN) is reported as
    // +inf too, so radii always compare.
    const double r = CGAL::squared_radius(c->vertex(0)->point(), c->vertex(1)->point(),
                                          c->vertex(2)->point(), c->vertex(3)->point());
    out.sq_circumradius.push_back(std::isnan(r) ? std::numeric_limits<double>::infinity() : r);
  }
  return out;
}

rust::Vec<std::uint32_t> alpha_shape_regular_facets(rust::Slice<const double> xyz,
                                                     double sq_alpha) {
  IndexedPoints points = read_points(xyz);

  AlphaDelaunay dt;
  insert_distinct(dt, points, first_occurrences(points));
  require_3d(dt.dimension(), dt.number_of_vertices());

  // The alpha shape takes the triangulation over (dt is left empty).
  const AlphaShape shape(dt, sq_alpha, AlphaShape::REGULARIZED);
  std::vector<AlphaShape::Facet> facets;
  shape.get_alpha_shape_facets(std::back_inserter(facets), AlphaShape::REGULAR);

  std::vector<std::array<Index, 3>> triples;
  triples.reserve(facets.size());
  for (const auto& [cell, i] : facets) {
    std::array<Index, 3> t{};
    for (int k = 0; k < 3; ++k) {
      const auto v = cell->vertex(AlphaShape::vertex_triple_index(i, k));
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

double alpha_shape_optimal(rust::Slice<const double> xyz) {
  IndexedPoints points = read_points(xyz);
  AlphaDelaunay dt;
  insert_distinct(dt, points, first_occurrences(points));
  require_3d(dt.dimension(), dt.number_of_vertices());

  const AlphaShape shape(dt, 0, AlphaShape::REGULARIZED);
  const auto optimal = shape.find_optimal_alpha(1);
  if (optimal == shape.alpha_end()) {
    throw std::runtime_error("CGAL found no alpha giving one solid component");
  }
  return *optimal;
}

}  // namespace crownshape
