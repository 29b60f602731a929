//! # chaplygin-planners
//!
//! Motion planners for the knife edge, rolling disk and rolling sphere (issue 4).
