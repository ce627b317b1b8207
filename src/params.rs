//! What a reconstruction is asked to do: [`Params`], checked by [`Params::validate`] before any
//! work.
#![warn(missing_docs)]

use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::alpha_search::{Alpha0, Criterion, LocalOptions};
use crate::limits::{Limits, DEFAULT_MAX_POINTS};
use crate::pipeline::Search;
use crate::selection::{Selection, SelectionParamsError};
use crate::triangulation::Backend;

/// How the crown is found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// One alpha for the whole cloud: the alpha shape at the alpha `search` chooses.
    Global {
        /// How alpha is chosen (default: the smallest valid spectrum value).
        search: Search,
        /// What a valid crown must satisfy beyond being closed, manifold and covering.
        criterion: Criterion,
    },
    /// The cells interior at `alpha0`, each defect then repaired where it is
    /// ([`crate::alpha_search::local()`]).
    Local {
        /// `alpha0` and the repair's switches.
        options: LocalOptions,
        /// Also run the global method's exact search, for the report's comparison (costs a
        /// second search; the command line always does it).
        compare_global: bool,
    },
}

impl Method {
    /// The global method with the exact search and the default criterion.
    pub const GLOBAL: Method = Method::Global {
        search: Search::Exact,
        criterion: Criterion {
            single_component: false,
        },
    };

    /// The local method with its default options, without the global comparison.
    pub fn local() -> Method {
        Method::Local {
            options: LocalOptions::default(),
            compare_global: false,
        }
    }
}

impl Default for Method {
    fn default() -> Self {
        Method::GLOBAL
    }
}

/// Every option of either method, flat and unset by default, as a command line or a binding
/// takes them. [`MethodOptions::method`] checks that each option given belongs to the method
/// chosen and builds the [`Method`]: the one rule the command line and the Python package follow.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MethodOptions {
    /// The local method; otherwise the global one.
    pub local: bool,
    /// Global: this alpha, and no search.
    pub alpha: Option<f64>,
    /// Global: the paper's bisection instead of the exact search (the option `search`).
    pub bisect: bool,
    /// Global: a valid crown is one component.
    pub single_component: bool,
    /// Local: the starting radius, instead of [`Alpha0::DEFAULT`]'s rule.
    pub alpha0: Option<f64>,
    /// Local: [`LocalOptions::keep_cavities`].
    pub keep_cavities: bool,
    /// Local: not [`LocalOptions::shrink`].
    pub no_shrink: bool,
    /// Local: [`LocalOptions::carve`].
    pub carve: bool,
    /// Local: also run the global method's exact search, for the report's comparison.
    pub compare_global: bool,
}

/// An option given with the method it does not belong to ([`MethodOptions::method`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{option} applies to the {method} method")]
pub struct MisplacedOption {
    /// The option, by its field name in [`MethodOptions`] (`search` for `bisect`).
    pub option: &'static str,
    /// The method it belongs to: `global` or `local`.
    pub method: &'static str,
}

