//! One test binary for the workspace-level tests.
#![allow(missing_docs, clippy::unwrap_used)]

mod house_rules;
mod third_party;
