//! The economic MPC engine: problem description, SQP, QP backends (paper section 4).
