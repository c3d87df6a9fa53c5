//! Trajectories (issue 8): derivatives against finite differences, the geometry of circles
//! and figure-eights, the minimum-jerk spline's interpolation, smoothness, rest ends and
//! optimality, scenario files (print round trip), and a closed-loop circle.
// Expected values use std's (the C library's) functions: independent of the libm the crate
// uses by policy (clippy.toml), which is the point of an expected value.
#![allow(clippy::disallowed_methods)]
// Index loops mirror the axis and knot subscripts of the formulas.
#![allow(clippy::needless_range_loop)]

mod common;
use common::*;
use pmabc_core::control::Ref3;
use pmabc_sim::scenario::{load, Overrides, PrintStyle};
use pmabc_sim::trajectory::{MinJerk, Shape, Trajectory, Yaw};
use std::f64::consts::{PI, TAU};

/// Step [s] of the fourth-order central difference
/// f′ ≈ (−f(t+2h) + 8f(t+h) − 8f(t−h) + f(t−2h))/(12h): truncation error h⁴·|f⁽⁵⁾|/30 ≈
/// 3e-15·|f⁽⁵⁾| and rounding error ≈ 1.5ε·|f|/h ≈ 3e-12·|f|, both far below [`FD_TOL`] even
/// where the min-jerk heading's higher derivatives grow near the rest ends.
const H: f64 = 1e-4;

/// The fourth-order central difference of `f` at `t`.
fn fd(f: impl Fn(f64) -> f64, t: f64) -> f64 {
    (-f(t + 2.0 * H) + 8.0 * f(t + H) - 8.0 * f(t - H) + f(t - 2.0 * H)) / (12.0 * H)
}
/// Tolerance of a derivative against its central difference, relative to max(1, |value|).
const FD_TOL: f64 = 1e-6;

fn all_shapes() -> Vec<(&'static str, Trajectory)> {
    let wp = [
        [0.0, 0.0, 0.0],
        [1.0, 0.5, 0.2],
        [1.5, -0.5, 0.4],
        [0.0, -1.0, 0.0],
    ];
    vec![
        ("hover", Trajectory::hover([1.0, -2.0, 3.0], 0.3).unwrap()),
        (
            "steps",
            Trajectory::new(
                Shape::Steps {
                    steps: vec![(0.0, [0.0, 0.0, 1.0]), (2.0, [1.0, 2.0, 1.5])],
                },
                Yaw::Constant(0.0),
            )
            .unwrap(),
        ),
        (
            "quintic",
            Trajectory::new(
                Shape::Quintic {
                    from: [0.0, 0.0, 0.0],
                    to: [1.0, -2.0, 0.5],
                    t0: 0.5,
                    duration: 3.0,
                },
                Yaw::Velocity,
            )
            .unwrap(),
        ),
        (
            "circle",
            Trajectory::circle([0.5, 0.0, 1.0], 1.0, 8.0, 0.3, false, 2.0, Yaw::Velocity).unwrap(),
        ),
        (
            "circle_cw_no_ramp",
            Trajectory::circle([0.0; 3], 2.0, 5.0, 0.0, true, 0.0, Yaw::Velocity).unwrap(),
        ),
        (
            "figure_eight",
            Trajectory::figure_eight([0.0, 0.0, 1.0], 1.5, 1.0, 10.0, 3.0, Yaw::Velocity).unwrap(),
        ),
        (
            "min_jerk",
            Trajectory::min_jerk(&wp, &[0.0, 1.5, 3.0, 5.0], Yaw::Velocity).unwrap(),
        ),
    ]
}

fn fd_ok(what: &str, got: f64, fd: f64) -> Result<(), String> {
    if (got - fd).abs() <= FD_TOL * got.abs().max(1.0) {
        Ok(())
    } else {
        Err(format!("{what}: analytic {got}, finite difference {fd}"))
    }
}

