//! Workspace-level tests (see `README.md`): the crate itself holds the
//! sample providers that the tests register like a third party would.

pub mod toy;
