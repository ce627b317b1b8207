# rgl draws nothing here: no display to open.
Sys.setenv(RGL_USE_NULL = "TRUE")

# Where the tests find the real scans and the command line: $CROWNSHAPE_DATA, else ../shared/data
# beside the clone ($CROWNSHAPE_ROOT, which scripts/test_r sets); $CROWNSHAPE_BIN, else the
# clone's target/release/crownshape. Without them a test skips, unless CROWNSHAPE_REQUIRE_DATA is
# set (as .ci/run sets it): then it fails.

missing_thing <- function(what) {
  if (nzchar(Sys.getenv("CROWNSHAPE_REQUIRE_DATA"))) {
    stop(sprintf("%s is required (CROWNSHAPE_REQUIRE_DATA is set) but missing", what))
  }
  testthat::skip(sprintf("%s is missing", what))
}

root_dir <- function() Sys.getenv("CROWNSHAPE_ROOT")

scan <- function(name) {
  dir <- Sys.getenv("CROWNSHAPE_DATA")
  if (!nzchar(dir) && nzchar(root_dir())) dir <- file.path(root_dir(), "..", "shared", "data")
  path <- file.path(dir, name)
  if (!nzchar(dir) || !file.exists(path)) missing_thing(sprintf("the scan %s", path))
  normalizePath(path)
}

cli <- function() {
  bin <- Sys.getenv("CROWNSHAPE_BIN")
  if (!nzchar(bin) && nzchar(root_dir())) bin <- file.path(root_dir(), "target", "release", "crownshape")
  if (!nzchar(bin) || !file.exists(bin)) missing_thing(sprintf("the command line %s", bin))
  bin
}

# Run the command line; its exit status must be one of `codes`.
run_cli <- function(..., codes = 0L) {
  out <- suppressWarnings(system2(cli(), c(...), stdout = TRUE, stderr = TRUE))
  status <- attr(out, "status")
  if (is.null(status)) status <- 0L
  if (!(status %in% codes)) stop(sprintf("crownshape %s: exit %d\n%s", paste(c(...), collapse = " "), status, paste(out, collapse = "\n")))
  invisible(out)
}

sample_tree <- function() system.file("extdata", "sample_tree.xyz", package = "crownshape")

# Run `code` in a child R process with this package; its exit status and output.
child_r <- function(code, timeout = 120) {
  script <- tempfile(fileext = ".R")
  writeLines(code, script)
  libs <- paste(.libPaths(), collapse = .Platform$path.sep)
  out <- suppressWarnings(system2(file.path(R.home("bin"), "Rscript"), c("--vanilla", script),
                                  stdout = TRUE, stderr = TRUE, env = paste0("R_LIBS=", libs),
                                  timeout = timeout))
  status <- attr(out, "status")
  list(status = if (is.null(status)) 0L else status, output = paste(out, collapse = "\n"))
}
