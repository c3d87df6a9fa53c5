//! `[references.trajectory]`: validation into a [`Trajectory`] and printing.

use super::error::ScenarioError;
use super::print::{fmt_value, Out};
use super::resolve::REFERENCE_MAX;
use super::schema::{TrajectorySpec, YawSpec};
use crate::trajectory::{Shape, Trajectory, TrajectoryError, Yaw};

const KEY: &str = "references.trajectory";

fn yaw(y: &YawSpec) -> Yaw {
    match y {
        YawSpec::Constant { value } => Yaw::Constant(*value),
        YawSpec::Velocity => Yaw::Velocity,
    }
}

/// Every coordinate within the controller's input range (the runner would stop at the first
/// non-finite reference, but a coordinate of 1e300 would overflow the position loop first).
fn in_range(field: String, p: &[f64; 3], errs: &mut Vec<ScenarioError>) {
    for (j, v) in p.iter().enumerate() {
        if v.is_finite() && v.abs() > REFERENCE_MAX {
            errs.push(ScenarioError::value(
                format!("{KEY}.{field}[{j}]"),
                format!("{v:e}"),
                format!("within ±{REFERENCE_MAX:e}, the controller's input range"),
            ));
        }
    }
}

/// Samples of the range check over the run (plus points inside every min-jerk segment).
const RANGE_SAMPLES: usize = 2000;

/// Validate and build; the first problem of the trajectory is reported with its key path.
/// `duration` \[s\] is the run's, over which the values and derivatives are sampled against the
/// controller's input range.
pub(super) fn resolve(
    t: &TrajectorySpec,
    duration: f64,
    errs: &mut Vec<ScenarioError>,
) -> Option<Trajectory> {
    let n0 = errs.len();
    let built: Result<Trajectory, TrajectoryError> = match t {
        TrajectorySpec::Hover { position, yaw: y } => {
            in_range("position".into(), position, errs);
            Trajectory::new(
                Shape::Hover {
                    position: *position,
                },
                yaw(y),
            )
        }
        TrajectorySpec::Steps { steps, yaw: y } => {
            for (i, s) in steps.iter().enumerate() {
                in_range(format!("steps[{i}].position"), &s.position, errs);
            }
            Trajectory::new(
                Shape::Steps {
                    steps: steps.iter().map(|s| (s.t, s.position)).collect(),
                },
                yaw(y),
            )
        }
        TrajectorySpec::Quintic {
            from,
            to,
            t0,
            duration,
            yaw: y,
        } => {
            in_range("from".into(), from, errs);
            in_range("to".into(), to, errs);
            Trajectory::new(
                Shape::Quintic {
                    from: *from,
                    to: *to,
                    t0: *t0,
                    duration: *duration,
                },
                yaw(y),
            )
        }
        TrajectorySpec::Circle {
            center,
            radius,
            period,
            phase,
            clockwise,
            ramp,
            yaw: y,
        } => {
            in_range("center".into(), center, errs);
            scale_in_range("radius", *radius, *period, errs);
            Trajectory::circle(*center, *radius, *period, *phase, *clockwise, *ramp, yaw(y))
        }
        TrajectorySpec::FigureEight {
            center,
            a,
            b,
            period,
            ramp,
            yaw: y,
        } => {
            in_range("center".into(), center, errs);
            scale_in_range("a", *a, *period, errs);
            scale_in_range("b", *b, *period, errs);
            Trajectory::figure_eight(*center, *a, *b, *period, *ramp, yaw(y))
        }
        TrajectorySpec::MinJerk {
            waypoints,
            times,
            yaw: y,
        } => {
            for (i, w) in waypoints.iter().enumerate() {
                in_range(format!("waypoints[{i}]"), w, errs);
            }
            Trajectory::min_jerk(waypoints, times, yaw(y))
        }
    };
    match built {
        Ok(t) if errs.len() == n0 => {
            let ok = sampled_in_range(&t, duration, errs);
            ok.then_some(t)
        }
        Ok(_) => None,
        Err(e) => {
            errs.push(ScenarioError::value(
                format!("{KEY}.{}", e.field),
                e.value,
                e.allowed,
            ));
            None
        }
    }
}

