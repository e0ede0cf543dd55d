//! fdem-fluid
