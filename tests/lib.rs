//! Workspace-level tests (see `README.md`): the crate itself holds the
//! sample providers that the tests register like a third party would.

// `!(x > 0.0)` is used on purpose: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod mutation;
pub mod toy;
