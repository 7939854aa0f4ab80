// Placeholder so the workspace manifest parses; H7 replaces it.
fn main() {}
