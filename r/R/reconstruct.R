reconstruct <- function(x, method = "global", alpha = NULL, crown_base = NULL, outliers = FALSE,
                        search = "exact", alpha0 = NULL, backend = NULL, threads = 0L,
                        max_points = NULL, max_memory = NULL) {
  options <- crown_options(method, alpha, search, alpha0, backend, crown_base, outliers,
                           threads, max_points, max_memory)
  call <- sys.call()
  if (is_paths(x)) {
    if (length(x) != 1L) stop_input("reconstruct() takes one file; forest() takes many", call)
    job <- cs_reconstruct_start(NULL, NULL, NULL, NULL, paths_of(x, call), options)
  } else {
    p <- points_of(x)
    job <- cs_reconstruct_start(p$x, p$y, p$z, p$classes, NULL, options)
  }
  crown <- wait_for(job, call)
  colnames(crown$vertices) <- c("X", "Y", "Z")
  colnames(crown$faces) <- c("v1", "v2", "v3")
  class(crown) <- "crownshape_crown"
  crown
}

print.crownshape_crown <- function(x, ...) {
  cat(sprintf(
    "Crown(%s, alpha=%s, volume=%s, area=%s, %d faces, valid=%s)\n",
    x$method, format(x$alpha, digits = 6), format(x$volume, digits = 6),
    format(x$area, digits = 6), nrow(x$faces), if (isTRUE(x$valid)) "TRUE" else "FALSE"
  ))
  invisible(x)
}

as.mesh3d.crownshape_crown <- function(x, ...) {
  rgl::tmesh3d(vertices = t(x$vertices), indices = t(x$faces), homogeneous = FALSE, ...)
}

write_crown <- function(crown, path, ascii = FALSE) {
  if (!inherits(crown, "crownshape_crown")) {
    stop_input("write_crown() writes a crown that reconstruct() made")
  }
  if (!is.character(path) || length(path) != 1L || is.na(path)) {
    stop_input("path must be one file name (.ply, .obj, .off, .gltf or .glb)")
  }
  checked(cs_write_mesh(crown$vertices, crown$faces, crown$face_alpha, path.expand(path),
                        isTRUE(ascii)))
  invisible(path)
}

backends <- function() cs_backends()
