read_cloud <- function(path, tree_id = NULL) {
  if (!is.character(path) || length(path) != 1L || is.na(path)) {
    stop_input("path must be one file name")
  }
  if (!is.null(tree_id) && (!is.character(tree_id) || length(tree_id) != 1L)) {
    stop_input("tree_id must be one attribute name or NULL")
  }
  read <- checked(cs_read_cloud(path.expand(path), tree_id))
  cloud <- data.table::data.table(X = read$X, Y = read$Y, Z = read$Z)
  if (!is.null(read$Classification)) {
    data.table::set(cloud, j = "Classification", value = read$Classification)
  }
  if (!is.null(read$ids)) {
    data.table::set(cloud, j = read$attribute, value = read$ids)
  }
  if (!is.null(read$crs)) {
    data.table::setattr(cloud, "crs", sf::st_crs(read$crs))
  }
  if (!is.null(read$attribute)) data.table::setattr(cloud, "tree_id", read$attribute)
  cloud[]
}
