//! Adaptation freeze while the actuators saturate (spec §6.6, switch
//! `Switches::freeze_on_saturation`).
//!
//! Proved here: with the switch on and saturation reported by the probe in the *same*
//! evaluation (the probe answers after the commands, spec §2.10 step 7-8, and the adaptive
//! derivatives of step 10 use that answer), every adaptation derivative (β̂_φ, β̂_θ, β̂_ψ, ϱ̂,
//! χ̂, d̂, β̂_z2/m̂_p: slots 0‥17 of the state layout) is exactly zero, the flag
//! `ADAPTATION_FROZEN` is raised, and the commands and the filter derivatives are those of the
//! unfrozen law. With saturation not reported, or the switch off (every preset's default), the
//! law is unchanged.

use pmabc_core::control::state::{ACC_FILT, D_HAT, NC};
use pmabc_core::control::{
    Command, ControlLaw, Measurement, PlantResponse, Pmabc, PmabcSettings, Preset, Probe, Ref3,
    Reference, StatusFlags, Truth,
};
use pmabc_core::model::VehicleParams;

/// A probe whose saturation answer alternates, starting with `first`, so a law that used a
/// stale answer (of the previous evaluation) would be caught.
struct Alternating {
    next: bool,
}

impl Probe for Alternating {
    fn respond(&mut self, _cmd: &Command) -> PlantResponse {
        let s = self.next;
        self.next = !s;
        PlantResponse {
            accel: None,
            saturated: s,
        }
    }
    fn truth(&self) -> Option<Truth> {
        None
    }
}

fn law(freeze: bool, preset: Preset) -> Pmabc {
    let mut s = PmabcSettings::preset(preset, VehicleParams::table1());
    s.switches.freeze_on_saturation = freeze;
    Pmabc::new(s).unwrap()
}

/// Off equilibrium on every channel, so that every update law is active.
fn point() -> (Measurement, Reference) {
    let mut x = [0.0; 12];
    x[4] = 0.8; // z
    x[5] = 0.3; // ż
    x[6] = 0.05; // φ
    x[7] = -0.4; // φ̇
    x[8] = -0.03; // θ
    x[9] = 0.2; // θ̇
    x[10] = 0.1; // ψ
    x[11] = 0.3; // ψ̇
    let r = Reference {
        z: Ref3 {
            r: 1.0,
            rd: 0.5,
            rdd: 0.1,
        },
        phi: Ref3::hold(0.1),
        theta: Ref3::hold(-0.1),
        psi: Ref3::hold(0.0),
        xy: None,
    };
    (Measurement::from_state(x), r)
}

#[test]
fn saturation_of_this_evaluation_freezes_every_adaptation_derivative() {
    let (meas, r) = point();
    for preset in [Preset::Practical, Preset::Corrected] {
        let frozen = law(true, preset);
        let free = law(false, preset);
        let xc = frozen.initial_state();
        let mut probe = Alternating { next: true };
        // Evaluation 1: saturated → frozen.
        let a = frozen.rhs(0.5, &meas, &xc, &r, &mut probe);
        // Evaluation 2: not saturated (the previous answer was) → adapts.
        let b = frozen.rhs(0.5, &meas, &xc, &r, &mut probe);
        // The same law with the switch off, saturated: adapts (the paper's law).
        let c = free.rhs(0.5, &meas, &xc, &r, &mut Alternating { next: true });
        assert!(a
            .flags
            .contains(StatusFlags::ADAPTATION_FROZEN | StatusFlags::SATURATED));
        assert!(!b.flags.contains(StatusFlags::ADAPTATION_FROZEN));
        assert!(!c.flags.contains(StatusFlags::ADAPTATION_FROZEN));
        assert!(c.flags.contains(StatusFlags::SATURATED));
        for i in 0..ACC_FILT {
            assert_eq!(a.dxc[i], 0.0, "{preset:?}: slot {i} not frozen");
        }
        assert_eq!(b.dxc, c.dxc, "{preset:?}: the unfrozen evaluations differ");
        // The estimates do move when not frozen (else the test would prove nothing).
        assert!(
            b.dxc[..D_HAT].iter().any(|v| *v != 0.0),
            "{preset:?}: {:?}",
            b.dxc
        );
        // Commands and filters are untouched by the freeze.
        assert_eq!(a.cmd, b.cmd);
        assert_eq!(a.dxc[ACC_FILT..NC], b.dxc[ACC_FILT..NC]);
    }
}

#[test]
fn no_preset_freezes_by_default() {
    for preset in [
        Preset::Literal,
        Preset::Faithful,
        Preset::Corrected,
        Preset::Practical,
        Preset::Abc,
    ] {
        let s = PmabcSettings::preset(preset, VehicleParams::table1());
        assert!(!s.switches.freeze_on_saturation, "{preset:?}");
    }
}
