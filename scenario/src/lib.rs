//! Scenario data and the seeded real-time curve generator.
