# reconstruct() against the command line on the shared scans, and the crown object on the sample.

cli_crown <- function(path, ...) {
  dir <- tempfile("cli")
  dir.create(dir)
  mesh <- file.path(dir, "cli.ply")
  report <- file.path(dir, "cli.json")
  run_cli("reconstruct", path, "-o", mesh, "--report", report, "-q", ...)
  list(mesh = mesh, report = jsonlite::fromJSON(report, simplifyVector = FALSE))
}

same_crown <- function(crown, cli) {
  out <- tempfile(fileext = ".ply")
  write_crown(crown, out)
  # The mesh file is the command line's, byte for byte: the same vertices, faces and order.
  expect_identical(unname(tools::md5sum(out)), unname(tools::md5sum(cli$mesh)))
  report <- cli$report
  expect_identical(crown$volume, report$volume)
  expect_identical(crown$area, report$area)
  expect_identical(crown$valid, report$valid)
  if (crown$method != "local") expect_identical(crown$alpha, report$alpha)
  expect_identical(crown$alpha, crown$report$alpha)
  for (name in names(report$metrics)) {
    expect_equal(crown$metrics[[name]], unlist(report$metrics[[name]]), tolerance = 0, info = name)
  }
  expect_identical(nrow(crown$faces), as.integer(report$faces))
}

test_that("a table of the points gives the command line's crown (rtls)", {
  path <- scan("rtls_pc_tree_leafon.txt")
  same_crown(reconstruct(read_cloud(path)), cli_crown(path))
})

test_that("a file path, the Rust backend (treegraph)", {
  path <- scan("treegraph_wood38m_leafoff.txt")
  same_crown(reconstruct(path, backend = "rust"), cli_crown(path, "--backend", "rust"))
})

test_that("a LAS file's table with its classes, the local method (pytlidar)", {
  path <- scan("pytlidar_palm1_leafon.las")
  cloud <- read_cloud(path)
  expect_true("Classification" %in% names(cloud))
  crown <- reconstruct(cloud, method = "local")
  expect_false(is.null(crown$face_alpha))
  expect_true(all(crown$face_alpha >= crown$report$local$alpha0))
  same_crown(crown, cli_crown(path, "--method", "local"))
})

test_that("a matrix, the bisection (voxr)", {
  path <- scan("voxr_treecloud2013_sapling.xyz")
  cloud <- read_cloud(path)
  m <- as.matrix(cloud[, c("X", "Y", "Z")])
  same_crown(reconstruct(m, search = "bisect"), cli_crown(path, "--search", "bisect"))
})

test_that("a fixed alpha (adtree), and crown base with outliers (archi)", {
  path <- scan("adtree_lille_2.xyz")
  same_crown(reconstruct(path, alpha = 0.5), cli_crown(path, "--alpha", "0.5"))
  path <- scan("archi_tree1_leafoff.las")
  crown <- reconstruct(read_cloud(path), crown_base = "auto", outliers = TRUE)
  same_crown(crown, cli_crown(path, "--crown-base", "auto", "--outliers"))
})

test_that("the crown on the sample: outward, made of input points, printed, written", {
  cloud <- read_cloud(sample_tree())
  crown <- reconstruct(cloud)
  expect_s3_class(crown, "crownshape_crown")
  expect_true(crown$valid)
  expect_type(crown$faces, "integer")
  expect_identical(min(crown$faces), 1L)
  expect_identical(max(crown$faces), nrow(crown$vertices))
  # Outward: the faces' signed volume is the crown's volume.
  v <- crown$vertices
  f <- crown$faces
  a <- v[f[, 1], ]
  b <- v[f[, 2], ]
  c <- v[f[, 3], ]
  cross <- cbind((b[, 2] - a[, 2]) * (c[, 3] - a[, 3]) - (b[, 3] - a[, 3]) * (c[, 2] - a[, 2]),
                 (b[, 3] - a[, 3]) * (c[, 1] - a[, 1]) - (b[, 1] - a[, 1]) * (c[, 3] - a[, 3]),
                 (b[, 1] - a[, 1]) * (c[, 2] - a[, 2]) - (b[, 2] - a[, 2]) * (c[, 1] - a[, 1]))
  expect_equal(sum(a * cross) / 6, crown$volume, tolerance = 1e-9)
  # Every vertex is an input point.
  expect_identical(unname(v), unname(as.matrix(cloud[crown$vertex_points, c("X", "Y", "Z")])))
  expect_identical(crown$metrics$crown_volume, crown$volume)
  expect_length(crown$metrics$centroid, 3L)
  expect_output(print(crown), "^Crown\\(exact, alpha=[0-9.]+, volume=[0-9.]+, area=[0-9.]+, [0-9]+ faces, valid=TRUE\\)")
  for (ext in c("ply", "obj", "off", "glb")) {
    out <- tempfile(fileext = paste0(".", ext))
    write_crown(crown, out)
    expect_gt(file.size(out), 0)
  }
  expect_error(write_crown(crown, tempfile(fileext = ".stl")), class = "crownshape_input_error")
  # A matrix of the same points gives the same crown.
  again <- reconstruct(as.matrix(cloud), threads = 1L)
  expect_identical(again$faces, crown$faces)
  expect_identical(again$vertices, crown$vertices)
})

test_that("as.mesh3d gives rgl the crown", {
  skip_if_not_installed("rgl")
  crown <- reconstruct(sample_tree())
  mesh <- rgl::as.mesh3d(crown)
  expect_s3_class(mesh, "mesh3d")
  expect_identical(ncol(mesh$it), nrow(crown$faces))
  expect_equal(t(mesh$vb[1:3, ]), unname(crown$vertices))
})
