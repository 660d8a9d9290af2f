//! One function per subcommand: fields in, output object out.

use crate::error::{from_control, from_estimation, from_linalg, from_plant};
use crate::json::{Fields, complex, quote, rows};
use crate::{CliError, Command, ErrorKind};
use faer::Mat;
use lqg_linalg::{DareParams, LinalgError};
use lqg_plant::{ContinuousStateSpace, Discretization, PlantError};
use serde::Serialize;

/// The output object as one line of JSON, fields in declaration order. Refuses to print
/// a non-finite number, which serde_json would write as `null` (the output has no other
/// place where `null` can appear).
fn render(command: Command, out: &impl Serialize) -> Result<String, CliError> {
    let fail = |why: String| {
        CliError::new(
            ErrorKind::NoAnswer,
            format!("{}: cannot print the result: {why}", command.name()),
        )
    };
    let text = serde_json::to_string(out).map_err(|e| fail(e.to_string()))?;
    if text.contains("null") {
        return Err(fail("it has a non-finite entry".into()));
    }
    Ok(text)
}

/// Largest 1-norm of a matrix handed to the matrix exponential, $2^{500} \approx 3.3 \cdot
/// 10^{150}$. `lqg_linalg::expm` itself copes with any finite input (it reports a
/// non-finite result as an error), but beyond this norm it would square hundreds of
/// times towards an overflow: `e^a` overflows anyway for all but special (nilpotent or
/// skew) matrices of that size, so the command refuses such input as too large, with a
/// message that says so.
const MAX_EXPM_NORM: f64 = 3.273_390_607_896_142e150;

