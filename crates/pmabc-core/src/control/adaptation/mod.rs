//! Adaptation machinery shared by every channel: the projection modification (32) (spec
//! §2.4, §6.4), the DI term and its sign sources (29) (spec §2.3), and the disturbance and
//! recoil estimators (26) (spec §2.2).

pub mod di;
pub mod disturbance;
pub mod projection;
