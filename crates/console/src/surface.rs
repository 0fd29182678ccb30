//! The controllers and their fuzzy systems, and control surfaces: the grid `absbench fis surface`
//! evaluates (two inputs across their ranges, the other inputs at their midpoints, one output).

use absbench_control::shipped;
use absbench_fuzzy::Fis;
use serde_json::{Value, json};

use crate::error::{ApiError, ApiResult, ProblemOut};

/// Largest grid side.
pub const MAX_GRID: usize = 400;

/// Default grid side.
pub const DEFAULT_GRID: usize = 41;

/// `(kind, description, [(role, file name, text)])` of a controller.
pub type Controller = (
    &'static str,
    &'static str,
    Vec<(&'static str, &'static str, &'static str)>,
);

/// Every controller.
#[must_use]
pub fn controllers() -> Vec<Controller> {
    let paper = vec![
        (
            "road-type",
            shipped::ROAD_TYPE_FIS_NAME,
            shipped::ROAD_TYPE_FIS,
        ),
        (
            "pressure",
            shipped::PRESSURE_FIS_NAME,
            shipped::PRESSURE_FIS,
        ),
        (
            "road-type-slope",
            shipped::ROAD_TYPE_SLOPE_FIS_NAME,
            shipped::ROAD_TYPE_SLOPE_FIS,
        ),
    ];
    let tuned = vec![
        (
            "road-type",
            shipped::TUNED_ROAD_TYPE_FIS_NAME,
            shipped::TUNED_ROAD_TYPE_FIS,
        ),
        (
            "pressure",
            shipped::TUNED_PRESSURE_FIS_NAME,
            shipped::TUNED_PRESSURE_FIS,
        ),
    ];
    vec![
        (
            "none",
            "no ABS: the driver's demand passes straight to the valve",
            vec![],
        ),
        (
            "paper-fuzzy",
            "the paper's fuzzy ABS: a road-type system estimates the surface, its slip target sets the pressure through a second fuzzy system (road-type-slope: the slope-based road input)",
            paper,
        ),
        (
            "bang-bang",
            "a two-level slip threshold controller (a baseline)",
            vec![],
        ),
        (
            "pi",
            "a PI controller on the slip error around a fixed target (a baseline)",
            vec![],
        ),
        (
            "bosch",
            "a wheel-deceleration phase controller in the manner of production ABS (a baseline)",
            vec![],
        ),
        (
            "oracle",
            "knows the true peak slip of the surface (an upper bound, not realisable)",
            vec![],
        ),
        (
            "fuzzy-tuned",
            "the paper's controller with the tuned membership functions",
            tuned,
        ),
    ]
}

fn variables(v: &[absbench_fuzzy::Variable]) -> Vec<Value> {
    v.iter()
        .map(|x| json!({"name": x.name, "range": x.range, "terms": x.terms.iter().map(|t| t.name.clone()).collect::<Vec<_>>()}))
        .collect()
}

/// `GET /api/controllers`.
#[must_use]
pub fn controllers_json() -> Value {
    let list: Vec<Value> = controllers()
        .into_iter()
        .map(|(kind, description, fis)| {
            let fis: Vec<Value> = fis
                .into_iter()
                .filter_map(|(role, file, text)| {
                    let f = Fis::parse(text).ok()?;
                    Some(json!({
                        "role": role,
                        "name": f.name(),
                        "file": file,
                        "inputs": variables(f.inputs()),
                        "outputs": variables(f.outputs()),
                    }))
                })
                .collect();
            json!({"kind": kind, "description": description, "fis": fis})
        })
        .collect();
    Value::Array(list)
}

/// The shipped system of `kind` in `role`.
///
/// # Errors
/// 404 naming what exists.
pub fn shipped_fis(kind: &str, role: &str) -> ApiResult<Fis> {
    let all = controllers();
    let Some((_, _, fis)) = all.iter().find(|(k, _, _)| *k == kind) else {
        let kinds: Vec<&str> = all.iter().map(|(k, _, _)| *k).collect();
        return Err(ApiError::not_found(format!(
            "unknown controller `{}` (known: {})",
            kind.chars().take(60).collect::<String>(),
            kinds.join(", ")
        )));
    };
    let Some((_, _, text)) = fis.iter().find(|(r, _, _)| *r == role) else {
        let roles: Vec<&str> = fis.iter().map(|(r, _, _)| *r).collect();
        return Err(ApiError::not_found(format!(
            "controller `{kind}` has no fuzzy system `{}` (it has: {})",
            role.chars().take(60).collect::<String>(),
            if roles.is_empty() {
                "none".to_owned()
            } else {
                roles.join(", ")
            }
        )));
    };
    Fis::parse(text).map_err(|e| ApiError::internal(format!("shipped {kind}/{role}: {e}")))
}

/// A user's `.fis` text parsed, or 422 with the line.
///
/// # Errors
/// 422 with the problem at its line.
pub fn user_fis(text: &str) -> ApiResult<Fis> {
    Fis::parse(text).map_err(|e| {
        let line = e.line().unwrap_or(0);
        ApiError::unprocessable(
            format!("the .fis text is invalid: {e}"),
            vec![ProblemOut::error(line, 0, e.to_string())],
        )
    })
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            if k + 1 == n {
                b
            } else {
                a + (b - a) * k as f64 / (n - 1) as f64
            }
        })
        .collect()
}

/// The surface of output `out` over inputs `x` and `y` (0-based) on an `n`×`n` grid: `z[i][j]`
/// at `x[i]`, `y[j]`.
///
/// # Errors
/// 400 naming the bad index or grid.
pub fn surface(fis: &Fis, x: usize, y: usize, out: usize, n: usize) -> ApiResult<Value> {
    let (ni, no) = (fis.inputs().len(), fis.outputs().len());
    if ni < 2 {
        return Err(ApiError::bad_request(format!(
            "a surface needs at least 2 inputs, the system has {ni}"
        )));
    }
    if x >= ni || y >= ni || x == y {
        return Err(ApiError::bad_request(format!(
            "x = {x}, y = {y}: need two different inputs in 0..{ni}"
        )));
    }
    if out >= no {
        return Err(ApiError::bad_request(format!(
            "output = {out}: the system has {no} output(s)"
        )));
    }
    if !(2..=MAX_GRID).contains(&n) {
        return Err(ApiError::bad_request(format!(
            "n = {n}: must be in 2..={MAX_GRID}"
        )));
    }
    let (vx, vy, vz) = (&fis.inputs()[x], &fis.inputs()[y], &fis.outputs()[out]);
    let xs = linspace(vx.range[0], vx.range[1], n);
    let ys = linspace(vy.range[0], vy.range[1], n);
    let mut inputs: Vec<f64> = fis
        .inputs()
        .iter()
        .map(absbench_fuzzy::Variable::midpoint)
        .collect();
    let mut scratch = fis.scratch();
    let mut o = vec![0.0; no];
    let mut z = Vec::with_capacity(n);
    for &a in &xs {
        let mut row = Vec::with_capacity(n);
        for &b in &ys {
            inputs[x] = a;
            inputs[y] = b;
            fis.eval_into(&inputs, &mut scratch, &mut o);
            row.push(o[out]);
        }
        z.push(row);
    }
    Ok(json!({
        "x_name": vx.name, "y_name": vy.name, "z_name": vz.name,
        "x": xs, "y": ys, "z": z,
    }))
}
