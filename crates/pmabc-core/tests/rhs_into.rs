//! `ControlLaw::rhs_into` is `ControlLaw::rhs` with the derivative written into the caller's
//! buffer (control/mod.rs): the same evaluation, so every output must be the same bits.
//!
//! What is proved:
//!
//! * For every PMABC preset (which overrides `rhs_into`), and for PID, SE(3) and the
//!   backstepping baseline (which take the trait's default), the command, Ω_Φ, flags and
//!   attitude references of `rhs_into` equal those of `rhs` bit for bit, and so does the
//!   derivative `rhs_into` leaves in the buffer. The states are spread over the flight
//!   envelope, with and without the position loop, and include a non-finite measurement,
//!   which takes the safe-command path.
//!   Both paths now share one body (`Pmabc::rhs` calls `rhs_into` with a zeroed buffer, the
//!   default `rhs_into` calls `rhs`), so this part guards against the two drifting apart if
//!   either is written out again; on its own it is not evidence of anything else.
//! * `rhs_into` writes every slot, the part that can fail today. The buffer starts full of
//!   NaN, and the slots a law does not use must come back as `rhs`'s zeros (which start from
//!   a zeroed buffer): a slot left unwritten would keep its NaN. A simulator whose buffer
//!   holds the previous RK stage relies on this.
//! * `respond` is called exactly once per call on either path (the `Probe` contract).

mod common;

use common::{asymmetric, PlantProbe};
use pmabc_core::control::state::MASS_YF;
use pmabc_core::control::{
    Backstepping, BacksteppingSettings, ControlLaw, CtrlState, Measurement, Pid, PidSettings,
    Pmabc, PmabcSettings, Preset, Ref3, Reference, Se3, Se3Settings, NC,
};
use pmabc_core::model::{PlantState, VehicleParams};

/// A deterministic spread of values in [−1, 1) (a 64-bit LCG, Knuth's MMIX constants), so the
/// cases are the same at every run.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        // The top 53 bits as a fraction in [0, 1), mapped to [−1, 1).
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

fn cases() -> Vec<(Measurement, CtrlState, Reference)> {
    let mut g = Lcg(0x5eed);
    let mut out = Vec::new();
    for k in 0..40 {
        let mut x: PlantState = [0.0; 12];
        for (i, v) in x.iter_mut().enumerate() {
            // Positions and velocities up to a few m, m/s; angles up to 0.6 rad; rates up to
            // 3 rad/s (odd indices are rates, even ones values).
            *v = g.next() * if i >= 6 && i % 2 == 0 { 0.6 } else { 3.0 };
        }
        x[4] += 2.0; // altitude around 2 m
        let mut xc = [0.0; NC];
        for v in xc.iter_mut() {
            *v = 0.01 * g.next();
        }
        // The y_f filter at a thrust of the order of hover (m·g for m = 2 kg).
        xc[MASS_YF] = 2.0 * 9.81;
        let mut r = |s: f64| Ref3 {
            r: s * g.next(),
            rd: s * g.next(),
            rdd: s * g.next(),
        };
        let mut reference = Reference {
            z: r(1.0),
            phi: r(0.2),
            theta: r(0.2),
            psi: r(0.5),
            xy: None,
        };
        reference.z.r += 2.0;
        if k % 2 == 1 {
            reference.xy = Some([r(1.0), r(1.0)]);
        }
        out.push((Measurement::from_state(x), xc, reference));
    }
    // A non-finite measurement: the safe command, every state held.
    let mut bad = out[0];
    bad.0.x[7] = f64::NAN;
    out.push(bad);
    out
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn check<C: ControlLaw>(name: &str, law: &C, p: VehicleParams) {
    for (i, (meas, xc, r)) in cases().iter().enumerate() {
        let mut p1 = PlantProbe::new(p, 0.3, meas.x);
        let a = law.rhs(0.25, meas, xc, r, &mut p1);
        let mut p2 = PlantProbe::new(p, 0.3, meas.x);
        let mut dxc = [f64::NAN; NC];
        let b = law.rhs_into(0.25, meas, xc, r, &mut p2, &mut dxc);
        let at = format!("{name}, case {i}");
        assert_eq!(bits(&a.cmd.u), bits(&b.cmd.u), "{at}: U");
        assert_eq!(
            a.cmd.omega_phi.to_bits(),
            b.cmd.omega_phi.to_bits(),
            "{at}: Ω_Φ"
        );
        assert_eq!(a.flags, b.flags, "{at}: flags");
        for (ra, rb) in a.att_ref.iter().zip(&b.att_ref) {
            assert_eq!(
                bits(&[ra.r, ra.rd, ra.rdd]),
                bits(&[rb.r, rb.rd, rb.rdd]),
                "{at}"
            );
        }
        assert_eq!(
            bits(&a.dxc),
            bits(&dxc),
            "{at}: dxc (a NaN is an unwritten slot)"
        );
        assert_eq!((p1.calls, p2.calls), (1, 1), "{at}: respond calls");
    }
}

#[test]
fn rhs_into_is_rhs_bit_for_bit_for_every_law() {
    for p in [VehicleParams::table1(), asymmetric()] {
        for preset in Preset::ALL {
            let law = Pmabc::new(PmabcSettings::preset(preset, p)).expect("valid preset");
            check(&format!("{preset:?}"), &law, p);
        }
        let pid = Pid::new(PidSettings {
            model: p,
            ..PidSettings::default()
        })
        .expect("valid PID");
        check("pid", &pid, p);
        let se3 = Se3::new(Se3Settings {
            model: p,
            ..Se3Settings::default()
        })
        .expect("valid SE(3)");
        check("se3", &se3, p);
        let bs = Backstepping::new(BacksteppingSettings {
            model: p,
            ..BacksteppingSettings::default()
        })
        .expect("valid backstepping");
        check("backstepping", &bs, p);
    }
}
