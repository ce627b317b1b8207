# What the functions take: an (N, 3) numeric matrix; a data.frame or data.table with lidR's
# columns X, Y, Z (Classification and treeID used when present); a lidR LAS object (its @data
# and its CRS); or file paths, read by the library.

is_las <- function(x) isS4(x) && methods::is(x, "LAS") && methods::.hasSlot(x, "data")

# The CRS of a LAS object (its @crs, an sf crs), of a table read_cloud() made, or NULL.
crs_of <- function(x) {
  if (is_las(x) && methods::.hasSlot(x, "crs")) {
    crs <- methods::slot(x, "crs")
    if (inherits(crs, "crs") && !is.na(crs)) return(crs)
  }
  crs <- attr(x, "crs", exact = TRUE)
  if (inherits(crs, "crs")) crs else NULL
}

is_paths <- function(x) is.character(x) && !is.matrix(x)

# The points of x as three numeric columns (no copy: the vectors of the table or the matrix),
# with its classes when it has them; every problem an input error naming what is wrong.
points_of <- function(x, what = "x") {
  if (is_las(x)) x <- methods::slot(x, "data")
  call <- sys.call(-1)
  if (is.matrix(x)) {
    if (!is.numeric(x)) stop_input(sprintf("%s: the matrix is %s, not numeric", what, typeof(x)), call)
    if (ncol(x) != 3L) {
      stop_input(sprintf("%s: a matrix of points needs 3 columns (x, y, z), not %d", what, ncol(x)), call)
    }
    if (nrow(x) == 0L) stop_input(sprintf("%s has no points (0 rows)", what), call)
    if (!is.double(x)) storage.mode(x) <- "double"
    bad <- which(!is.finite(x))
    if (length(bad) > 0L) {
      i <- (bad[1] - 1L) %% nrow(x) + 1L
      j <- (bad[1] - 1L) %/% nrow(x) + 1L
      stop_input(sprintf("%s: row %d, column %d is %s, not a finite number", what, i, j, format(x[bad[1]])), call)
    }
    return(list(x = x, y = NULL, z = NULL, n = nrow(x), classes = NULL, table = NULL))
  }
  if (!is.data.frame(x)) {
    stop_input(sprintf(
      "%s must be an (N, 3) numeric matrix, a data.frame with columns X, Y, Z, a lidR LAS object or file paths, not %s",
      what, paste(class(x), collapse = "/")
    ), call)
  }
  missing <- setdiff(c("X", "Y", "Z"), names(x))
  if (length(missing) > 0L) {
    stop_input(sprintf("%s has no column %s (the points' coordinates are lidR's X, Y, Z)",
                       what, paste(missing, collapse = ", ")), call)
  }
  if (nrow(x) == 0L) stop_input(sprintf("%s has no points (0 rows)", what), call)
  for (column in c("X", "Y", "Z")) {
    v <- x[[column]]
    if (!is.numeric(v)) {
      stop_input(sprintf("%s: column %s is %s, not numeric", what, column, class(v)[1]), call)
    }
    bad <- which(!is.finite(v))
    if (length(bad) > 0L) {
      stop_input(sprintf("%s: row %d: %s is %s, not a finite number", what, bad[1], column, format(v[bad[1]])), call)
    }
  }
  classes <- x[["Classification"]]
  if (!is.null(classes) && !is.numeric(classes)) {
    stop_input(sprintf("%s: column Classification is %s, not numeric", what, class(classes)[1]), call)
  }
  list(x = x[["X"]], y = x[["Y"]], z = x[["Z"]], n = nrow(x), classes = classes, table = x)
}

# The tree ids of the table points_of() read: its column `tree_id`.
ids_of <- function(p, tree_id, what = "x") {
  call <- sys.call(-1)
  if (!is.character(tree_id) || length(tree_id) != 1L) {
    stop_input("tree_id must be one column name", call)
  }
  if (is.null(p$table)) {
    stop_input(sprintf("%s is a matrix: forest() needs a table with a %s column", what, tree_id), call)
  }
  ids <- p$table[[tree_id]]
  if (is.null(ids)) {
    stop_input(sprintf("%s has no column %s (the tree ids, as lidR's segment_trees() writes them); name the column with tree_id =",
                       what, tree_id), call)
  }
  if (!is.numeric(ids)) {
    stop_input(sprintf("%s: column %s is %s, not numeric tree ids", what, tree_id, class(ids)[1]), call)
  }
  ids
}

# Paths as the library takes them: expanded, each an existing file.
paths_of <- function(x, call = sys.call(-1)) {
  if (length(x) == 0L || anyNA(x)) stop_input("no file given (an empty or NA path)", call)
  path.expand(x)
}
