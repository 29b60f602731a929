//! The `chaplygin` command-line tool.

fn main() {}
