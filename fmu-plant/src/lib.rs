//! The FMI 2.0 boundary of the plant (see issue: the plant as an FMU).
