//! fdem-coupler: coupling schemes, participants, the coupling log, and the `fdem` CLI.

pub mod cases;
pub mod cli;
