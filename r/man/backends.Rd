\name{backends}
\alias{backends}
\title{The triangulation backends of this build}
\description{
The names of the 3D Delaunay triangulation backends this build of crownshape
has: \code{"cgal"} (CGAL's, the default of \code{\link{reconstruct}}),
\code{"rust"} (the pure-Rust one, the same tetrahedra) and \code{"auto"} (by
the cloud's size).
}
\usage{
backends()
}
\value{A character vector.}
\examples{
backends()
}
