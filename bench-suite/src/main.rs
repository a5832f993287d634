//! `bench-suite` (in progress).
mod plots;
fn main() {}
