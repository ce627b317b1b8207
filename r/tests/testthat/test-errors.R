# Bad input: each a classed condition naming what is wrong, never a crash. Each runs in a child R
# process, whose exit status says how it ended (3: the condition was caught).

expect_condition_in_child <- function(expr, class, pattern) {
  code <- sprintf(
    'library(crownshape)
     r <- tryCatch({ %s; "no error" },
       %s = function(e) {
         stopifnot(inherits(e, "crownshape_error"), inherits(e, "error"))
         cat("caught:", conditionMessage(e), "\\n")
         quit(status = 3)
       })
     cat(r, "\\n")
     quit(status = 0)', expr, class)
  out <- child_r(code)
  expect_identical(out$status, 3L, info = paste(expr, out$output))
  expect_match(out$output, pattern, info = expr)
}

test_that("bad points are classed input errors that say what is wrong", {
  expect_condition_in_child("reconstruct(data.frame(X = c(1, NA, 3, 4), Y = 1:4, Z = c(0, 1, 0, 1)))",
                            "crownshape_input_error", "row 2: X is NA")
  expect_condition_in_child("reconstruct(cbind(c(0, 1, 0, 0, 1), c(0, 0, 1, 0, 1), c(0, 0, 0, Inf, 1)))",
                            "crownshape_input_error", "row 4, column 3 is Inf")
  expect_condition_in_child("reconstruct(data.frame(X = c('a', 'b'), Y = 1:2, Z = 1:2))",
                            "crownshape_input_error", "column X is character, not numeric")
  expect_condition_in_child("reconstruct(matrix(runif(20), ncol = 2))",
                            "crownshape_input_error", "needs 3 columns \\(x, y, z\\), not 2")
  expect_condition_in_child("reconstruct(data.frame(X = numeric(), Y = numeric(), Z = numeric()))",
                            "crownshape_input_error", "has no points \\(0 rows\\)")
  expect_condition_in_child("forest(data.frame(X = runif(9), Y = runif(9), Z = runif(9)))",
                            "crownshape_input_error", "has no column treeID")
  expect_condition_in_child("reconstruct(data.frame(X = c(0, 1, 2), Y = c(0, 1, 2), Z = c(0, 1, 2)))",
                            "crownshape_input_error", "points")
  expect_condition_in_child("reconstruct('no/such/file.xyz')",
                            "crownshape_input_error", "no/such/file.xyz")
  expect_condition_in_child("reconstruct(matrix(runif(30), ncol = 3), method = 'locale')",
                            "crownshape_input_error", "method must be \"global\" or \"local\"")
  expect_condition_in_child("reconstruct(matrix(runif(30), ncol = 3), alpha0 = 1)",
                            "crownshape_input_error", "alpha0 applies to method")
})

test_that("a limit is a crownshape_limit_error", {
  expect_condition_in_child(
    sprintf("reconstruct('%s', max_points = 10)", sample_tree()),
    "crownshape_limit_error", "exceed the limit of 10 points")
})

test_that("Ctrl-C stops a forest between trees, as an R interrupt", {
  plot <- scan("lidr_mixedconifer_als_plot.laz")
  # The plot, many times over: long enough to be interrupted.
  code <- sprintf(
    'library(crownshape)
     cloud <- read_cloud("%s")
     big <- data.table::rbindlist(lapply(0:19, function(k) {
       d <- data.table::copy(cloud); d[, X := X + 200 * k]; d[, treeID := treeID + 1000 * k]; d }))
     data.table::setattr(big, "crs", NULL)
     cat("ready\\n")
     t0 <- Sys.time()
     r <- tryCatch(forest(big, threads = 2L), interrupt = function(e) {
       cat("interrupted after", format(as.numeric(Sys.time() - t0, units = "secs")), "s\\n")
       quit(status = 5)
     })
     quit(status = 0)', plot)
  script <- tempfile(fileext = ".R")
  writeLines(code, script)
  out <- tempfile()
  libs <- paste(.libPaths(), collapse = .Platform$path.sep)
  rscript <- file.path(R.home("bin"), "Rscript")
  pid_file <- tempfile()
  system(sprintf("R_LIBS=%s %s --vanilla %s > %s 2>&1 & echo $! > %s", shQuote(libs), shQuote(rscript),
                 shQuote(script), shQuote(out), shQuote(pid_file)))
  pid <- as.integer(readLines(pid_file))
  # Wait for the run to start, then interrupt it.
  for (i in 1:3000) {
    if (file.exists(out) && any(grepl("ready", readLines(out, warn = FALSE)))) break
    Sys.sleep(0.1)
  }
  Sys.sleep(2)
  tools::pskill(pid, tools::SIGINT)
  started <- Sys.time()
  while (tools::pskill(pid, 0L) && as.numeric(Sys.time() - started, units = "secs") < 60) Sys.sleep(0.1)
  alive <- tools::pskill(pid, 0L)
  if (alive) tools::pskill(pid, tools::SIGKILL)
  log <- paste(readLines(out, warn = FALSE), collapse = "\n")
  expect_false(alive, info = log)
  expect_match(log, "interrupted after", info = log)
})