/// The 1-norm (largest absolute column sum) of `m` scaled by `factor`; may be infinite.
fn norm1_scaled(m: faer::MatRef<'_, f64>, factor: f64) -> f64 {
    (0..m.ncols())
        .map(|j| {
            (0..m.nrows())
                .map(|i| (m[(i, j)] * factor).abs())
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

/// `lqg expm`.
pub(crate) fn expm(fields: &Fields) -> Result<String, CliError> {
    #[derive(Serialize)]
    struct Out {
        expm: Vec<Vec<f64>>,
    }
    let cmd = Command::Expm;
    let a = fields.matrix("a")?;
    let norm = norm1_scaled(a.as_ref(), 1.0);
    if !(norm <= MAX_EXPM_NORM) {
        return Err(CliError::input(format!(
            "a: too large: 1-norm {norm:e} exceeds {MAX_EXPM_NORM:e}; the exponential overflows"
        )));
    }
    let e = lqg_linalg::expm(a.as_ref()).map_err(|e| match e {
        LinalgError::NonFinite {
            name: "expm(a)",
            row,
            col,
            value,
        } => CliError::input(format!(
            "a: the exponential overflows: entry ({row}, {col}) of expm(a) is {value}; the entries of a are too large"
        )),
        e => from_linalg(cmd.name(), cmd.fields(), e),
    })?;
    render(
        cmd,
        &Out {
            expm: rows(e.as_ref()),
        },
    )
}

/// `lqg c2d`.
pub(crate) fn c2d(fields: &Fields) -> Result<String, CliError> {
    #[derive(Serialize)]
    struct Out {
        a: Vec<Vec<f64>>,
        b: Vec<Vec<f64>>,
        c: Vec<Vec<f64>>,
        d: Vec<Vec<f64>>,
        dt: f64,
    }
    let cmd = Command::C2d;
    let a = fields.matrix("a")?;
    let b = fields.matrix("b")?;
    let c = fields.optional_matrix("c")?;
    let d = fields.optional_matrix("d")?;
    let dt = fields.number("dt")?;
    let method = match fields.optional_string("method")? {
        None | Some("zoh") => Discretization::ZeroOrderHold,
        Some("foh") => Discretization::FirstOrderHold,
        Some("tustin") => Discretization::Tustin,
        Some(other) => {
            return Err(CliError::input(format!(
                "method: unknown method {}; expected \"zoh\", \"foh\" or \"tustin\"",
                quote(other)
            )));
        }
    };
    if a.nrows() == a.ncols() && a.nrows() == b.nrows() && dt.is_finite() && dt > 0.0 {
        // The exponential is taken of [a b; 0 0] dt (FOH adds an identity block).
        let norm = norm1_scaled(a.as_ref(), dt).max(norm1_scaled(b.as_ref(), dt)) + 1.0;
        if !(norm <= MAX_EXPM_NORM) {
            return Err(CliError::input(format!(
                "a, b, dt: too large: the 1-norm of [a b] dt is {norm:e}, above {MAX_EXPM_NORM:e}; the exponential overflows"
            )));
        }
    }
    // Without `c` the output is the full state.
    let c = c.unwrap_or_else(|| Mat::identity(a.nrows(), a.nrows()));
    let plant_error = |e: PlantError| match e {
        // The exponential is taken of [a b; 0 0] dt (or the FOH block matrix).
        PlantError::Linalg(LinalgError::NonFinite { name, .. })
            if name == "a" || name == "expm(a)" =>
        {
            CliError::input(
                "a, b, dt: the exponential of [a b; 0 0] dt overflows; the entries of a, b or dt are too large",
            )
        }
        e => from_plant(cmd.name(), cmd.fields(), e),
    };
    let sys = ContinuousStateSpace::new(a, b, c, d).map_err(plant_error)?;
    let sys = lqg_plant::c2d(&sys, dt, method).map_err(plant_error)?;
    render(
        cmd,
        &Out {
            a: rows(sys.a()),
            b: rows(sys.b()),
            c: rows(sys.c()),
            d: rows(sys.d()),
            dt: sys.dt(),
        },
    )
}

/// `lqg dare`.
pub(crate) fn dare(fields: &Fields) -> Result<String, CliError> {
    #[derive(Serialize)]
    struct Out {
        x: Vec<Vec<f64>>,
        k: Vec<Vec<f64>>,
        closed_loop_eigenvalues: Vec<[f64; 2]>,
        residual: f64,
    }
    let cmd = Command::Dare;
    let a = fields.matrix("a")?;
    let b = fields.matrix("b")?;
    let q = fields.matrix("q")?;
    let r = fields.matrix("r")?;
    let s = fields.optional_matrix("s")?;
    let sol = lqg_linalg::dare(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        s.as_ref().map(Mat::as_ref),
        &DareParams::default(),
    )
    .map_err(|e| from_linalg(cmd.name(), cmd.fields(), e))?;
    render(
        cmd,
        &Out {
            x: rows(sol.x.as_ref()),
            k: rows(sol.k.as_ref()),
            closed_loop_eigenvalues: complex(&sol.closed_loop_eigenvalues),
            residual: sol.residual,
        },
    )
}

/// `lqg dlqr`.
pub(crate) fn dlqr(fields: &Fields) -> Result<String, CliError> {
    #[derive(Serialize)]
    struct Out {
        k: Vec<Vec<f64>>,
        s: Vec<Vec<f64>>,
        e: Vec<[f64; 2]>,
    }
    let cmd = Command::Dlqr;
    let a = fields.matrix("a")?;
    let b = fields.matrix("b")?;
    let q = fields.matrix("q")?;
    let r = fields.matrix("r")?;
    let n = fields.optional_matrix("n")?;
    let lqr = lqg_control::dlqr(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        n.as_ref().map(Mat::as_ref),
    )
    .map_err(|e| from_control(cmd.name(), cmd.fields(), e))?;
    render(
        cmd,
        &Out {
            k: rows(lqr.k.as_ref()),
            s: rows(lqr.s.as_ref()),
            e: complex(&lqr.e),
        },
    )
}

/// `lqg dlqe`.
pub(crate) fn dlqe(fields: &Fields) -> Result<String, CliError> {
    #[derive(Serialize)]
    struct Out {
        m: Vec<Vec<f64>>,
        p: Vec<Vec<f64>>,
        z: Vec<Vec<f64>>,
        e: Vec<[f64; 2]>,
    }
    let cmd = Command::Dlqe;
    let a = fields.matrix("a")?;
    let g = fields.optional_matrix("g")?;
    let c = fields.matrix("c")?;
    let q = fields.matrix("q")?;
    let r = fields.matrix("r")?;
    let n = fields.optional_matrix("n")?;
    let kf = lqg_estimation::dlqe(
        a.as_ref(),
        g.as_ref().map(Mat::as_ref),
        c.as_ref(),
        q.as_ref(),
        r.as_ref(),
        n.as_ref().map(Mat::as_ref),
    )
    .map_err(|e| from_estimation(cmd.name(), cmd.fields(), e))?;
    render(
        cmd,
        &Out {
            m: rows(kf.filter_gain.as_ref()),
            p: rows(kf.a_priori_covariance.as_ref()),
            z: rows(kf.a_posteriori_covariance.as_ref()),
            e: complex(&kf.estimator_eigenvalues),
        },
    )
}
