library(testthat)
library(crownshape)
test_check("crownshape")