impl MethodOptions {
    /// The method these options name.
    ///
    /// # Errors
    /// [`MisplacedOption`] for the first option given that belongs to the other method.
    ///
    /// ```
    /// use crownshape::{MethodOptions, Method};
    /// let local = MethodOptions { local: true, alpha0: Some(0.3), ..MethodOptions::default() };
    /// assert!(matches!(local.method(), Ok(Method::Local { .. })));
    /// let e = MethodOptions { alpha0: Some(0.3), ..MethodOptions::default() }.method();
    /// assert_eq!(e.unwrap_err().to_string(), "alpha0 applies to the local method");
    /// ```
    pub fn method(&self) -> Result<Method, MisplacedOption> {
        let misplaced = |options: &[(bool, &'static str)], method: &'static str| match options
            .iter()
            .find(|(given, _)| *given)
        {
            Some(&(_, option)) => Err(MisplacedOption { option, method }),
            None => Ok(()),
        };
        if self.local {
            misplaced(
                &[
                    (self.alpha.is_some(), "alpha"),
                    (self.bisect, "search"),
                    (self.single_component, "single_component"),
                ],
                "global",
            )?;
            Ok(Method::Local {
                options: LocalOptions {
                    alpha0: self.alpha0.map_or(Alpha0::DEFAULT, Alpha0::Given),
                    keep_cavities: self.keep_cavities,
                    shrink: !self.no_shrink,
                    carve: self.carve,
                    ..LocalOptions::default()
                },
                compare_global: self.compare_global,
            })
        } else {
            misplaced(
                &[
                    (self.alpha0.is_some(), "alpha0"),
                    (self.keep_cavities, "keep_cavities"),
                    (self.no_shrink, "no_shrink"),
                    (self.carve, "carve"),
                ],
                "local",
            )?;
            let search = match (self.alpha, self.bisect) {
                (Some(alpha), _) => Search::Fixed(alpha),
                (None, false) => Search::Exact,
                (None, true) => Search::Bisect,
            };
            Ok(Method::Global {
                search,
                criterion: Criterion {
                    single_component: self.single_component,
                },
            })
        }
    }
}

/// What happens, reported to a [`Params::progress`] callback.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Progress {
    /// A stage begins.
    Started(Stage),
    /// The fraction of the current stage done, in `[0, 1]` (only stages that can tell).
    Fraction(f64),
    /// The stage ends.
    Finished(Stage),
}

/// The stages a reconstruction goes through, in order.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Stage {
    /// Triangulating (and classifying) this many points.
    Triangulate {
        /// The input's points.
        points: usize,
    },
    /// The global method's search for alpha (reports fractions for the exact search).
    Search(Search),
    /// The local method's repair.
    LocalRepair,
    /// The global method's exact search run beside the local one for comparison.
    GlobalComparison,
}

impl Stage {
    /// The stage in words, as the command line's progress shows it.
    pub fn describe(&self) -> String {
        match self {
            Stage::Triangulate { points } => format!("triangulating {points} points"),
            Stage::Search(search) => format!("{} alpha search", search.name()),
            Stage::LocalRepair => "local alpha repair".to_string(),
            Stage::GlobalComparison => "global alpha, for comparison".to_string(),
        }
    }
}

/// A progress callback; it is called from the thread that runs [`crate::reconstruct`].
pub type ProgressFn = Arc<dyn Fn(Progress) + Send + Sync>;

/// A flag another thread raises to stop a reconstruction (a notebook's Ctrl-C, a service's
/// deadline). Clones share the flag. The reconstruction looks at it before it starts and between
/// its stages (after the triangulation, after the search) and then fails with
/// [`crate::Error::Cancelled`]; a stage already running runs to its end, so the wait is at most
/// the longest stage. A forest's trees not yet started fail the same way.
///
/// ```
/// use crownshape::{Cancel, Params};
/// let cancel = Cancel::default();
/// let params = Params { cancel: cancel.clone(), ..Params::default() };
/// cancel.cancel(); // from any thread
/// let cube: Vec<crownshape::DVec3> = (0..8)
///     .map(|i| crownshape::DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2) as f64))
///     .collect();
/// assert!(matches!(
///     crownshape::reconstruct(&cube, &params),
///     Err(crownshape::Error::Cancelled)
/// ));
/// ```
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// Raise the flag: every reconstruction holding it stops at its next check.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether the flag is raised.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Everything a reconstruction can be told. `Params::default()` is the command line's default:
/// the CGAL backend (the pure-Rust one in a build without CGAL), the global method with the
/// exact search, all cores, the point limit of 32-bit cell ids and no memory limit.
///
/// ```
/// use crownshape::{Backend, Method, Params};
/// let params = Params {
///     backend: Backend::Rust,
///     threads: 1,
///     ..Params::default()
/// }
/// .with_method(Method::local());
/// assert!(params.validate().is_ok());
/// ```
#[derive(Clone)]
pub struct Params {
    /// The triangulation backend. Both return the same tetrahedra, so the same crown.
    pub backend: Backend,
    /// Global (one alpha) or local (repaired) crown.
    pub method: Method,
    /// Threads for the whole reconstruction; `0`: the current rayon pool (all cores unless the
    /// caller built a smaller one). Called from a worker of a rayon pool, `1` triangulates
    /// sequentially on that worker, and the few parallel steps share that pool rather than
    /// starting one of their own. The crown does not depend on it.
    pub threads: usize,
    /// Refuse clouds over these limits before triangulating.
    pub limits: Limits,
    /// Compute what only the report names: the interval `[A, B]` (one pass over every face) and
    /// the global crown's `alpha_squared`. Without it [`crate::Report::interval`] and
    /// `alpha_squared` are `None`. Default `true`; the command line turns it off unless
    /// `--report` is given.
    pub report: bool,
    /// Which points make the crown (classes, height range, outliers, crown base).
    pub selection: Selection,
    /// Measure the crown ([`crate::Metrics`]): its projection, diameters and convex hull.
    /// Default `true`.
    pub metrics: bool,
    /// Called as the stages begin, progress and end.
    pub progress: Option<ProgressFn>,
    /// Raised to stop the reconstruction between stages ([`Cancel`]); the default flag is
    /// held by no one else, so it never rises.
    pub cancel: Cancel,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            backend: Backend::default(),
            method: Method::default(),
            threads: 0,
            limits: Limits {
                max_points: Some(DEFAULT_MAX_POINTS),
                max_memory: None,
                memory_is_default: false,
            },
            report: true,
            selection: Selection::default(),
            metrics: true,
            progress: None,
            cancel: Cancel::default(),
        }
    }
}

