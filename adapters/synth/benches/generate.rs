//! Generation benchmark (filled in below).
fn main() {}
