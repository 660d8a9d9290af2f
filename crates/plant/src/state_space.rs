//! Validated state-space models, $\dot x = A x + B u,\ y = C x + D u$ (continuous, eq. (3))
//! and $x(k+1) = F x(k) + G u(k),\ y(k) = C x(k) + D u(k)$ (discrete, eq. (9)).

use crate::{PlantError, check, serde_mat};
use faer::{Mat, MatRef};
use serde::{Deserialize, Serialize};

/// The time domain of a model: what "stable" means and how poles are read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeDomain {
    /// $\dot x = A x + B u$: stable when every eigenvalue has $\operatorname{Re}\lambda < 0$.
    Continuous,
    /// $x(k+1) = A x(k) + B u(k)$ with sample time `dt`: stable when every eigenvalue has
    /// $|\lambda| < 1$.
    Discrete {
        /// Sample time in seconds.
        dt: f64,
    },
}

impl TimeDomain {
    /// Whether an eigenvalue is strictly stable in this domain:
    /// $\operatorname{Re}\lambda < 0$ (continuous) or $|\lambda| < 1$ (discrete).
    pub fn is_stable_eigenvalue(self, lambda: faer::c64) -> bool {
        match self {
            TimeDomain::Continuous => lambda.re < 0.0,
            TimeDomain::Discrete { .. } => lambda.norm() < 1.0,
        }
    }
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::ContinuousStateSpace {}
    impl Sealed for super::DiscreteStateSpace {}
}

/// What the structural checks ([`poles`](crate::poles), [`ctrb`](crate::ctrb),
/// [`check_stabilizable`](crate::check_stabilizable), ...) need of a model: its matrices and
/// its time domain. Implemented by [`ContinuousStateSpace`] and [`DiscreteStateSpace`]
/// only (sealed).
pub trait StateSpace: sealed::Sealed {
    /// The state matrix $A$ ($F$ in the paper's discrete model), `states x states`.
    fn a(&self) -> MatRef<'_, f64>;
    /// The input matrix $B$ ($G$ in the paper's discrete model), `states x inputs`.
    fn b(&self) -> MatRef<'_, f64>;
    /// The output matrix $C$, `outputs x states`.
    fn c(&self) -> MatRef<'_, f64>;
    /// The feedthrough matrix $D$, `outputs x inputs`.
    fn d(&self) -> MatRef<'_, f64>;
    /// Continuous, or discrete with its sample time.
    fn domain(&self) -> TimeDomain;
    /// Number of states $n$.
    fn states(&self) -> usize {
        self.a().nrows()
    }
    /// Number of inputs $m$.
    fn inputs(&self) -> usize {
        self.b().ncols()
    }
    /// Number of outputs $p$.
    fn outputs(&self) -> usize {
        self.c().nrows()
    }
}

/// The accessors both model types share: inherent methods (usable without importing
/// [`StateSpace`]) and the [`StateSpace`] implementation forwarding to them.
macro_rules! state_space_accessors {
    ($ty:ident, $a:literal, $b:literal, |$s:ident| $domain:expr) => {
        impl $ty {
            #[doc = concat!("The state matrix ", $a, ", `states x states`.")]
            pub fn a(&self) -> MatRef<'_, f64> {
                self.a.as_ref()
            }
            #[doc = concat!("The input matrix ", $b, ", `states x inputs`.")]
            pub fn b(&self) -> MatRef<'_, f64> {
                self.b.as_ref()
            }
            /// The output matrix $C$, `outputs x states`.
            pub fn c(&self) -> MatRef<'_, f64> {
                self.c.as_ref()
            }
            /// The feedthrough matrix $D$, `outputs x inputs`.
            pub fn d(&self) -> MatRef<'_, f64> {
                self.d.as_ref()
            }
            /// Number of states $n$.
            pub fn states(&self) -> usize {
                self.a.nrows()
            }
            /// Number of inputs $m$.
            pub fn inputs(&self) -> usize {
                self.b.ncols()
            }
            /// Number of outputs $p$.
            pub fn outputs(&self) -> usize {
                self.c.nrows()
            }
        }

        impl StateSpace for $ty {
            fn a(&self) -> MatRef<'_, f64> {
                $ty::a(self)
            }
            fn b(&self) -> MatRef<'_, f64> {
                $ty::b(self)
            }
            fn c(&self) -> MatRef<'_, f64> {
                $ty::c(self)
            }
            fn d(&self) -> MatRef<'_, f64> {
                $ty::d(self)
            }
            fn domain(&self) -> TimeDomain {
                let $s = self;
                $domain
            }
        }
    };
}

