/* The package's entry point: registers the Rust functions (extendr's R_init_crownshape_extendr). */
void R_init_crownshape_extendr(void *dll);

void R_init_crownshape(void *dll) { R_init_crownshape_extendr(dll); }
