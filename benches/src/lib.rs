//! Shared reference problems for the criterion benches in `benches/benches/`.
