//! roadscan-workbench: office analyses of roadscan runs.
