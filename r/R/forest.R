forest <- function(x, tree_id = "treeID", method = "global", alpha = NULL, crown_base = NULL,
                   outliers = FALSE, search = "exact", alpha0 = NULL, backend = "auto",
                   threads = 0L, max_points = NULL, max_memory = NULL, meshes = NULL,
                   mesh_format = "ply") {
  options <- crown_options(method, alpha, search, alpha0, backend, crown_base, outliers,
                           threads, max_points, max_memory, mesh_format)
  call <- sys.call()
  if (!is.null(meshes) && (!is.character(meshes) || length(meshes) != 1L)) {
    stop_input("meshes must be one folder name or NULL", call)
  }
  meshes <- if (is.null(meshes)) NULL else path.expand(meshes)
  if (is_paths(x)) {
    # Files: the library's reader finds their ids (treeID, tree_id, ...) unless one is named.
    id <- if (missing(tree_id)) NULL else tree_id
    job <- cs_forest_start(NULL, NULL, NULL, NULL, NULL, id, paths_of(x, call), meshes, options)
    crs <- NULL
  } else {
    crs <- crs_of(x)
    p <- points_of(x)
    ids <- ids_of(p, tree_id)
    job <- cs_forest_start(p$x, p$y, p$z, ids, p$classes, tree_id, NULL, meshes, options)
  }
  result <- wait_for(job, call)
  if (is.null(crs) && !is.null(result$crs)) crs <- sf::st_crs(result$crs)
  if (is.null(crs)) crs <- sf::NA_crs_
  geometry <- sf::st_as_sfc(structure(result$wkb, class = "WKB"), crs = crs)
  table <- data.frame(result$columns, check.names = FALSE, stringsAsFactors = FALSE)
  sf::st_sf(table, geometry = geometry)
}
