# The Rust functions (src/rust/src/lib.rs), as extendr registers them.
cs_backends <- function() .Call(wrap__cs_backends)
cs_read_cloud <- function(path, tree_id) .Call(wrap__cs_read_cloud, path, tree_id)
cs_reconstruct_start <- function(x, y, z, classes, path, options) {
  .Call(wrap__cs_reconstruct_start, x, y, z, classes, path, options)
}
cs_forest_start <- function(x, y, z, ids, classes, tree_id, paths, meshes, options) {
  .Call(wrap__cs_forest_start, x, y, z, ids, classes, tree_id, paths, meshes, options)
}
cs_job_wait <- function(job, ms) .Call(wrap__cs_job_wait, job, ms)
cs_job_cancel <- function(job) .Call(wrap__cs_job_cancel, job)
cs_job_result <- function(job) .Call(wrap__cs_job_result, job)
cs_write_mesh <- function(vertices, faces, face_alpha, path, ascii) {
  .Call(wrap__cs_write_mesh, vertices, faces, face_alpha, path, ascii)
}