/// Validates `a` (n x n), `b` (n x m), `c` (p x n), `d` (p x m); returns `d` (zeros if `None`).
fn validate(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    d: Option<MatRef<'_, f64>>,
) -> Result<Mat<f64>, PlantError> {
    let n = check::square("a", a)?;
    check::shape("b", b, n, b.ncols(), || format!("{n} rows (as a)"))?;
    if b.ncols() == 0 {
        return Err(PlantError::Empty {
            name: "b",
            what: "input",
            rows: b.nrows(),
            cols: 0,
        });
    }
    let m = b.ncols();
    check::shape("c", c, c.nrows(), n, || format!("{n} columns (as a)"))?;
    if c.nrows() == 0 {
        return Err(PlantError::Empty {
            name: "c",
            what: "output",
            rows: 0,
            cols: c.ncols(),
        });
    }
    let p = c.nrows();
    if let Some(d) = d {
        check::shape("d", d, p, m, || {
            format!("{p}x{m} (rows as c, columns as b)")
        })?;
    }
    check::finite("a", a)?;
    check::finite("b", b)?;
    check::finite("c", c)?;
    if let Some(d) = d {
        check::finite("d", d)?;
    }
    Ok(d.map_or_else(|| Mat::zeros(p, m), |d| d.to_owned()))
}

/// A continuous-time linear model $\dot x = A x + B u,\ y = C x + D u$ (paper eq. (3)),
/// validated on construction.
///
/// Corresponds to MATLAB `ss(A, B, C, D)`. The matrices are private: a value of this type
/// always has consistent shapes, at least one state, input and output, and finite entries.
///
/// Serializes as `{"a": [[...], ...], "b": ..., "c": ..., "d": ...}` (arrays of rows);
/// deserialization goes through [`ContinuousStateSpace::new`], so it validates too, and `d`
/// may be omitted or `null` (zeros).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ContinuousRaw")]
pub struct ContinuousStateSpace {
    #[serde(with = "serde_mat")]
    a: Mat<f64>,
    #[serde(with = "serde_mat")]
    b: Mat<f64>,
    #[serde(with = "serde_mat")]
    c: Mat<f64>,
    #[serde(with = "serde_mat")]
    d: Mat<f64>,
}

impl ContinuousStateSpace {
    /// Builds $\dot x = A x + B u,\ y = C x + D u$; `d = None` means $D = 0$.
    ///
    /// # Errors
    ///
    /// - [`PlantError::Empty`] if `a` has no entries (no state), `b` no columns (no input)
    ///   or `c` no rows (no output).
    /// - [`PlantError::Dimension`] naming the first of `a`, `b`, `c`, `d` whose shape does
    ///   not fit: `a` must be square (n x n), `b` n x m, `c` p x n, `d` p x m.
    /// - [`PlantError::NonFinite`] naming the matrix and the first entry that is NaN or
    ///   infinite.
    ///
    /// # Example
    ///
    /// ```
    /// use faer::mat;
    /// use lqg_plant::{ContinuousStateSpace, PlantError};
    ///
    /// // The double integrator, position measured.
    /// let sys = ContinuousStateSpace::new(
    ///     mat![[0.0, 1.0], [0.0, 0.0]], mat![[0.0], [1.0]], mat![[1.0, 0.0]], None)?;
    /// assert_eq!((sys.states(), sys.inputs(), sys.outputs()), (2, 1, 1));
    /// assert_eq!(sys.d()[(0, 0)], 0.0);
    ///
    /// let bad = ContinuousStateSpace::new(
    ///     mat![[0.0, 1.0], [0.0, 0.0]], mat![[1.0]], mat![[1.0, 0.0]], None);
    /// assert!(matches!(bad, Err(PlantError::Dimension { name: "b", .. })));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(
        a: Mat<f64>,
        b: Mat<f64>,
        c: Mat<f64>,
        d: Option<Mat<f64>>,
    ) -> Result<Self, PlantError> {
        let d = validate(
            a.as_ref(),
            b.as_ref(),
            c.as_ref(),
            d.as_ref().map(Mat::as_ref),
        )?;
        Ok(Self { a, b, c, d })
    }
}

