//! roadscan-workbench: office analyses of roadscan runs.
//! `roadscan-workbench iri` (being built).

pub mod iri;
pub mod profile;
