# Wait for a native job (src/rust/src/job.rs) in short steps, so that Ctrl-C reaches R between
# them; on an interrupt (or any error) the job's cancel flag is raised and the work stops at the
# library's next check (between a crown's stages, between a forest's trees).
wait_for <- function(job, call = sys.call(-1)) {
  job <- checked(job, call)
  finished <- FALSE
  on.exit(if (!finished) cs_job_cancel(job))
  while (!cs_job_wait(job, 25L)) {
    Sys.sleep(0.001)
  }
  finished <- TRUE
  checked(cs_job_result(job), call)
}
