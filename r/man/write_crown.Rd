\name{write_crown}
\alias{write_crown}
\title{Write a crown's mesh}
\description{
Writes a crown's mesh in the format its file name's extension names:
\code{.ply} (binary; ASCII with \code{ascii = TRUE}; with each face's alpha for
the local method), \code{.obj}, \code{.off}, \code{.gltf} or \code{.glb}. The
file is written whole or not at all: a failed write leaves an existing file as
it was. The same bytes as \code{crownshape reconstruct -o}.
}
\usage{
write_crown(crown, path, ascii = FALSE)
}
\arguments{
\item{crown}{a crown made by \code{\link{reconstruct}}.}
\item{path}{the file to write.}
\item{ascii}{ASCII PLY rather than binary.}
}
\value{\code{path}, invisibly.}
\section{Errors}{
A \code{crownshape_input_error} for an unknown extension or a crown whose
faces do not fit its vertices, a \code{crownshape_write_error} for a file
that cannot be written.
}
\examples{
crown <- reconstruct(system.file("extdata", "sample_tree.xyz", package = "crownshape"))
out <- tempfile(fileext = ".ply")
write_crown(crown, out)
file.size(out)
unlink(out)
}
