\name{forest}
\alias{forest}
\title{A crown for every tree of a segmented plot}
\description{
Reconstructs the crown of every tree of a segmented point cloud (as lidR's
\code{segment_trees} leaves it, with a \code{treeID} per point) and gives an
\code{sf} table: one row per tree with the columns of \code{crownshape forest}'s
\code{crowns.csv} and the crown's projection on the ground as the geometry, in
the input's CRS. Points are pooled by tree id across files and sorted as the
command line does, so the crowns are its crowns. A catalogue of files is read a
group of tiles at a time, within \code{max_memory}.
}
\usage{
forest(x, tree_id = "treeID", method = "global", alpha = NULL,
       crown_base = NULL, outliers = FALSE, search = "exact", alpha0 = NULL,
       backend = "auto", threads = 0L, max_points = NULL, max_memory = NULL,
       meshes = NULL, mesh_format = "ply")
}
\arguments{
\item{x}{a \code{data.frame} or \code{data.table} with columns \code{X},
\code{Y}, \code{Z} and the tree ids (\code{Classification} used when present),
a lidR \code{LAS} object, or the paths of point files (one plot in tiles, or a
file per tree).}
\item{tree_id}{the column of tree ids (\code{NA}: no tree). For files, the
attribute to read; when not given, the library finds it (\code{treeID},
\code{tree_id}, ...).}
\item{method, alpha, crown_base, outliers, search, alpha0, threads,
max_points, max_memory}{as \code{\link{reconstruct}}, for every tree;
\code{max_memory} is also the whole run's budget.}
\item{backend}{\code{"auto"} by default: each tree's backend by its size (the
same tetrahedra).}
\item{meshes}{a folder to write each crown's mesh into, as
\code{<tree_id>.<mesh_format>}; \code{NULL} writes none.}
\item{mesh_format}{\code{"ply"}, \code{"obj"} or \code{"off"}.}
}
\value{
An \code{sf} data frame, one row per tree in tree-id order: \code{tree_id},
\code{status} (\code{"ok"} or \code{"failed"}), \code{reason} (why a tree
failed), \code{points}, \code{points_used}, the metrics (\code{tree_height},
\code{crown_base_height}, \code{crown_length}, \code{crown_ratio},
\code{crown_volume}, \code{crown_area}, \code{projected_area},
\code{diameter_max}, \code{diameter_mean}, \code{hull_volume},
\code{hull_projected_area}, \code{centroid_x}, \code{centroid_y},
\code{centroid_z}), \code{alpha} (\code{alpha0} for the local method),
\code{faces}, \code{genus}, \code{components}, \code{seconds}, and the
crown projection as a MULTIPOLYGON (empty for a failed tree). Its CRS is the
input's: the LAS object's, or the one the files name.
}
\section{Errors}{
As \code{\link{reconstruct}}: classed conditions for bad input and for a
catalogue over the memory budget; a tree that fails is a row with its reason,
and the run goes on. Ctrl-C stops the run between trees.
}
\examples{
tree <- read_cloud(system.file("extdata", "sample_tree.xyz", package = "crownshape"))
# Two trees, the second 30 m east of the first.
plot <- rbind(data.frame(tree, treeID = 1L),
              data.frame(X = tree$X + 30, Y = tree$Y, Z = tree$Z, treeID = 2L))
crowns <- forest(plot)
crowns[, c("tree_id", "status", "crown_volume", "projected_area")]
plot(sf::st_geometry(crowns))
}
