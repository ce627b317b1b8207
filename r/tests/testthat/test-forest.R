# forest() on the lidR plot against the command line's crowns.csv, the sf table, a LAS object.

plot_cli_table <- function(plot) {
  dir <- tempfile("cli")
  # Exit code 4: some trees failed (too few points), as the table says.
  run_cli("forest", plot, "-o", dir, "-q", codes = c(0L, 4L))
  data.table::fread(file.path(dir, "crowns.csv"), colClasses = list(character = "tree_id"),
                    na.strings = "")
}

# The same rows and columns, every value equal, but for the seconds each tree took.
expect_same_rows <- function(crowns, cli) {
  mine <- sf::st_drop_geometry(crowns)
  expect_identical(names(mine), names(cli))
  expect_identical(nrow(mine), nrow(cli))
  for (name in setdiff(names(cli), "seconds")) {
    a <- mine[[name]]
    b <- cli[[name]]
    if (name == "reason") {
      a[a == ""] <- NA
      b[b == ""] <- NA
    }
    if (is.numeric(a) && is.numeric(b)) {
      a <- as.numeric(a)
      b <- as.numeric(b)
    }
    expect_identical(a, b, info = name)
  }
}

test_that("forest() on the lidR plot's table equals the command line's crowns.csv", {
  plot <- scan("lidr_mixedconifer_als_plot.laz")
  cloud <- read_cloud(plot)
  expect_identical(attr(cloud, "tree_id"), "treeID")
  crowns <- forest(cloud)
  cli <- plot_cli_table(plot)
  expect_same_rows(crowns, cli)
  expect_s3_class(crowns, "sf")
  ok <- crowns$status == "ok"
  expect_gt(sum(ok), 100)
  expect_true(any(!ok))
  # The sf table: valid polygons, each of the crown's projected area, in the plot's CRS.
  expect_true(all(sf::st_is_valid(crowns)))
  area <- as.numeric(sf::st_area(sf::st_geometry(crowns)[ok]))
  expect_equal(area, crowns$projected_area[ok], tolerance = 1e-9)
  expect_true(all(sf::st_is_empty(sf::st_geometry(crowns)[!ok])))
  expect_true(all(nzchar(crowns$reason[!ok])))
  expect_identical(sf::st_crs(crowns)$epsg, 26912L)
  # The file itself gives the same table, read by the library.
  from_file <- forest(plot)
  expect_same_rows(from_file, cli)
  expect_identical(sf::st_crs(from_file)$epsg, 26912L)
  # sf writes it as after crown_metrics().
  gpkg <- tempfile(fileext = ".gpkg")
  sf::st_write(crowns, gpkg, quiet = TRUE)
  expect_identical(nrow(sf::st_read(gpkg, quiet = TRUE)), nrow(crowns))
})

test_that("a LAS object laid out as lidR's gives the same rows as its table", {
  plot <- scan("lidr_mixedconifer_als_plot.laz")
  cloud <- read_cloud(plot)
  # lidR cannot be installed here: its LAS class, as lidR lays it out (a data.table in @data, an
  # sf crs in @crs), defined for the test.
  methods::setOldClass(c("data.table", "data.frame"))
  methods::setOldClass("crs")
  methods::setClass("LAS", representation(data = "data.table", crs = "crs"))
  data <- data.table::copy(cloud)
  data.table::setattr(data, "crs", NULL)
  las <- methods::new("LAS", data = data, crs = sf::st_crs(26912))
  from_las <- forest(las)
  from_table <- forest(cloud)
  rows <- function(t) {
    t <- sf::st_drop_geometry(t)
    t[, names(t) != "seconds"]
  }
  expect_identical(rows(from_las), rows(from_table))
  expect_identical(sf::st_crs(from_las)$epsg, 26912L)
  expect_identical(sf::st_geometry(from_las), sf::st_geometry(from_table))
})

test_that("the local method's table names its alpha column alpha0; meshes go to a folder", {
  cloud <- read_cloud(sample_tree())
  plot <- rbind(data.frame(cloud, treeID = 1L),
                data.frame(X = cloud$X + 30, Y = cloud$Y, Z = cloud$Z, treeID = 2L),
                data.frame(X = c(100, 101), Y = c(0, 0), Z = c(0, 1), treeID = 3L))
  dir <- tempfile("meshes")
  crowns <- forest(plot, method = "local", meshes = dir)
  expect_true("alpha0" %in% names(crowns) && !("alpha" %in% names(crowns)))
  expect_identical(crowns$status, c("ok", "ok", "failed"))
  expect_identical(sort(list.files(dir)), c("1.ply", "2.ply"))
  expect_equal(crowns$crown_volume[1], crowns$crown_volume[2], tolerance = 1e-9)
})