state_space_accessors!(ContinuousStateSpace, "$A$", "$B$", |_s| {
    TimeDomain::Continuous
});

/// A discrete-time linear model $x(k+1) = A x(k) + B u(k),\ y(k) = C x(k) + D u(k)$ with
/// sample time `dt` (paper eq. (9) without the noise terms, $A = F$, $B = G$), validated on
/// construction.
///
/// Corresponds to MATLAB `ss(A, B, C, D, Ts)`. A value of this type always has consistent
/// shapes, at least one state, input and output, finite entries and a positive, finite
/// sample time.
///
/// Serializes as `{"a": ..., "b": ..., "c": ..., "d": ..., "dt": 0.4}`; deserialization
/// goes through [`DiscreteStateSpace::new`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "DiscreteRaw")]
pub struct DiscreteStateSpace {
    #[serde(with = "serde_mat")]
    a: Mat<f64>,
    #[serde(with = "serde_mat")]
    b: Mat<f64>,
    #[serde(with = "serde_mat")]
    c: Mat<f64>,
    #[serde(with = "serde_mat")]
    d: Mat<f64>,
    dt: f64,
}

impl DiscreteStateSpace {
    /// Builds $x(k+1) = A x(k) + B u(k),\ y(k) = C x(k) + D u(k)$ with sample time `dt`
    /// seconds; `d = None` means $D = 0$.
    ///
    /// # Errors
    ///
    /// As [`ContinuousStateSpace::new`], and [`PlantError::SampleTime`] (named `dt`) if `dt`
    /// is not positive and finite.
    ///
    /// # Example
    ///
    /// ```
    /// use faer::mat;
    /// use lqg_plant::{DiscreteStateSpace, PlantError};
    ///
    /// let sys = DiscreteStateSpace::new(mat![[0.5]], mat![[1.0]], mat![[1.0]], None, 0.1)?;
    /// assert_eq!(sys.dt(), 0.1);
    /// let bad = DiscreteStateSpace::new(mat![[0.5]], mat![[1.0]], mat![[1.0]], None, 0.0);
    /// assert!(matches!(bad, Err(PlantError::SampleTime { name: "dt", .. })));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(
        a: Mat<f64>,
        b: Mat<f64>,
        c: Mat<f64>,
        d: Option<Mat<f64>>,
        dt: f64,
    ) -> Result<Self, PlantError> {
        let d = validate(
            a.as_ref(),
            b.as_ref(),
            c.as_ref(),
            d.as_ref().map(Mat::as_ref),
        )?;
        check::sample_time("dt", dt)?;
        Ok(Self { a, b, c, d, dt })
    }

    /// The sample time in seconds (the paper's $h$).
    pub fn dt(&self) -> f64 {
        self.dt
    }
}

state_space_accessors!(
    DiscreteStateSpace,
    "$A$ (the paper's $F$)",
    "$B$ (the paper's $G$)",
    |s| TimeDomain::Discrete { dt: s.dt }
);

/// The unvalidated serde form of [`ContinuousStateSpace`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ContinuousRaw {
    #[serde(with = "serde_mat")]
    a: Mat<f64>,
    #[serde(with = "serde_mat")]
    b: Mat<f64>,
    #[serde(with = "serde_mat")]
    c: Mat<f64>,
    #[serde(default, deserialize_with = "serde_mat::option::deserialize")]
    d: Option<Mat<f64>>,
}

impl TryFrom<ContinuousRaw> for ContinuousStateSpace {
    type Error = PlantError;
    fn try_from(raw: ContinuousRaw) -> Result<Self, PlantError> {
        Self::new(raw.a, raw.b, raw.c, raw.d)
    }
}

/// The unvalidated serde form of [`DiscreteStateSpace`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DiscreteRaw {
    #[serde(with = "serde_mat")]
    a: Mat<f64>,
    #[serde(with = "serde_mat")]
    b: Mat<f64>,
    #[serde(with = "serde_mat")]
    c: Mat<f64>,
    #[serde(default, deserialize_with = "serde_mat::option::deserialize")]
    d: Option<Mat<f64>>,
    dt: f64,
}

impl TryFrom<DiscreteRaw> for DiscreteStateSpace {
    type Error = PlantError;
    fn try_from(raw: DiscreteRaw) -> Result<Self, PlantError> {
        Self::new(raw.a, raw.b, raw.c, raw.d, raw.dt)
    }
}