impl fmt::Debug for Params {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Params")
            .field("backend", &self.backend)
            .field("method", &self.method)
            .field("threads", &self.threads)
            .field("limits", &self.limits)
            .field("report", &self.report)
            .field("selection", &self.selection)
            .field("metrics", &self.metrics)
            .field("progress", &self.progress.as_ref().map(|_| "Fn(Progress)"))
            .field("cancel", &self.cancel.is_cancelled())
            .finish()
    }
}

/// Parameters that cannot be run, found before any work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamsError {
    /// A fixed alpha that is not a positive finite radius.
    #[error("alpha must be a positive finite radius, not {0}")]
    Alpha(f64),
    /// A given `alpha0` that is not a positive finite radius.
    #[error("alpha0 must be a positive finite radius, not {0}")]
    Alpha0(f64),
    /// A rule for `alpha0` whose factor or share is out of range.
    #[error("the alpha0 rule {0:?} needs a positive finite factor and shares in (0, 1]")]
    Alpha0Rule(Alpha0),
    /// A point selection that cannot be run.
    #[error(transparent)]
    Selection(#[from] SelectionParamsError),
    /// Classes given beside points ([`crate::reconstruct_classified`]), not one per point.
    #[error("{points} points but {classes} classes: give one class per point")]
    Classes {
        /// The points given.
        points: usize,
        /// The classes given.
        classes: usize,
    },
}

impl Params {
    /// These parameters with `method`.
    pub fn with_method(mut self, method: Method) -> Params {
        self.method = method;
        self
    }

    /// These parameters with `backend`.
    pub fn with_backend(mut self, backend: Backend) -> Params {
        self.backend = backend;
        self
    }

    /// These parameters with `selection`.
    pub fn with_selection(mut self, selection: Selection) -> Params {
        self.selection = selection;
        self
    }

    /// These parameters with a progress callback.
    pub fn on_progress(mut self, f: impl Fn(Progress) + Send + Sync + 'static) -> Params {
        self.progress = Some(Arc::new(f));
        self
    }

    /// Check what can be checked before any work.
    ///
    /// # Errors
    /// A [`ParamsError`] naming the value.
    pub fn validate(&self) -> Result<(), ParamsError> {
        self.selection.validate()?;
        let radius = |r: f64| r.is_finite() && r > 0.0;
        let share = |q: f64| q > 0.0 && q <= 1.0;
        match self.method {
            Method::Global { search, .. } => match search {
                Search::Fixed(alpha) if !radius(alpha) => Err(ParamsError::Alpha(alpha)),
                Search::Fixed(_) | Search::Exact | Search::Bisect => Ok(()),
            },
            Method::Local { options, .. } => match options.alpha0 {
                Alpha0::Given(r) if !radius(r) => Err(ParamsError::Alpha0(r)),
                Alpha0::Given(_) => Ok(()),
                rule @ (Alpha0::SpacingMultiple(m)
                | Alpha0::Auto {
                    spacing_multiple: m,
                    ..
                }) if !radius(m) => Err(ParamsError::Alpha0Rule(rule)),
                rule @ (Alpha0::Quantile(q)
                | Alpha0::Coverage(q)
                | Alpha0::Auto { coverage: q, .. })
                    if !share(q) =>
                {
                    Err(ParamsError::Alpha0Rule(rule))
                }
                Alpha0::SpacingMultiple(_)
                | Alpha0::Quantile(_)
                | Alpha0::Coverage(_)
                | Alpha0::Auto { .. } => Ok(()),
            },
        }
    }

