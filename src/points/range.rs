//! The coordinates the library accepts, below both the validation ([`super::validate`]) and
//! its errors ([`super::ReadError`]), which name the bounds.
//!
//! Every coordinate a reader accepts is `0` or has a magnitude in [`MIN_COORDINATE`,
//! `MAX_COORDINATE`]. The triangulation's exact predicates (Shewchuk's expansions in the pure-Rust
//! backend, through the `robust` crate) are exact only while no product overflows or underflows.
//! The highest-degree one, `insphere`, multiplies five coordinates (a squared length times a 3x3
//! determinant), so it is safe below about `2^200` in magnitude, and the error terms of those
//! products (multiples of the product of the factors' last-bit units) stay representable while
//! every nonzero magnitude is above about `2^-160`. The bounds here, `1e30` (below `2^100`) and
//! `1e-30` (above `2^-100`), keep a factor of `2^100` and `2^60` of margin for the sums inside the
//! expansions and for the double-precision stages after the triangulation (squared radii, volumes).
//! Real scans are nowhere near them: metres in a national grid are below `1e7`, millimetres of an
//! Earth-centred frame below `1e10`.

/// The largest coordinate magnitude accepted (see the module documentation).
pub const MAX_COORDINATE: f64 = 1e30;

/// The smallest nonzero coordinate magnitude accepted (see the module documentation).
pub const MIN_COORDINATE: f64 = 1e-30;
