//! A safe importer for FMI 2.0 Co-Simulation FMUs.