    /// [`crate::Error::Cancelled`] once [`Params::cancel`] is raised.
    pub(crate) fn check_cancel(&self) -> Result<(), crate::Error> {
        if self.cancel.is_cancelled() {
            Err(crate::Error::Cancelled)
        } else {
            Ok(())
        }
    }

    pub(crate) fn notify(&self, progress: Progress) {
        if let Some(f) = &self.progress {
            f(progress);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_names_the_bad_value() {
        assert!(Params::default().validate().is_ok());
        assert!(Params::default()
            .with_method(Method::local())
            .validate()
            .is_ok());
        let fixed = |alpha| Method::Global {
            search: Search::Fixed(alpha),
            criterion: Criterion::default(),
        };
        assert_eq!(
            Params::default().with_method(fixed(-1.0)).validate(),
            Err(ParamsError::Alpha(-1.0))
        );
        assert!(Params::default()
            .with_method(fixed(f64::NAN))
            .validate()
            .is_err());
        assert!(Params::default().with_method(fixed(0.5)).validate().is_ok());
        let local = |alpha0| Method::Local {
            options: LocalOptions {
                alpha0,
                ..LocalOptions::default()
            },
            compare_global: false,
        };
        assert_eq!(
            Params::default()
                .with_method(local(Alpha0::Given(f64::INFINITY)))
                .validate(),
            Err(ParamsError::Alpha0(f64::INFINITY))
        );
        for bad in [
            Alpha0::Quantile(0.0),
            Alpha0::Coverage(1.5),
            Alpha0::SpacingMultiple(-2.0),
        ] {
            assert_eq!(
                Params::default().with_method(local(bad)).validate(),
                Err(ParamsError::Alpha0Rule(bad))
            );
        }
    }

    #[test]
    fn method_options_belong_to_their_method() {
        let global = MethodOptions::default();
        let local = MethodOptions {
            local: true,
            ..global
        };
        let cases: [(MethodOptions, &str, &str); 7] = [
            (
                MethodOptions {
                    alpha: Some(1.0),
                    ..local
                },
                "alpha",
                "global",
            ),
            (
                MethodOptions {
                    bisect: true,
                    ..local
                },
                "search",
                "global",
            ),
            (
                MethodOptions {
                    single_component: true,
                    ..local
                },
                "single_component",
                "global",
            ),
            (
                MethodOptions {
                    alpha0: Some(1.0),
                    ..global
                },
                "alpha0",
                "local",
            ),
            (
                MethodOptions {
                    keep_cavities: true,
                    ..global
                },
                "keep_cavities",
                "local",
            ),
            (
                MethodOptions {
                    no_shrink: true,
                    ..global
                },
                "no_shrink",
                "local",
            ),
            (
                MethodOptions {
                    carve: true,
                    ..global
                },
                "carve",
                "local",
            ),
        ];
        for (options, option, method) in cases {
            assert_eq!(options.method(), Err(MisplacedOption { option, method }));
        }
        let fixed = MethodOptions {
            alpha: Some(2.0),
            bisect: true,
            single_component: true,
            ..global
        };
        assert_eq!(
            fixed.method(),
            Ok(Method::Global {
                search: Search::Fixed(2.0),
                criterion: Criterion {
                    single_component: true
                },
            })
        );
        let repair = MethodOptions {
            alpha0: Some(0.5),
            no_shrink: true,
            carve: true,
            compare_global: true,
            ..local
        };
        let Ok(Method::Local {
            options,
            compare_global,
        }) = repair.method()
        else {
            panic!("not local: {:?}", repair.method());
        };
        assert_eq!(options.alpha0, Alpha0::Given(0.5));
        assert!(!options.shrink && options.carve && !options.keep_cavities && compare_global);
        assert_eq!(global.method(), Ok(Method::GLOBAL));
    }
}
