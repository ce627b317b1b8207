\name{crownshape-package}
\alias{crownshape-package}
\alias{crownshape}
\docType{package}
\title{Tree crown shapes from point clouds}
\description{
Reconstructs tree crowns from LiDAR point clouds as closed 2-manifold
triangle meshes (alpha shapes over a 3D Delaunay triangulation, at the
smallest alpha that encloses every point), with their volume, surface,
projected area, height and crown base. \code{\link{reconstruct}} makes one
crown; \code{\link{forest}} makes every tree's of a segmented plot, as an
\code{sf} table; \code{\link{read_cloud}} reads a point file;
\code{\link{write_crown}} writes a mesh.
}
\details{
A lidR workflow: \preformatted{
las <- lidR::readLAS("plot.laz")
las <- lidR::segment_trees(las, lidR::li2012())
crowns <- crownshape::forest(las)
plot(sf::st_geometry(crowns))
sf::st_write(crowns, "crowns.gpkg")
}
}
