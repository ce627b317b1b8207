# The options of reconstruct() and forest(), in one list: the native side maps it to the
# library's parameters (src/rust/src/options.rs), with the command line's rules.
crown_options <- function(method, alpha, search, alpha0, backend, crown_base, outliers,
                          threads, max_points, max_memory, mesh_format = "ply") {
  if (!is.logical(outliers) || length(outliers) != 1L || is.na(outliers)) {
    stop_input("outliers must be TRUE or FALSE", sys.call(-1))
  }
  if (!is.numeric(threads) || length(threads) != 1L || is.na(threads) || threads < 0) {
    stop_input("threads must be a non-negative whole number (0: every core)", sys.call(-1))
  }
  list(
    method = method, alpha = alpha, search = search, alpha0 = alpha0, backend = backend,
    crown_base = crown_base, outliers = outliers, threads = threads,
    max_points = max_points, max_memory = max_memory, mesh_format = mesh_format
  )
}
