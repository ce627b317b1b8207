\name{read_cloud}
\alias{read_cloud}
\title{Read a point cloud}
\description{
Reads a point file with the library's readers (the command line's) into a
\code{data.table} with lidR's column names.
}
\usage{
read_cloud(path, tree_id = NULL)
}
\arguments{
\item{path}{a point file: \code{.xyz}, \code{.txt}, \code{.csv},
\code{.asc}, \code{.ply}, \code{.las} or \code{.laz}.}
\item{tree_id}{the attribute of tree ids to read; \code{NULL} finds one when
the file has it (\code{treeID}, \code{tree_id}, ...).}
}
\value{
A \code{data.table} with \code{X}, \code{Y}, \code{Z} (the file's coordinates,
exactly), \code{Classification} for LAS and LAZ files, and the tree ids under
their attribute's name when the file has them. The attribute \code{"crs"}
holds the CRS a LAS header names (an \code{sf} \code{crs}), and
\code{"tree_id"} the ids' column; \code{\link{forest}} uses both.
}
\section{Errors}{
A \code{crownshape_input_error} naming the file, and the line or point, and
what is wrong.
}
\examples{
cloud <- read_cloud(system.file("extdata", "sample_tree.xyz", package = "crownshape"))
nrow(cloud)
summary(cloud$Z)
}