#[test]
fn velocity_and_acceleration_are_the_finite_differences_of_position_and_velocity() {
    let mut bad = Vec::new();
    for (name, tr) in all_shapes() {
        // Times inside segments, at the ramp end and past it, and between knots.
        for i in 1..=200 {
            let t = i as f64 * 0.0513;
            if name == "steps" && (t - 2.0).abs() <= 2.0 * H {
                continue; // the jump itself
            }
            let p = tr.position(t);
            for k in 0..3 {
                let fd_v = fd(|s| tr.position(s)[k].r, t);
                let fd_a = fd(|s| tr.position(s)[k].rd, t);
                bad.extend(fd_ok(&format!("{name} axis {k} v at {t}"), p[k].rd, fd_v).err());
                bad.extend(fd_ok(&format!("{name} axis {k} a at {t}"), p[k].rdd, fd_a).err());
            }
            let y = tr.yaw_at(t);
            let fd_r = fd(|s| tr.yaw_at(s).r, t);
            let fd_a = fd(|s| tr.yaw_at(s).rd, t);
            bad.extend(fd_ok(&format!("{name} yaw rate at {t}"), y.rd, fd_r).err());
            bad.extend(fd_ok(&format!("{name} yaw acc at {t}"), y.rdd, fd_a).err());
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn hover_and_steps_are_exact() {
    let h = Trajectory::hover([1.0, -2.0, 3.0], 0.3).unwrap();
    for t in [0.0, 1.0, 1e6] {
        let r = h.eval(t);
        let [x, y] = r.xy.unwrap();
        assert_eq!(
            (x, y, r.z, r.psi),
            (
                Ref3::hold(1.0),
                Ref3::hold(-2.0),
                Ref3::hold(3.0),
                Ref3::hold(0.3)
            )
        );
    }
    let s = Trajectory::new(
        Shape::Steps {
            steps: vec![
                (1.0, [0.0, 0.0, 1.0]),
                (2.0, [1.0, 2.0, 1.5]),
                (4.0, [-1.0, 0.0, 0.0]),
            ],
        },
        Yaw::Constant(-0.5),
    )
    .unwrap();
    // Before the first step: the first set-point; from each t_i on (inclusive): set-point i.
    for (t, want) in [
        (0.0, [0.0, 0.0, 1.0]),
        (1.0, [0.0, 0.0, 1.0]),
        (1.999_999, [0.0, 0.0, 1.0]),
        (2.0, [1.0, 2.0, 1.5]),
        (3.9, [1.0, 2.0, 1.5]),
        (4.0, [-1.0, 0.0, 0.0]),
        (100.0, [-1.0, 0.0, 0.0]),
    ] {
        let p = s.position(t);
        assert_eq!(p, want.map(Ref3::hold), "t = {t}");
        assert_eq!(s.yaw_at(t), Ref3::hold(-0.5));
    }
}

#[test]
fn quintic_moves_rest_to_rest_and_points_along_the_move() {
    let q = Trajectory::new(
        Shape::Quintic {
            from: [0.0, 0.0, 0.0],
            to: [1.0, -2.0, 0.5],
            t0: 0.5,
            duration: 3.0,
        },
        Yaw::Velocity,
    )
    .unwrap();
    // s(1/2) = 1/2 by symmetry of 10τ³ − 15τ⁴ + 6τ⁵; rest at both ends.
    let mid = q.position(2.0);
    assert!((mid[0].r - 0.5).abs() < 1e-15 && (mid[1].r + 1.0).abs() < 1e-15);
    for t in [0.5, 3.5] {
        assert!(q.position(t).iter().all(|a| a.rd == 0.0 && a.rdd == 0.0));
    }
    // The peak speed of s is s′(1/2) = 15/8, so |v| = 15/8·|Δ|/T.
    let v = mid.map(|a| a.rd);
    let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    assert!((speed - 15.0 / 8.0 * 5.25f64.sqrt() / 3.0).abs() < 1e-12);
    assert_eq!(q.yaw_at(2.0), Ref3::hold((-2.0f64).atan2(1.0)));
}

#[test]
fn circle_radius_and_period_are_exact_and_the_ramp_starts_at_rest() {
    let (c, r, period, ramp) = ([0.5, -1.0, 2.0], 1.5, 8.0, 2.0);
    let tr = Trajectory::circle(c, r, period, 0.3, false, ramp, Yaw::Constant(0.0)).unwrap();
    let w = TAU / period;
    for i in 0..400 {
        let t = i as f64 * 0.037;
        let p = tr.position(t);
        let d = (p[0].r - c[0]).hypot(p[1].r - c[1]);
        assert!((d - r).abs() < 1e-12, "radius {d} at {t}");
        assert_eq!(p[2], Ref3::hold(c[2]));
        if t >= ramp {
            // Steady: speed R·ω, centripetal acceleration R·ω², and one turn per period.
            let speed = p[0].rd.hypot(p[1].rd);
            let acc = p[0].rdd.hypot(p[1].rdd);
            assert!((speed - r * w).abs() < 1e-12 && (acc - r * w * w).abs() < 1e-12);
            let q = tr.position(t + period);
            assert!((q[0].r - p[0].r).abs() < 1e-12 && (q[1].r - p[1].r).abs() < 1e-12);
        }
    }
    // At t = 0: at the start point centre + R(cos 0.3, sin 0.3), at rest.
    let p0 = tr.position(0.0);
    assert!((p0[0].r - (c[0] + r * 0.3f64.cos())).abs() < 1e-15);
    assert!((p0[1].r - (c[1] + r * 0.3f64.sin())).abs() < 1e-15);
    assert!(p0.iter().all(|a| a.rd == 0.0 && a.rdd == 0.0));
    // After the ramp the angle lags the un-ramped one by ω·T_r/2 (∫₀¹ s = 1/2): at
    // t = T_r + k·P the angle is 0.3 + ω·T_r/2.
    let p = tr.position(ramp + period);
    let ang = (p[1].r - c[1]).atan2(p[0].r - c[0]);
    assert!((ang - (0.3 + w * ramp / 2.0)).abs() < 1e-12);
    // Velocity and acceleration are continuous across t = 0 and t = T_r (left/right limits).
    for tk in [0.0, ramp] {
        let (a, b) = (tr.position(tk - 1e-9), tr.position(tk + 1e-9));
        for k in 0..2 {
            assert!((a[k].rd - b[k].rd).abs() < 1e-8 && (a[k].rdd - b[k].rdd).abs() < 1e-8);
        }
    }
    // Clockwise (seen from +z) with phase 0 starts moving towards −y.
    let cw = Trajectory::circle([0.0; 3], 1.0, 4.0, 0.0, true, 0.0, Yaw::Constant(0.0)).unwrap();
    assert!((cw.position(0.0)[1].rd + TAU / 4.0).abs() < 1e-12);
}

#[test]
fn figure_eight_crosses_its_centre_every_half_period() {
    let (c, a, b, period) = ([1.0, 2.0, 0.5], 1.5, 1.0, 10.0);
    for ramp in [0.0, 3.0] {
        let tr = Trajectory::figure_eight(c, a, b, period, ramp, Yaw::Constant(0.0)).unwrap();
        // Θ = ω(t − T_r/2) after the ramp; the centre is at Θ = kπ: t = T_r/2 + k·P/2.
        for k in 1..6 {
            let t = ramp / 2.0 + k as f64 * period / 2.0;
            let p = tr.position(t);
            assert!(
                (p[0].r - c[0]).abs() < 1e-12 && (p[1].r - c[1]).abs() < 1e-12,
                "{ramp} {k}"
            );
            // ... with velocity (±a·ω, b·ω): both lobes are entered the same way in y.
            let w = TAU / period;
            assert!((p[0].rd.abs() - a * w).abs() < 1e-12 && (p[1].rd - b * w).abs() < 1e-12);
            // A quarter period later it is at the tip (±a, 0) of a lobe.
            let q = tr.position(t + period / 4.0);
            assert!(((q[0].r - c[0]).abs() - a).abs() < 1e-12 && (q[1].r - c[1]).abs() < 1e-12);
        }
    }
}

/// (cos ψ, sin ψ) is parallel to the horizontal velocity and points the same way.
fn heading_along_velocity(tr: &Trajectory, t: f64) -> bool {
    let p = tr.position(t);
    let (vx, vy) = (p[0].rd, p[1].rd);
    let s = vx.hypot(vy);
    let (sn, cs) = tr.yaw_at(t).r.sin_cos();
    s < 1e-3 || ((vx * sn - vy * cs).abs() < 1e-9 * s.max(1.0) && vx * cs + vy * sn > 0.0)
}

#[test]
fn velocity_yaw_points_along_the_velocity_and_is_unwrapped_continuously() {
    for (name, tr) in all_shapes() {
        if tr.yaw() != Yaw::Velocity {
            continue;
        }
        let n = 20_000;
        let mut prev = tr.yaw_at(0.0).r;
        for i in 1..=n {
            let t = 20.0 * i as f64 / n as f64;
            assert!(heading_along_velocity(&tr, t), "{name} at {t}");
            let y = tr.yaw_at(t).r;
            // 1 ms steps: no heading here turns faster than ~10 rad/s, so a step above
            // 0.05 rad would be a wrap.
            assert!((y - prev).abs() < 0.05, "{name}: jump {prev} -> {y} at {t}");
            prev = y;
        }
    }
    // The figure-eight's two lobes turn opposite ways: the unwrapped heading is periodic.
    let fe = Trajectory::figure_eight([0.0; 3], 1.5, 1.0, 10.0, 0.0, Yaw::Velocity).unwrap();
    for t in [0.3, 2.6, 4.9, 7.1] {
        assert!((fe.yaw_at(t).r - fe.yaw_at(t + 30.0).r).abs() < 1e-9);
    }
    // The circle's heading gains 2π per turn (counter-clockwise).
    let c = Trajectory::circle([0.0; 3], 1.0, 4.0, 0.0, false, 0.0, Yaw::Velocity).unwrap();
    assert!((c.yaw_at(5.0).r - c.yaw_at(1.0).r - TAU).abs() < 1e-12);
    assert!((c.yaw_at(0.0).r - PI / 2.0).abs() < 1e-15);
}

fn waypoints() -> (Vec<[f64; 3]>, Vec<f64>) {
    (
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.5, 0.2],
            [1.5, -0.5, 0.4],
            [0.0, -1.0, 0.0],
            [-0.5, 0.0, 1.0],
        ],
        vec![0.5, 1.5, 3.0, 5.0, 5.8],
    )
}

#[test]
fn min_jerk_interpolates_starts_and_ends_at_rest_and_is_c4() {
    let (wp, times) = waypoints();
    let m = MinJerk::new(&wp, &times).unwrap();
    let ns = times.len() - 1;
    for (i, (w, &t)) in wp.iter().zip(&times).enumerate() {
        let d = m.segment_derivatives(i.min(ns - 1), t);
        for k in 0..3 {
            assert!(
                (d[k][0] - w[k]).abs() < 1e-12,
                "waypoint {i} axis {k}: {}",
                d[k][0]
            );
        }
    }
    let (d0, dn) = (
        m.segment_derivatives(0, times[0]),
        m.segment_derivatives(ns - 1, times[ns]),
    );
    for k in 0..3 {
        for d in [d0[k][1], d0[k][2], dn[k][1], dn[k][2]] {
            assert!(d.abs() < 1e-11, "not at rest: {d}");
        }
    }
    // C⁴: the 1st to 4th derivatives of the left and right quintics agree at every interior
    // knot; the 5th jumps (x⁽⁵⁾ is the free multiplier of the position constraint).
    let mut jump5 = 0.0f64;
    for i in 1..ns {
        let (l, r) = (
            m.segment_derivatives(i - 1, times[i]),
            m.segment_derivatives(i, times[i]),
        );
        for k in 0..3 {
            for d in 0..=4 {
                let scale = l[k][d].abs().max(1.0);
                assert!(
                    (l[k][d] - r[k][d]).abs() < 1e-8 * scale,
                    "knot {i} axis {k} d{d}: {} vs {}",
                    l[k][d],
                    r[k][d]
                );
            }
            jump5 = jump5.max((l[k][5] - r[k][5]).abs());
        }
    }
    assert!(jump5 > 1e-3, "x⁽⁵⁾ does not jump: not a genuine spline");
    // The trajectory holds the end points outside [t₀, t_N].
    let tr = Trajectory::min_jerk(&wp, &times, Yaw::Constant(0.0)).unwrap();
    assert_eq!(tr.position(0.0).map(|a| a.r), wp[0]);
    assert!(tr
        .position(10.0)
        .iter()
        .zip(wp[4])
        .all(|(a, w)| (a.r - w).abs() < 1e-12 && a.rd == 0.0));
}

/// ∫ |x⃛|² over [a, b] of one segment's polynomial, by 5-point Gauss–Legendre (exact for
/// polynomials of degree ≤ 9; x⃛² has degree 4).
fn jerk_cost(m: &MinJerk, seg: usize, a: f64, b: f64) -> f64 {
    let nodes = [
        (0.0, 128.0 / 225.0),
        (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
        (0.906_179_845_938_664, 0.236_926_885_056_189_1),
    ];
    let (mid, half) = ((a + b) / 2.0, (b - a) / 2.0);
    nodes
        .iter()
        .map(|&(x, w)| {
            let d = m.segment_derivatives(seg, mid + half * x);
            w * half * (0..3).map(|k| d[k][3] * d[k][3]).sum::<f64>()
        })
        .sum()
}

#[test]
fn min_jerk_costs_no_more_jerk_than_stopping_at_every_waypoint() {
    let (wp, times) = waypoints();
    let m = MinJerk::new(&wp, &times).unwrap();
    let ns = times.len() - 1;
    let optimum: f64 = (0..ns)
        .map(|i| jerk_cost(&m, i, times[i], times[i + 1]))
        .sum();
    // The alternative: a rest-to-rest quintic Δ·s(τ) on each segment, feasible (it passes
    // every waypoint at its time and starts and ends at rest). s‴ = 60(1 − 6τ + 6τ²) and
    // ∫₀¹ (1 − 6τ + 6τ²)² dτ = 1/5, so its cost is 720·|Δ|²/h⁵ per segment.
    let stop_and_go: f64 = (0..ns)
        .map(|i| {
            let h = times[i + 1] - times[i];
            let d2: f64 = (0..3).map(|k| (wp[i + 1][k] - wp[i][k]).powi(2)).sum();
            720.0 * d2 / h.powi(5)
        })
        .sum();
    assert!(optimum < stop_and_go, "{optimum} vs {stop_and_go}");
    // With two waypoints the two coincide (the spline is that quintic).
    let two = MinJerk::new(&wp[..2], &times[..2]).unwrap();
    let h = times[1] - times[0];
    let d2: f64 = (0..3).map(|k| (wp[1][k] - wp[0][k]).powi(2)).sum();
    let c = jerk_cost(&two, 0, times[0], times[1]);
    assert!(close(c, 720.0 * d2 / h.powi(5), 1e-10), "{c}");
}

#[test]
fn invalid_trajectories_name_the_field() {
    let e =
        Trajectory::circle([0.0; 3], -1.0, 8.0, 0.0, false, 0.0, Yaw::Constant(0.0)).unwrap_err();
    assert_eq!(e.field, "radius");
    let e =
        Trajectory::circle([0.0; 3], 1.0, 0.0, 0.0, false, 0.0, Yaw::Constant(0.0)).unwrap_err();
    assert_eq!(e.field, "period");
    let e = Trajectory::figure_eight([0.0, f64::NAN, 0.0], 1.0, 1.0, 8.0, 0.0, Yaw::Constant(0.0))
        .unwrap_err();
    assert_eq!(e.field, "center[1]");
    let e = MinJerk::new(&[[0.0; 3], [1.0; 3], [2.0; 3]], &[0.0, 1.0, 1.0]).unwrap_err();
    assert_eq!(e.field, "times[2]");
    let e = MinJerk::new(&[[0.0; 3], [1.0; 3]], &[-0.1, 1.0]).unwrap_err();
    assert_eq!(e.field, "times[0]");
    let e = MinJerk::new(&[[0.0; 3], [1.0, f64::INFINITY, 0.0]], &[0.0, 1.0]).unwrap_err();
    assert_eq!(e.field, "waypoints[1][1]");
    let e = Trajectory::new(
        Shape::Quintic {
            from: [0.0; 3],
            to: [0.0, 0.0, 1.0],
            t0: 0.0,
            duration: 1.0,
        },
        Yaw::Velocity,
    )
    .unwrap_err();
    assert_eq!(e.field, "yaw", "a vertical move has no heading");
    let e = Trajectory::hover([0.0; 3], f64::NAN).unwrap_err();
    assert_eq!(e.field, "yaw.value");
}

const EVERY_KIND: &[&str] = &[
    "kind = \"hover\"\nposition = [0.0, 0.0, 0.5]\nyaw = { kind = \"constant\", value = 0.2 }",
    "kind = \"steps\"\nsteps = [{ t = 0.0, position = [0.0, 0.0, 0.0] }, { t = 0.02, position = [0.01, 0.0, 0.01] }]",
    "kind = \"quintic\"\nfrom = [0.0, 0.0, 0.0]\nto = [1.0, 1.0, 0.5]\nt0 = 0.01\nduration = 3.0\nyaw = \"velocity\"",
    "kind = \"circle\"\ncenter = [-1.0, 0.0, 0.0]\nradius = 1.0\nperiod = 8.0\nramp = 2.0",
    "kind = \"figure_eight\"\ncenter = [0.0, 0.0, 0.0]\na = 1.0\nb = 0.7\nperiod = 10.0\nramp = 1.0\nyaw = \"velocity\"",
    "kind = \"min_jerk\"\nwaypoints = [[0.0, 0.0, 0.0], [0.3, 0.1, 0.2], [0.5, -0.2, 0.3]]\ntimes = [0.0, 0.7, 1.9]",
];

/// One scenario per kind (velocity yaw where the start heading is ψ(0) = 0 or the reference
/// starts at rest: a yaw step at t = 0 together with a horizontal acceleration at t = 0 makes
/// the position loop diverge within 10 ms, with or without trajectories, see the report).
#[test]
fn printed_trajectory_scenarios_resolve_alike_and_run_bit_identically() {
    for body in EVERY_KIND {
        let text = format!(
            "duration = 0.05\n[controller]\npreset = \"practical\"\n[references.trajectory]\n{body}\n"
        );
        let a = load(&text, "in", &Overrides::default()).unwrap_or_else(|e| panic!("{body}: {e}"));
        assert!(a.config.references.trajectory.is_some());
        for style in [PrintStyle::Inherit, PrintStyle::Explicit] {
            let printed = a.scenario.to_commented_toml(style);
            assert!(printed.contains("\n[references.trajectory]\n"), "{printed}");
            let b = load(&printed, "printed", &Overrides::default())
                .unwrap_or_else(|e| panic!("{body} {style:?}: {e}\n{printed}"));
            assert_eq!(a.config, b.config, "{body} {style:?}");
            let (oa, ob) = (outcome(&a.config), outcome(&b.config));
            assert!(oa.status.is_ok(), "{body}: {:?}", oa.status);
            assert_eq!(format!("{:?}", oa.metrics), format!("{:?}", ob.metrics));
        }
    }
}

#[test]
fn the_circle_example_is_accepted() {
    let text = include_str!("../../../examples/scenarios/circle.toml");
    let l = load(text, "circle.toml", &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(
        l.config.references.trajectory.as_ref().map(|t| t.shape()),
        Some(Shape::Circle { radius, .. }) if *radius == 1.0
    ));
}

/// S2's vehicle, disturbances and events with the practical preset on a 1 m circle of period
/// 8 s (examples/scenarios/circle.toml): 10 s at dt = 1e-4.
///
/// Threshold: S2 itself is held to 2 mm per axis (tests/s2_position.rs; spec §7 gives < 1 mm
/// for the reference implementation) for quintic moves whose peak acceleration,
/// (10/√3)·Δ/T² = 0.64 m/s², matches this circle's centripetal R·ω² = 0.62 m/s²: the feed-forward
/// of ẍ_d, ÿ_d in (44) leaves the same attitude-lag residual, so the same 2 mm bound applies,
/// with the same 0.15 rad tilt bound (the circle needs atan(R·ω²/g) = 0.063 rad).
#[test]
fn practical_preset_follows_a_one_metre_circle() {
    let text = include_str!("../../../examples/scenarios/circle.toml");
    let cfg = load(text, "circle.toml", &Overrides::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .config;
    assert_eq!((cfg.dt, cfg.duration), (1e-4, 10.0));
    let o = outcome(&cfg);
    assert!(o.status.is_ok(), "{:?}", o.status);
    let e = o.metrics.max_abs_exy.expect("the position loop flies");
    assert!(e[0] < 2e-3 && e[1] < 2e-3, "max |e_x|, |e_y| = {e:?} m");
    let b = &o.metrics.bounded;
    assert!(b.max_abs_phi < 0.15 && b.max_abs_theta < 0.15, "{b:?}");
}

#[test]
fn hostile_trajectories_are_rejected_cleanly_or_evaluate_within_range() {
    let nums = [
        "0.0", "-1.0", "1e-300", "1e300", "nan", "inf", "1e-9", "3.0",
    ];
    let mut accepted = 0;
    for x in nums {
        for y in nums {
            for body in [
                format!("kind = \"circle\"\ncenter = [0.0, 0.0, 0.0]\nradius = {x}\nperiod = {y}\nramp = {x}"),
                format!("kind = \"figure_eight\"\ncenter = [{x}, 0.0, 0.0]\na = {y}\nb = {x}\nperiod = {y}\nyaw = \"velocity\""),
                format!("kind = \"min_jerk\"\nwaypoints = [[0.0, 0.0, 0.0], [{x}, 1.0, 0.0], [{y}, 0.0, 0.0]]\ntimes = [0.0, {x}, {y}]\nyaw = \"velocity\""),
                format!("kind = \"quintic\"\nfrom = [0.0, 0.0, 0.0]\nto = [{x}, 0.0, 0.0]\nt0 = {y}\nduration = {x}"),
                format!("kind = \"steps\"\nsteps = [{{ t = {x}, position = [{y}, 0.0, 0.0] }}]"),
            ] {
                let text = format!("duration = 1.0\n[references.trajectory]\n{body}\n");
                let Ok(l) = load(&text, "hostile", &Overrides::default()) else {
                    continue;
                };
                accepted += 1;
                let tr = l.config.references.trajectory.as_ref().unwrap();
                for i in 0..=1000 {
                    let r = tr.eval(i as f64 * 1e-3);
                    assert!(r.is_finite(), "{body} at {i} ms: {r:?}");
                }
            }
        }
    }
    assert!(
        accepted > 10,
        "only {accepted} accepted: the sweep tests nothing"
    );
}
