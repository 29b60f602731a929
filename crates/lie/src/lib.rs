//! # chaplygin-lie
//!
//! Lie brackets of control vector fields, the rank of the distribution they span on the
//! configuration manifold, and Sussmann's sufficient condition (Section 4.3).
//! Reserved in the layering above `chaplygin-systems`; its engine is issue 3.
