//! # chaplygin-systems
