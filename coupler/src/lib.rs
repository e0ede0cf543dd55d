//! fdem-coupler: coupling schemes, participants, the coupling log, and the `fdem` CLI.

pub mod accelerate;
pub mod backend;
pub mod bench;
pub mod bracket;
pub mod cases;
pub mod checkpoint;
pub mod cli;
pub mod curve;
pub mod external;
pub mod fmu;
pub mod inprocess;
pub mod kgd;
pub mod log;
pub mod participant;
pub mod paths;
pub mod replay;
pub mod run;
pub mod scheme;
pub mod stress_map;
pub mod tips;
pub mod verify_report;
pub mod window_check;
pub mod window_control;
