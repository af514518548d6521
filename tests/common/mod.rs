//! Helpers shared by integration tests.
pub mod sb3_files;
