\name{reconstruct}
\alias{reconstruct}
\alias{print.crownshape_crown}
\alias{as.mesh3d.crownshape_crown}
\title{The crown of one tree}
\description{
Reconstructs the crown of a tree from its points as a closed, outward-oriented
2-manifold triangle mesh that encloses every point: the alpha shape of the
points' 3D Delaunay triangulation at the smallest alpha that gives such a mesh
(\code{method = "global"}), or from a small alpha0 with each defect repaired where
it is (\code{method = "local"}). The same crown as \code{crownshape reconstruct}
on the command line.
}
\usage{
reconstruct(x, method = "global", alpha = NULL, crown_base = NULL,
            outliers = FALSE, search = "exact", alpha0 = NULL, backend = NULL,
            threads = 0L, max_points = NULL, max_memory = NULL)

\method{print}{crownshape_crown}(x, ...)

\method{as.mesh3d}{crownshape_crown}(x, ...)
}
\arguments{
\item{x}{the points: an (N, 3) numeric matrix; a \code{data.frame} or
\code{data.table} with columns \code{X}, \code{Y}, \code{Z} (lidR's names; a
\code{Classification} column is used when present); a lidR \code{LAS} object
(its \code{@data}); or the path of a point file (\code{.xyz}, \code{.txt},
\code{.csv}, \code{.ply}, \code{.las}, \code{.laz}), read by the library.
For \code{print} and \code{as.mesh3d}: a crown.}
\item{method}{\code{"global"} (one alpha for the tree) or \code{"local"}.}
\item{alpha}{a fixed alpha for the global method (the crown may then be
invalid: see \code{valid}); \code{NULL} searches for the smallest valid one.}
\item{crown_base}{\code{NULL} or \code{"none"}, \code{"auto"} (from the
vertical profile), or a height in metres above the ground: the points below it
are the stem.}
\item{outliers}{remove statistical outliers first.}
\item{search}{the global method's search: \code{"exact"} (every candidate
alpha) or \code{"bisect"} (the seed paper's bisection).}
\item{alpha0}{the local method's starting alpha (default: its automatic
rule).}
\item{backend}{\code{"cgal"}, \code{"rust"} or \code{"auto"}: the same
tetrahedra; \code{NULL} is CGAL's, as the command line's default
(\code{\link{backends}} lists this build's).}
\item{threads}{threads to use; 0 for every core.}
\item{max_points, max_memory}{refuse a cloud of more points, or whose
estimated peak memory is more bytes (a number, or a size such as
\code{"16G"}); 0 is no limit. By default: the 32-bit cell-id limit, and the
memory available now.}
\item{...}{passed on to \code{rgl::tmesh3d} by \code{as.mesh3d}; unused by
\code{print}.}
}
\value{
A crown, a list of class \code{crownshape_crown}:
\item{vertices}{an (M, 3) matrix, in the input's coordinates (each vertex is an
input point).}
\item{faces}{an (F, 3) integer matrix of 1-based vertex rows, counter-clockwise
seen from outside.}
\item{vertex_points}{each vertex's row in the input.}
\item{face_alpha}{each face's local alpha (local method), else \code{NULL}.}
\item{alpha, volume, area}{the crown's alpha (m), volume (m^3) and surface
(m^2).}
\item{valid}{whether the mesh is a closed 2-manifold enclosing every point.}
\item{genus, components}{the surface's genus and its connected components.}
\item{method}{\code{"global"} or \code{"local"}.}
\item{metrics}{a named list, the report's names: \code{tree_height},
\code{crown_base_height}, \code{crown_length}, \code{crown_ratio},
\code{crown_volume}, \code{crown_area}, \code{projected_area},
\code{diameter_max}, \code{diameter_mean}, \code{hull_volume},
\code{hull_projected_area}, \code{centroid}.}
\item{report}{the whole report of \code{crownshape reconstruct --report}, as a
list.}
\code{print} shows the method, alpha, volume, area, faces and validity;
\code{as.mesh3d} gives an rgl \code{mesh3d} for \code{rgl::shade3d}.
}
\section{Errors}{
Conditions of class \code{crownshape_input_error} (bad points, options or
file), \code{crownshape_limit_error} (over \code{max_points} or
\code{max_memory}) and \code{crownshape_no_valid_alpha}, each also a
\code{crownshape_error} and an \code{error}, with the library's message.
Ctrl-C stops the work between its stages.
}
\seealso{\code{\link{forest}} for every tree of a plot, \code{\link{write_crown}}.}
\examples{
tree <- system.file("extdata", "sample_tree.xyz", package = "crownshape")
crown <- reconstruct(tree)
crown
crown$metrics$crown_volume
# The same points as a table, the local method.
points <- read_cloud(tree)
local <- reconstruct(points, method = "local")
c(global = crown$volume, local = local$volume)
# A classed condition.
tryCatch(reconstruct(matrix(0, 2, 3)), crownshape_input_error = conditionMessage)
if (requireNamespace("rgl", quietly = TRUE)) {
  mesh <- rgl::as.mesh3d(crown)
  dim(mesh$vb)
}
}
