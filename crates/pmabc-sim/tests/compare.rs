//! The comparison of PMABC with the classical baselines (`pmabc_sim::compare`) on S2, the
//! position scenario (1 kg payload picked up at 2 s and dropped at 5 s), shortened to 6 s so
//! that both payload windows are inside the run.
//!
//! What is checked, and from what:
//!
//! * the table has one row per contender, in order, each with both payload events;
//! * every contender completes S2 (exit status ok);
//! * PMABC (both presets) and SE(3) keep the position error below 1 m (success); the PID
//!   does not, for a reason computed here by hand: PX4's z loop (K_p = 1, K_v = 4, K_i = 2)
//!   has no hover-thrust estimate, its thrust is m_o(g + a) with m_o = 1.5 kg, and a 1 kg
//!   payload is a step −m_p g/m = −3.92 m/s² on m = 2.5 kg: the linear loop
//!   m z̈ = m_o(K_v(−K_p z − ż) + K_i∫(−K_p z − ż)) − m_p g sags by 1.016 m at its peak
//!   (1.7 s after pick-up), beyond the 1 m success bound;
//! * SE(3) has no integral action: with the nominal mass m_o = 1.5 kg, the
//!   payload m_p = 1 kg sags z by e_ss = m_p·g/(m_o·k_x) = 9.8/(1.5·16) = 0.408 m. The sag
//!   dynamics are m·ë = −m_o k_x e − m_o k_v ė − m_p g with m = 2.5 kg: ω_n² = 9.6 s⁻²,
//!   ζ = 0.542, so the step response of the sag at t = 1 s (before its 1.2 s peak, and
//!   monotone up to it) is 1.098·e_ss = 0.448 m. Allowed: [0.40, 0.50] m, since x/y errors
//!   and the eq. (45) disturbance add a little;
//! * PMABC (practical) estimates the payload, so its position RMS is below SE(3)'s, whose
//!   sag alone (0.408 m over most of [2, 5] s) gives an RMS above 0.408·√(2.5/6) ≈ 0.26 m.

use pmabc_sim::compare::{compare, Contender};
use pmabc_sim::scenario::builtin;

#[test]
fn s2_with_all_four_controllers() {
    let mut s2 = builtin("S2").unwrap().scenario();
    s2.duration = 6.0;
    let table = compare(&[s2], &Contender::ALL).unwrap();
    eprintln!("{}", table.to_markdown());
    assert_eq!(table.rows.len(), 4);
    for (row, who) in table.rows.iter().zip(Contender::ALL) {
        assert_eq!(row.contender, who);
        assert_eq!(row.scenario, "S2");
        assert!(row.status.is_ok(), "{}: {:?}", who.label(), row.status);
        if who != Contender::Pid {
            assert!(row.success, "{}: max error {}", who.label(), row.pos_max);
        }
        let ts: Vec<f64> = row.payload.iter().map(|p| p.t).collect();
        assert_eq!(ts, [2.0, 5.0], "{}", who.label());
        assert!(row.thrust_rms > 0.0 && row.torque_rms > 0.0);
    }
    let se3 = &table.rows[3];
    let sag = se3.payload[0].max_error;
    assert!(
        (0.40..=0.50).contains(&sag),
        "SE(3) sag after pick-up: {sag}"
    );
    assert!(se3.pos_rms > 0.26, "SE(3) RMS {}", se3.pos_rms);
    let pmabc = &table.rows[0];
    assert!(
        pmabc.pos_rms < se3.pos_rms,
        "{} vs {}",
        pmabc.pos_rms,
        se3.pos_rms
    );
    let pid = &table.rows[2];
    assert!(
        !pid.success && pid.pos_max > 1.0,
        "PID: the payload sag should exceed 1 m: {}",
        pid.pos_max
    );
    assert_eq!(table.success_rate(Contender::Pid), 0.0);
    assert_eq!(table.success_rate(Contender::PmabcPractical), 1.0);
    let md = table.to_markdown();
    assert_eq!(md.lines().count(), 2 + 4, "{md}");
    assert!(md.contains("| S2 | se3 | ok | yes |"), "{md}");
}
