# The R package's overhead over the same Rust call (docs/BENCHMARKS.md, "The R package").
#
#   Rscript r/benches/overhead.R [CLOUD] [ROUNDS]
#
# The Rust example `rust_reconstruct` (python/benches/rust_reconstruct.rs: read the cloud once,
# then time crownshape::reconstruct on its points, one call per line it is sent) runs beside this
# process; the calls alternate, one Rust, one R (reconstruct() on a data.table of the same points,
# timed around the call), the order swapped every pair. After one untimed call each, ROUNDS pairs
# (default 15). Prints the medians and the median of the paired ratios.
library(crownshape)
args <- commandArgs(trailingOnly = TRUE)
file_arg <- sub("^--file=", "", grep("^--file=", commandArgs(), value = TRUE))
root <- normalizePath(file.path(dirname(file_arg), "..", ".."))
cloud <- if (length(args) >= 1L && nzchar(args[1])) args[1] else file.path(root, "..", "shared", "data", "rtls_pc_tree_leafon.txt")
rounds <- if (length(args) >= 2L) as.integer(args[2]) else 15L
target <- Sys.getenv("CARGO_TARGET_DIR", file.path(root, "target"))

status <- system(sprintf("cd %s && CARGO_TARGET_DIR=%s cargo build --release --quiet --example rust_reconstruct",
                         shQuote(file.path(root, "python")), shQuote(target)))
stopifnot(status == 0)
binary <- file.path(target, "release", "examples", "rust_reconstruct")

# The Rust process reads its orders from a fifo and writes a line per call to a file.
dir <- tempfile("overhead")
dir.create(dir)
orders <- file.path(dir, "orders")
answers <- file.path(dir, "answers")
stopifnot(system(paste("mkfifo", shQuote(orders))) == 0)
system(sprintf("%s %s - < %s > %s &", shQuote(binary), shQuote(cloud), shQuote(orders), shQuote(answers)))
to_rust <- fifo(orders, open = "w", blocking = TRUE)
seen <- 0L
rust_call <- function() {
  writeLines("run", to_rust)
  flush(to_rust)
  repeat {
    lines <- if (file.exists(answers)) readLines(answers, warn = FALSE) else character()
    if (length(lines) > seen) break
    Sys.sleep(0.002)
  }
  seen <<- seen + 1L
  as.numeric(strsplit(lines[seen], " ")[[1]][1])
}
points <- read_cloud(cloud)
r_call <- function() {
  start <- Sys.time()
  crown <- reconstruct(points)
  seconds <- as.numeric(Sys.time() - start, units = "secs")
  stopifnot(crown$valid)
  seconds
}
invisible(rust_call())
invisible(r_call())
rust <- numeric(rounds)
r <- numeric(rounds)
for (k in seq_len(rounds)) {
  if (k %% 2L == 1L) {
    rust[k] <- rust_call()
    r[k] <- r_call()
  } else {
    r[k] <- r_call()
    rust[k] <- rust_call()
  }
}
writeLines("quit", to_rust)
close(to_rust)
cat(sprintf("cloud %s, %d points, %d rounds\n", basename(cloud), nrow(points), rounds))
cat(sprintf("rust median %.4f s, R median %.4f s, R / Rust %.4f (medians), paired ratio median %.4f\n",
            median(rust), median(r), median(r) / median(rust), median(r / rust)))
cat("rust:", sprintf("%.4f", rust), "\n")
cat("R:   ", sprintf("%.4f", r), "\n")
