//! The navigation agent: episode loop, fast-navigator skills, offline planners.