/// Every value and derivative of the trajectory (and of ψ_d) at sampled times within the
/// controller's input range: catches what the per-field checks cannot, for example a ramp or
/// a min-jerk segment so short that the accelerations overflow.
fn sampled_in_range(t: &Trajectory, duration: f64, errs: &mut Vec<ScenarioError>) -> bool {
    let end = if duration.is_finite() && duration > 0.0 {
        duration
    } else {
        0.0
    };
    // Also at eight points inside every min-jerk segment and inside the ramp, however short.
    let knots: Vec<f64> = match t.shape() {
        Shape::MinJerk(m) => m.times().to_vec(),
        Shape::Circle { timing, .. } | Shape::FigureEight { timing, .. } => vec![0.0, timing.ramp],
        _ => Vec::new(),
    };
    let inside = knots
        .windows(2)
        .flat_map(|w| (0..8).map(move |j| w[0] + (w[1] - w[0]) * (j as f64 + 0.5) / 8.0));
    let grid = (0..=RANGE_SAMPLES).map(|i| end * i as f64 / RANGE_SAMPLES as f64);
    for time in grid.chain(inside) {
        let [x, y, z] = t.position(time);
        let psi = t.yaw_at(time);
        let worst = [x, y, z, psi]
            .iter()
            .flat_map(|r| [r.r, r.rd, r.rdd])
            .fold(0.0f64, |m, v| {
                if v.is_finite() {
                    m.max(v.abs())
                } else {
                    f64::INFINITY
                }
            });
        if worst > REFERENCE_MAX {
            errs.push(ScenarioError::new(
                KEY,
                format!(
                    "{KEY}: a value or derivative of the trajectory reaches {worst:e} at t = {time} s, which is not allowed (must be <= {REFERENCE_MAX:e}, the controller's input range)"
                ),
            ));
            return false;
        }
    }
    true
}

/// Size L and period P of a periodic shape: L and the steady speed L·ω and acceleration L·ω²
/// (ω = 2π/P) within the controller's input range.
fn scale_in_range(field: &str, l: f64, period: f64, errs: &mut Vec<ScenarioError>) {
    if !(l.is_finite() && period.is_finite() && period > 0.0) {
        return; // reported by the constructor
    }
    let w = std::f64::consts::TAU / period;
    if l.abs() > REFERENCE_MAX || l * w > REFERENCE_MAX || l * w * w > REFERENCE_MAX {
        errs.push(ScenarioError::value(
            format!("{KEY}.{field}"),
            format!("{l}"),
            format!(
                "such that it, the speed {field}·ω = {:e} and the acceleration {field}·ω² = {:e} are <= {REFERENCE_MAX:e}, the controller's input range (ω = 2π/period)",
                l * w,
                l * w * w
            ),
        ));
    }
}

/// Every trajectory field, in the order of the schema.
const ORDER: &[&str] = &[
    "position",
    "steps",
    "from",
    "to",
    "t0",
    "duration",
    "center",
    "radius",
    "a",
    "b",
    "period",
    "phase",
    "clockwise",
    "ramp",
    "waypoints",
    "times",
    "yaw",
];

/// Unit and meaning of each trajectory field, for the printed file.
fn field_doc(key: &str) -> &'static str {
    match key {
        "position" => "[m] [x, y, z].",
        "steps" => "Set-points [{ t [s], position [m] }, …]: strictly increasing t, the first >= 0; derivatives 0.",
        "from" => "[m] start [x, y, z].",
        "to" => "[m] end [x, y, z].",
        "t0" => "[s] start time of the move.",
        "duration" => "[s] duration of the move (> 0).",
        "center" => "[m] centre [x, y, z].",
        "radius" => "[m] radius (> 0).",
        "period" => "[s] period (> 0).",
        "phase" => "[rad] angle of the start point from the centre.",
        "clockwise" => "Clockwise seen from +z (false: counter-clockwise).",
        "ramp" => "[s] smooth ramp-up of the angular rate (0: none; > 0: starts at rest).",
        "a" => "[m] x amplitude: x = cx + a·sin Θ (> 0).",
        "b" => "[m] y parameter: y = cy + (b/2)·sin 2Θ (> 0).",
        "waypoints" => "[m] waypoints [[x, y, z], …] (2 to 100).",
        "times" => "[s] one time per waypoint, strictly increasing, the first >= 0.",
        "yaw" => "ψ_d: { kind = \"constant\", value [rad] } | \"velocity\" (along the horizontal velocity, unwrapped).",
        _ => "",
    }
}

const KINDS_DOC: &str = "A trajectory: supplies x_d, y_d, z_d and ψ_d (the position loop (44) φ_d and θ_d); then\n\
references.z, phi, theta, psi and position must be absent. kind = \"hover\" | \"steps\" | \"quintic\"\n\
| \"circle\" | \"figure_eight\" | \"min_jerk\" (see docs/scenarios.md).";

/// Print the `[references.trajectory]` section (commented out when absent).
pub(super) fn print(t: Option<&TrajectorySpec>, o: &mut Out) {
    let Some(t) = t else {
        o.section(
            "[references.trajectory]",
            &format!("{KINDS_DOC} Absent in this scenario."),
            false,
        );
        return;
    };
    o.section("[references.trajectory]", KINDS_DOC, true);
    let v = toml::Value::try_from(t).expect("trajectories are representable in TOML");
    let table = v.as_table().expect("a tagged enum serialises to a table");
    if let Some(k) = table.get("kind") {
        o.kv("kind", &fmt_value(k), "Kind of trajectory.", true);
    }
    // In the schema's order (the serialised table is sorted by key).
    for k in ORDER {
        if let Some(x) = table.get(*k) {
            o.kv(k, &fmt_value(x), field_doc(k), true);
        }
    }
    debug_assert!(table
        .keys()
        .all(|k| k == "kind" || ORDER.contains(&k.as_str())));
}
