# The package's conditions: each failure of the library is an R error of a class that says what
# it is about, with the library's message.
#   crownshape_input_error     bad points, options or files (also: crownshape_error, error)
#   crownshape_limit_error     over max_points or max_memory
#   crownshape_no_valid_alpha  the global search found no valid alpha
#   crownshape_write_error     a mesh file could not be written
#   crownshape_interrupt       the run was cancelled (R was interrupted)

crownshape_condition <- function(class, message, call = NULL) {
  classes <- unique(c(class, "crownshape_error", "error", "condition"))
  structure(class = classes, list(message = message, call = call))
}

stop_input <- function(message, call = sys.call(-1)) {
  stop(crownshape_condition("crownshape_input_error", message, call))
}

# A native result: raise its failure, or give it back.
checked <- function(result, call = sys.call(-1)) {
  if (is.list(result) && !is.null(result$error_class)) {
    stop(crownshape_condition(result$error_class, result$message, call))
  }
  result
}
