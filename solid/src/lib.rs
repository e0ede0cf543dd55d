//! fdem-solid
